"""Speed of the adaptive observer against the plant it estimates from (issue 17, item 3).

One 600 s record of case 1 at 10 dB (the comparison's observer record): the plant's 600 s
simulation and the observer's estimate (the law run through FrictionObserver.fmu; the
start-up stage is off at 10 dB), each on the step loop's two compiled variants (the CPU's
best, and the baseline forced with DRILLSTRING_SIMD=baseline), interleaved, best of
``--repeat``. Ratios first (observer / plant in the same run; best / baseline), then times
and the machine's load.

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
from workflows.cases import CASES  # noqa: E402

STOP = 600.0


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
    load0 = os.getloadavg()
    for _ in range(args.repeat):
        for path in ("baseline", "best"):
            if path == "baseline":
                os.environ["DRILLSTRING_SIMD"] = "baseline"
            else:
                os.environ.pop("DRILLSTRING_SIMD", None)
            times[path]["plant"].append(timed(lambda: harness.simulate(start, STOP)))
            times[path]["observer"].append(timed(lambda: observer(rec)))
    t = {p: {k: min(v) for k, v in d.items()} for p, d in times.items()}
    print(f"case 1, {STOP:g} s at 100 Hz, 10 dB (seed 1); observer mu_s {est.mu_s:.4f}, "
          f"mu_k {est.mu_k:.4f}; best of {args.repeat}, interleaved")
    print("ratios (same run):")
    for path in ("best", "baseline"):
        print(f"  observer / plant 600 s, {path:8s} step loop  "
              f"{t[path]['observer'] / t[path]['plant']:.2f}   (target <= 1.5)")
    print(f"  observer, baseline / best step loop        "
          f"{t['baseline']['observer'] / t['best']['observer']:.2f}")
    print(f"  plant, baseline / best step loop           "
          f"{t['baseline']['plant'] / t['best']['plant']:.2f}")
    print("absolute times [s]:")
    for path in ("best", "baseline"):
        print(f"  {path:8s} plant 600 s {t[path]['plant']:.3f}, observer "
              f"{t[path]['observer']:.3f}   (target <= 1.0)")
    print(f"load average (1, 5, 15 min): before {' '.join(f'{x:.2f}' for x in load0)}, after "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
