"""Speed of the synthetic drilling logs (issue 27): a 6-hour log at 10 Hz simulated and written.

A :func:`harness.log_plan.benchmark_plan` of 26 stands (set-points 50-120 rpm, connections
120-240 s, start-ups 60-180 s, the rest the plan's defaults: about 6.1 hours) on each well
asked for, simulated by :func:`harness.log_simulation.simulate_log` (two DrillString.fmu runs
per stand through the FMU's many-steps path; the unlogged spin-ups included), 30 dB noise
added, and written by :func:`harness.log_file.write_log_csv` in both time forms. Prints the
time of each step, the time per stand and the real-time factor, rows and file size, with the
machine's load (2 cores shared with other jobs).

Usage: .venv/bin/python benchmarks/log_simulation_speed.py [--wells j_shaped ...]
       [--stands 26] [--rate 10] [--out DIR]
"""

from __future__ import annotations

import argparse
import collections
import os
import tempfile
import time
from pathlib import Path

from harness.fmu import get_runner
from harness.log_file import write_log_csv
from harness.log_simulation import benchmark_plan, simulate_log
from harness.well_file import read_well_file

WELLS = Path(__file__).resolve().parent.parent / "examples" / "wells"


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def one_well(name: str, stands: int, rate: float, out: Path) -> None:
    well = read_well_file(WELLS / f"{name}.toml")
    plan = benchmark_plan(well, seed=1, n_stands=stands, sample_rate=rate)
    simulated = plan.duration + stands * plan.spin_up
    log, t_sim = timed(lambda: simulate_log(plan))
    noisy, t_noise = timed(lambda: log.with_noise(30.0, seed=1))
    (csv, _), t_iso = timed(lambda: write_log_csv(noisy, out / f"{name}.csv"))
    size = csv.stat().st_size / 1e6
    (_, _), t_edr = timed(lambda: write_log_csv(noisy, out / f"{name}_edr.csv",
                                                time_format="edr"))
    kinds = collections.Counter(w.kind for w in log.windows)
    print(f"| {name} | {plan.duration / 3600:.2f} h, {log.time.size} rows | {t_sim:.2f} s "
          f"({t_sim / stands:.3f} s per stand, {simulated / t_sim:.0f}x real time) | "
          f"{t_noise:.3f} s | {t_iso:.2f} s / {t_edr:.2f} s ({size:.1f} MB) | "
          f"**{t_sim + t_noise + t_iso:.1f} s** | "
          f"{', '.join(f'{k} {v}' for k, v in sorted(kinds.items()))} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--wells", nargs="+", default=["deep_vertical", "j_shaped", "horizontal"])
    p.add_argument("--stands", type=int, default=26)
    p.add_argument("--rate", type=float, default=10.0)
    p.add_argument("--out", default=None, help="folder for the CSVs (default: a temporary one)")
    args = p.parse_args()
    get_runner()  # load the FMU before timing
    load0 = os.getloadavg()[0]
    print(f"{time.strftime('%Y-%m-%d %H:%M')}, {args.stands} stands at {args.rate:g} Hz, "
          f"30 dB noise")
    print("| well | log | simulate | noise | write ISO / EDR timestamps | simulate + noise + "
          "write | windows |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp)
        for name in args.wells:
            one_well(name, args.stands, args.rate, out)
    print(f"load average {load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end "
          f"(2 cores)")


if __name__ == "__main__":
    main()
