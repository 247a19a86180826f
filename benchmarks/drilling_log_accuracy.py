"""The friction log on whole synthetic drilling logs, through the command's own path (CSV
written as an EDR export, read back, windows, estimates, drag fit, trend):

    .venv/bin/python benchmarks/drilling_log_accuracy.py trend      # 10 logs: the trend's slope
    .venv/bin/python benchmarks/drilling_log_accuracy.py damping    # drag 10x the well file's
    .venv/bin/python benchmarks/drilling_log_accuracy.py speed      # a 6-hour log at 10 Hz

``trend``: 10 logs of 6 stands (the three wells of examples/wells/, other seeds than the
start-up benchmark's), 30 dB, 10 Hz: does the 90% interval of mu_k's slope hold the true slope
(the plan's friction law)? ``damping``: logs whose true damping is 10 times the well file's
(about 20% of the off-bottom torque at 60 rpm): the fitted k_t against the truth, mu_k of the
windows at the fitted depths against the truth. ``speed``: one 6-hour log (26 stands) read,
segmented and estimated on 2 dask workers, with the time per window.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from harness.cluster import ComputeOptions  # noqa: E402
from harness.log_file import write_log_csv  # noqa: E402
from harness.log_simulation import benchmark_plan, simulate_log  # noqa: E402
from harness.well_file import read_well_file  # noqa: E402
from workflows.drilling_log import LogConfig, run_log  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
WELLS = ("deep_vertical", "j_shaped", "horizontal")
COLUMNS = {"time": "Time", "bit_depth": "Bit Depth", "hole_depth": "Hole Depth",
           "omega_td": "Surface RPM", "tau_m": "TD Torque"}


def _well(name: str) -> Any:
    return read_well_file(ROOT / "examples" / "wells" / f"{name}.toml")


def friction_log(well: str, seed: int, stands: int, compute: ComputeOptions,
                 k_t_factor: float = 1.0, snr: float = 30.0) -> tuple[Any, Any, dict[str, float]]:
    """Simulate, write, and run the log command's path; (log, plan, timings)."""
    wf = _well(well)
    plan = benchmark_plan(wf, seed, stands, k_t_factor=k_t_factor)
    t0 = time.perf_counter()
    log = simulate_log(plan).with_noise(snr, seed)
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        csv_path, _ = write_log_csv(log, Path(tmp) / "log.csv")
        t2 = time.perf_counter()
        result = run_log(csv_path, wf, COLUMNS, {}, LogConfig(), compute=compute)
        t3 = time.perf_counter()
    return result, plan, {"simulate_s": t1 - t0, "write_s": t2 - t1, "friction_log_s": t3 - t2}


def trend(compute: ComputeOptions, n_logs: int) -> None:
    covered = 0
    print("| log | well | true slope /100 m | fitted (90%) | holds | windows |")
    print("|---|---|---|---|---|---|")
    for i in range(n_logs):
        well = WELLS[i % len(WELLS)]
        log, plan, _ = friction_log(well, 500 + i, 6, compute)
        t = log.trends.get("mu_k")
        true = plan.friction.slope
        ok = t is not None and t.slope_interval[0] <= true <= t.slope_interval[1]
        covered += ok
        fit = "-" if t is None else (f"{t.slope * 100:+.4f} ({t.slope_interval[0] * 100:+.4f} to "
                                     f"{t.slope_interval[1] * 100:+.4f})")
        print(f"| {i} | {well} | {true * 100:+.4f} | {fit} | {'yes' if ok else 'NO'} | "
              f"{t.n if t else 0} |", flush=True)
    print(f"\nthe slope's interval holds the true slope in {covered} of {n_logs} logs")


def damping(compute: ComputeOptions, n_logs: int) -> None:
    print("| log | well | fit depth [m] | speeds [rpm] | k_t fitted / true | mu_k of its windows "
          "(err) | drag share |")
    print("|---|---|---|---|---|---|---|")
    errors_k, errors_kt, n_fits = [], [], 0
    for i in range(n_logs):
        well = WELLS[i % len(WELLS)]
        log, plan, _ = friction_log(well, 700 + i, 6, compute, k_t_factor=10.0)
        true_kt = plan.true_k_t
        for f in (f for f in log.drag if f.used):
            n_fits += 1
            errors_kt.append(f.k_t / true_kt - 1)
            near = [r for r in log.results if r.k_t_source == "fitted"
                    and abs(r.window.bit_depth - f.depth) <= 3.0 and r.values.get("mu_k")]
            errs = [r.values["mu_k"] / plan.friction.mu_k(r.window.bit_depth) - 1 for r in near]
            errors_k += errs
            print(f"| {i} | {well} | {f.depth:.0f} | "
                  + ", ".join(f"{s * 30 / math.pi:.0f}" for s in f.speeds)
                  + f" | {f.k_t:.3g} / {true_kt:.3g} ({f.k_t / true_kt - 1:+.1%}) | "
                  + ", ".join(f"{e:+.1%}" for e in errs) + f" | {f.drag_share:.0%} |", flush=True)
        if not any(f.used for f in log.drag):
            print(f"| {i} | {well} | - | - | no fit: {log.damping_sentence()[:90]} | - | - |")
    if errors_k:
        print(f"\n{n_fits} fits: |k_t error| max {max(abs(e) for e in errors_kt):.1%}; mu_k of "
              f"{len(errors_k)} windows at fitted depths: |error| max "
              f"{max(abs(e) for e in errors_k):.1%}, median {np.median(np.abs(errors_k)):.1%}")


def speed(compute: ComputeOptions) -> None:
    log, plan, times = friction_log("j_shaped", 900, 26, compute)
    used = [r for r in log.results if r.window.record is not None]
    starts = [r for r in used if r.window.kind == "startup"]
    per = [r.documents[m].wall for r in used for m in r.documents]
    print(f"6-hour log at 10 Hz ({plan.duration / 3600:.1f} h, {len(log.rig.segments)} piece(s), "
          f"{sum(s.time.size for s in log.rig.segments)} samples): simulated in "
          f"{times['simulate_s']:.1f} s, written in {times['write_s']:.1f} s;")
    print(f"read, segmented and estimated in {times['friction_log_s']:.1f} s on "
          f"{compute.workers or 'local'} workers: {len(log.windows)} windows, {len(used)} used, "
          f"{len(starts)} start-ups; time per window (on a worker): median {np.median(per):.1f} s, "
          f"max {max(per):.1f} s")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("what", choices=("trend", "damping", "speed"))
    p.add_argument("--logs", type=int, default=10, help="logs (trend, damping)")
    p.add_argument("--workers", type=int, default=2, help="dask workers (0: serial)")
    args = p.parse_args()
    compute = ComputeOptions(workers=args.workers, progress=False)
    t0 = time.perf_counter()
    {"trend": lambda: trend(compute, args.logs), "damping": lambda: damping(compute, args.logs),
     "speed": lambda: speed(compute)}[args.what]()
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
