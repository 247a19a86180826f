"""Make examples/drilling_log.csv: a rig's drilling log of the J-shaped well, simulated.

84 minutes at 10 Hz on the J-shaped well (examples/wells/j_shaped.toml: 45 deg tangent, 5 in
drill pipe; not the example well, whose string at these depths and speeds is in stick-slip in
every window): six stands of 28 m drilled from a hole depth of 3203 m, each a connection (rotation stopped, 150-240 s), a
start-up from rest off bottom (75-180 s, the bit 3 m above bottom), drilling on bottom with a
bit torque of 5 kN*m, a pick-up and 60 s of rotation off bottom before the next connection
(harness.log_simulation). The set-points change from stand to stand (60-120 rpm), so each
depth where a stand ends holds two speeds: the off-bottom rotation before the connection and
the start-up after it. The true friction rises with depth: mu_k = 0.22 at 3200 m plus 0.024
per 100 m (0.22-0.26 over the log), mu_s = 1.5 mu_k; the damping is the well file's. White
noise at 30 dB SNR (seed 1) on the speed and torque; the depths are clean, in 0.1 ft steps.

Written as an EDR exports it (harness.log_file): ISO 8601 timestamps from 2026-03-14 06:00:00,
``Bit Depth [ft]``, ``Hole Depth [ft]``, ``Surface RPM [rpm]``, ``TD Torque [kft*lbf]`` (the
top drive's torque; no torque sub); the truth of every window beside it in
examples/drilling_log.truth.json.

    .venv/bin/python examples/make_drilling_log.py     # rewrites both files
"""

from __future__ import annotations

import argparse
from pathlib import Path

from harness.log_file import write_log_csv
from harness.log_simulation import FrictionLaw, LogPlan, StandPlan, simulate_log
from harness.units import RPM
from harness.well_file import read_well_file

HERE = Path(__file__).resolve().parent
WELL = HERE / "wells" / "j_shaped.toml"
FIRST_HOLE_DEPTH, STAND, PICKUP = 3203.0, 28.0, 3.0   # m
BIT_TORQUE = 5000.0                                   # N*m
LAW = FrictionLaw(mu_k_ref=0.22, depth_ref=3200.0, slope=0.024 / 100.0, ratio=1.5)
#: Per stand: start-up and pick-up set-points [rpm], connection and start-up durations [s];
#: the drilling takes what is left of 14 minutes.
STANDS = [(60, 100, 180, 120), (80, 60, 150, 90), (100, 80, 210, 150),
          (120, 110, 165, 100), (70, 60, 240, 180), (90, 90, 195, 75)]
STAND_TIME, OTHER_PHASES = 840.0, 10.0 + 10.0 + 60.0 + 20.0  # tag, pickup, offbottom, stop


def example_plan() -> LogPlan:
    """The plan of the example log (module docstring)."""
    stands = tuple(
        StandPlan(hole_depth=FIRST_HOLE_DEPTH + k * STAND, omega_startup=su * RPM,
                  omega_pickup=pu * RPM, bit_torque=BIT_TORQUE, connection=float(conn),
                  startup=float(start), drilling=STAND_TIME - OTHER_PHASES - conn - start,
                  stand_length=STAND, pickup_height=PICKUP)
        for k, (su, pu, conn, start) in enumerate(STANDS))
    return LogPlan(well=read_well_file(WELL), sample_rate=10.0, stands=stands, friction=LAW)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(HERE / "drilling_log.csv"))
    p.add_argument("--snr", type=float, default=30.0, help="noise SNR [dB] (30)")
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    log = simulate_log(example_plan()).with_noise(args.snr, args.seed)
    csv, truth = write_log_csv(log, args.out)
    print(f"wrote {csv} ({csv.stat().st_size / 1e6:.1f} MB, {log.time.size} rows, "
          f"{log.time[-1] / 60:.0f} min) and {truth.name}")
    for w in log.windows:
        speeds = (f"{w.bit_speed_min / RPM:4.0f} to {w.bit_speed_max / RPM:4.0f} rpm"
                  if w.bit_speed_min is not None else "did not break free")
        print(f"  {w.t_start:6.0f}-{w.t_end:6.0f} s  {w.kind:9s}  bit {w.bit_depth:7.1f} m  "
              f"{w.set_point / RPM:5.0f} rpm  mu_s {w.mu_s:.4f}  mu_k {w.mu_k:.4f}  "
              f"bit speed {speeds}")


if __name__ == "__main__":
    main()
