"""The solver's step loop exists in two compiled variants in the shipped x86-64 binaries, the
baseline (SSE2) and AVX2, picked at run time by the CPU (fmu_src/core/drillstring.h,
DsSimdPath); DRILLSTRING_SIMD=baseline forces the baseline. Both must give the same results
bit for bit: every output of the plant in several regimes (stick-slip under PI, soft-string
with a mid section, the switching control mode, which reads the step statistics) and the
observer's estimate (its copies run both loops). tests/c/test_core.c (section f) checks the
same on the core, under the sanitizers too.
"""

from __future__ import annotations

import platform
from pathlib import Path

import numpy as np
import pytest

import harness
from estimators import get_estimator
from harness.fmu import FmuRunner, default_fmu
from workflows.cases import CASES


def _cpu_has_avx2() -> bool:
    try:
        return " avx2" in Path("/proc/cpuinfo").read_text()
    except OSError:
        return False


pytestmark = pytest.mark.skipif(
    platform.machine() not in ("x86_64", "AMD64") or not _cpu_has_avx2(),
    reason="the AVX2 step loop needs an x86-64 CPU with AVX2 (only the baseline runs here)")

RUNS = {
    "case 1, pi": dict(CASES["1"].start_values),
    "case 2, softString, a mid section": {**CASES["2"].start_values,
                                          "normalForceModel": "softString",
                                          "nMidSections": 1, "midSection[1].length": 400.0},
    "case 1, switching": {**CASES["1"].start_values, "controlMode": "switching"},
}


def _run(monkeypatch: pytest.MonkeyPatch, path: str | None, start: dict) -> tuple[dict, str]:
    """120 s of the plant on ``path`` ("baseline" or the CPU's best): outputs, the logged loop."""
    if path is None:
        monkeypatch.delenv("DRILLSTRING_SIMD", raising=False)
    else:
        monkeypatch.setenv("DRILLSTRING_SIMD", path)
    runner = FmuRunner(default_fmu())
    runner.fmu.setDebugLogging(True, ["logEvents"])
    out = runner.run(start, 120.0, 0.01)
    loops = [m for _, _, m in runner.log.messages if "step loop" in m]
    return out.values, loops[-1].rsplit("step loop ", 1)[1]


@pytest.mark.parametrize("label", list(RUNS))
def test_the_plant_is_bit_identical_on_both_step_loops(monkeypatch, label):
    best, best_loop = _run(monkeypatch, None, RUNS[label])
    base, base_loop = _run(monkeypatch, "baseline", RUNS[label])
    assert (best_loop, base_loop) == ("avx2", "baseline")
    assert best.keys() == base.keys()
    differ = [k for k in best if not np.array_equal(best[k], base[k])]
    assert differ == []
    # the runs are not trivial: the string stuck and moved
    assert 0.0 < base["stuck_fraction"].max() and base["omega_bit"].max() > 1.0


def test_the_observer_estimate_is_identical_on_both_step_loops(monkeypatch):
    rec = harness.add_noise(harness.simulate(CASES["1"].start_values, 600.0), 10.0, seed=2)
    observer = get_estimator("observer")
    monkeypatch.delenv("DRILLSTRING_SIMD", raising=False)
    best = observer(rec)
    monkeypatch.setenv("DRILLSTRING_SIMD", "baseline")
    base = observer(rec)
    assert (best.mu_s, best.mu_k) == (base.mu_s, base.mu_k)
    assert best.intervals == base.intervals
    hist_best, hist_base = best.diagnostics["history"], base.diagnostics["history"]
    assert all(np.array_equal(hist_best[k], hist_base[k]) for k in hist_base)
