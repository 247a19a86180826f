"""Speed of the adaptive observer against the plant it estimates from (issue 17, item 3).

One 600 s record of case 1 at 10 dB (the comparison's observer record): the plant's 600 s
simulation and the observer's estimate (the law run through FrictionObserver.fmu; the
start-up stage is off at 10 dB), each on the step loop's two compiled variants (the CPU's
best, and the baseline forced with DRILLSTRING_SIMD=baseline), interleaved, best of
``--repeat``. Ratios first (observer / plant in the same run; best / baseline), then times
and the machine's load. On the best loop also the observer with its twins on a coarser grid
(twinCellFraction 0.5 and 0.4, docs/observer.md "Twin grid"; other estimates, printed).

    .venv/bin/python benchmarks/observer_speed.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import harness  # noqa: E402
from estimators import get_estimator  # noqa: E402
from estimators.observer import ObserverConfig, estimate  # noqa: E402
from workflows.cases import CASES  # noqa: E402

STOP = 600.0
TWIN_FRACTIONS = (0.5, 0.4)


def timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    start = dict(CASES["1"].start_values)
    rec = harness.add_noise(harness.simulate(start, STOP), 10.0, seed=1)
    observer = get_estimator("observer")
    est = observer(rec)  # warm: the FMU extracted and loaded once
    times: dict[str, dict[str, list[float]]] = {"best": {"plant": [], "observer": []},
                                                "baseline": {"plant": [], "observer": []}}
    # on the best loop: the twins on coarser grids, and what the twins cost (the observer's
    # own string alone: law 12 off, no twins)
    variants = {f"twins {f:g}": ObserverConfig(gains={"twinCellFraction": f})
                for f in TWIN_FRACTIONS}
    variants["no twins"] = ObserverConfig(gains={"l_s": 0.0})
    load0 = os.getloadavg()
    for _ in range(args.repeat):
        for path in ("baseline", "best"):
            if path == "baseline":
                os.environ["DRILLSTRING_SIMD"] = "baseline"
            else:
                os.environ.pop("DRILLSTRING_SIMD", None)
            times[path]["plant"].append(timed(lambda: harness.simulate(start, STOP)))
            times[path]["observer"].append(timed(lambda: observer(rec)))
            if path == "best":
                for name, cfg in variants.items():
                    times[path].setdefault(name, []).append(timed(lambda: estimate(rec, cfg)))
    t = {p: {k: min(v) for k, v in d.items()} for p, d in times.items()}
    coarse = {f: estimate(rec, variants[f"twins {f:g}"]) for f in TWIN_FRACTIONS}
    print(f"case 1, {STOP:g} s at 100 Hz, 10 dB (seed 1); observer mu_s {est.mu_s:.4f}, "
          f"mu_k {est.mu_k:.4f}; best of {args.repeat}, interleaved")
    best, base = t["best"], t["baseline"]
    _rows("ratios (same run):", [
        *[(f"observer / plant 600 s, {path:8s} step loop", t[path]["observer"] / t[path]["plant"],
           "(target <= 1.5)") for path in ("best", "baseline")],
        *[(f"observer / plant 600 s, twinCellFraction {f:g}", best[f"twins {f:g}"] / best["plant"],
           f"(best loop; mu_s {coarse[f].mu_s:.4f}, mu_k {coarse[f].mu_k:.4f})")
          for f in TWIN_FRACTIONS],
        ("observer, baseline / best step loop", base["observer"] / best["observer"], ""),
        ("plant, baseline / best step loop", base["plant"] / best["plant"], "")], "{:.2f}")
    _rows("absolute times [s]:", [
        *[(f"{path:8s} plant 600 s {t[path]['plant']:.3f}, observer", t[path]["observer"],
           "(target <= 1.0)") for path in ("best", "baseline")],
        *[(f"best     observer, twinCellFraction {f:g}:", best[f"twins {f:g}"], "")
          for f in TWIN_FRACTIONS],
        ("best     observer's own string alone (l_s = 0, no twins):", best["no twins"], "")],
        "{:.3f}")
    print(f"load average (1, 5, 15 min): before {' '.join(f'{x:.2f}' for x in load0)}, after "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    return 0


def _rows(title: str, rows: list[tuple[str, float, str]], fmt: str) -> None:
    """A titled block of ``label value note`` lines."""
    print(title)
    for label, value, note in rows:
        print(f"  {label:46s} {fmt.format(value)}   {note}".rstrip())


if __name__ == "__main__":
    raise SystemExit(main())
