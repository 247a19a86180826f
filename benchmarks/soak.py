"""Soak of DrillString.fmu: one hour of simulated time of the reference case (defaults: Well B,
bit at 2500 m, case 1, 60 rpm) in one instance, stepped at 0.01 s as an importer does, with the
communication point computed as k*h (as fmi-sim and most masters do), every Real output read
at every point.

Prints
- the process's resident memory (VmRSS) after the first simulated minute and at the end, and
  its largest rise in between (the FMU allocates nothing after initialisation, so it must stay
  flat);
- the mean motor torque of each 10-minute window (the first without its first minute, the
  start-up), and the drift of the window means (last minus first, relative to the mean after
  the first minute): the stick-slip limit cycle does not drift;
- the count of non-finite outputs, the energy range and the wall time.

Usage: .venv/bin/python benchmarks/soak.py [--hours 1] [--check]
    --check   exit 1 unless memory rose by at most 256 KiB, the drift is within 0.5% and no
              output was ever non-finite (CI runs this through tests/test_soak.py)
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from harness.fmu import FmuRunner, default_fmu

STEP = 0.01
MINUTE = 6000  # communication steps
WINDOW = 10 * MINUTE
MAX_RSS_RISE = 256 << 10  # bytes
MAX_DRIFT = 0.005


def rss_bytes() -> int:
    """Resident set size of this process (Linux /proc)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError("no VmRSS in /proc/self/status")


def soak(hours: float) -> dict[str, float]:
    """Run the soak; return its figures."""
    runner = FmuRunner(default_fmu("DrillString"), instance_name="soak")
    names = [v.name for v in runner.md.modelVariables if v.causality == "output" and v.type == "Real"]
    vrs = [runner.vr(n) for n in names]
    i_tau, i_energy = names.index("tau_m"), names.index("energy")
    n = int(round(hours * 3600.0 / STEP))
    # sums of tau_m per 10-minute window, the first without its first minute (the start-up);
    # nothing grows with the run, so any rise of the process's memory is the FMU's
    sums = np.zeros((n + WINDOW - 1) // WINDOW)
    counts = np.zeros_like(sums)
    energy_min, energy_max = np.inf, -np.inf
    non_finite = 0
    rss: list[int] = []
    t0 = time.perf_counter()
    try:
        runner.start({})
        do_step, get_real = runner.fmu.doStep, runner.fmu.getReal
        for k in range(n):
            do_step(k * STEP, STEP)
            y = get_real(vrs)
            if k >= MINUTE:
                sums[k // WINDOW] += y[i_tau]
                counts[k // WINDOW] += 1
            e = y[i_energy]
            energy_min, energy_max = min(energy_min, e), max(energy_max, e)
            if not all(map(math.isfinite, y)):
                non_finite += 1
            if (k + 1) % MINUTE == 0:
                rss.append(rss_bytes())
    finally:
        runner.close()
    wall = time.perf_counter() - t0
    full = counts > 0
    windows = sums[full] / counts[full]
    mean = float(sums.sum() / counts.sum())
    return {
        "simulated_s": n * STEP,
        "wall_s": wall,
        "rss_start": float(rss[0]),
        "rss_end": float(rss[-1]),
        "rss_max_rise": float(max(rss) - rss[0]),
        "tau_mean": mean,
        "tau_windows": [float(w) for w in windows],
        "drift": float((windows[-1] - windows[0]) / mean),
        "non_finite_points": float(non_finite),
        "energy_min": float(energy_min),
        "energy_max": float(energy_max),
    }


def main() -> int:
    p = argparse.ArgumentParser(description="DrillString.fmu soak")
    p.add_argument("--hours", type=float, default=1.0)
    p.add_argument("--check", action="store_true")
    args = p.parse_args()
    r = soak(args.hours)
    mib = 1.0 / (1 << 20)
    print(f"simulated {r['simulated_s']:.0f} s in {r['wall_s']:.1f} s wall "
          f"({r['simulated_s'] / r['wall_s']:.0f}x real time)")
    print(f"memory (VmRSS): {r['rss_start'] * mib:.2f} MiB after 1 min, {r['rss_end'] * mib:.2f} MiB "
          f"at the end, largest rise {r['rss_max_rise'] / 1024:.0f} KiB")
    print("mean tau_m per 10-min window [kN.m]: "
          + " ".join(f"{w / 1e3:.4f}" for w in r["tau_windows"]))
    print(f"mean tau_m {r['tau_mean'] / 1e3:.4f} kN.m, drift first->last window "
          f"{100 * r['drift']:+.3f}%")
    print(f"non-finite output points: {r['non_finite_points']:.0f}; energy "
          f"{r['energy_min'] / 1e3:.1f}..{r['energy_max'] / 1e3:.1f} kJ")
    if not args.check:
        return 0
    ok = (r["rss_max_rise"] <= MAX_RSS_RISE and abs(r["drift"]) <= MAX_DRIFT
          and r["non_finite_points"] == 0)
    print("soak check:", "passed" if ok else "FAILED",
          f"(limits: memory rise <= {MAX_RSS_RISE // 1024} KiB, |drift| <= {100 * MAX_DRIFT}%, "
          "no non-finite output)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
