"""``simulate``: DrillString.fmu once from rest, its CSV and figure (and a Record)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .. import cases
from ..simulate import simulate_to_files
from .args import (existing_file, finite_float, nonnegative_int, positive_float, refuse_unless,
                   whole_steps)
from .paths import output_dir, output_file
from .common import fmu_arg, start_values_of

SUMMARY = "run DrillString.fmu once (Well B, or --well WELL.toml); write a CSV and a PNG"
DESCRIPTION = (
    "Run DrillString.fmu from rest and write DIR/simulation.csv (SI units: rad/s, N.m)\n"
    "and DIR/simulation.png (rpm, kN.m). Example: python -m harness simulate\n"
    "--set mu_s=0.45 --set mu_k=0.28 --set bitDepth=2700 --out out/run1")


def add_arguments(s: argparse.ArgumentParser) -> None:
    s.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="start value of an FMU parameter or input (repeatable); SI units, e.g. "
                        "omega_c=1.466; checked against the FMU's limits")
    s.add_argument("--stop-time", type=positive_float, default=cases.SHORT_DURATION,
                   help=f"record length [s] ({cases.SHORT_DURATION:g})")
    s.add_argument("--step", type=positive_float, default=1.0 / cases.SAMPLE_RATE,
                   help=f"communication/sample step [s] ({1.0 / cases.SAMPLE_RATE:g})")
    s.add_argument("--out", type=output_dir("simulate"), default="out/simulate",
                   help="output folder (out/simulate)")
    s.add_argument("--fmu", type=existing_file, default=None,
                   help="FMU file (dist/DrillString.fmu)")
    s.add_argument("--record", type=output_file((".npz",), "a record"), metavar="FILE.npz",
                   default=None,
                   help="also save the run as a Record (what the estimators read)")
    s.add_argument("--snr", type=finite_float, default=None, metavar="DB",
                   help="with --record: measurement noise at this SNR [dB] on every channel")
    s.add_argument("--seed", type=nonnegative_int, default=None,
                   help="with --snr: noise seed (0)")
    s.add_argument("--well", type=existing_file, metavar="WELL.toml", default=None,
                   help="the well and string of a well file (docs/well-file.md); --set "
                        "overrides its values")


def _well_start_values(path: Path, start: dict[str, Any]) -> dict[str, Any]:
    """A well file's start values (mu_s, mu_k and the set-point when it gives them) under
    ``--set``'s; refused when the PI controller it simulates is not given (every control mode
    but torqueInput and speedInput runs it: softTorque, zTorque and switching feed torque into
    its reference)."""
    from harness.well_file import read_well_file

    merged = {**read_well_file(path).simulation_start_values(), **start}
    if merged.get("controlMode", "pi") not in ("torqueInput", 1, "speedInput", 5):
        missing = [k for k in ("kp", "ki", "setpointTimeConstant") if k not in merged]
        refuse_unless(not missing, f"--well {path}: the simulation runs the top drive's PI speed "
                                   f"controller; the well file gives no {', '.join(missing)} "
                                   f"(add them to [top_drive] or give --set {missing[0] if missing else ''}=...)")
    return merged


def run(args: argparse.Namespace) -> int:
    fmu = fmu_arg(args.fmu)
    start = start_values_of(args.set, fmu)
    given = ", ".join(f"{k}={v}" for k, v in start.items())
    if args.well:
        start = _well_start_values(args.well, start)
    whole_steps(args.stop_time, args.step)
    if args.snr is not None:
        refuse_unless(args.record is not None,
                      f"--snr {args.snr:g} needs --record FILE: the noise goes into the record "
                      "(the CSV and the PNG are noise-free)")
    refuse_unless(args.seed is None or args.snr is not None,
                  f"--seed {args.seed} needs --snr DB: the seed is the noise's")
    title = (f"{args.well.name}" + (f": {given}" if given else "")) if args.well else \
        (given or "reference case (defaults)")
    seed = 0 if args.seed is None else args.seed
    res = simulate_to_files(start, args.stop_time, args.step, args.out, fmu=fmu, title=title,
                            record=args.record, snr_db=args.snr, seed=seed)
    if res.record is not None:
        noise = f", {args.snr:g} dB noise, seed {seed}" if args.snr is not None else ""
        print(f"wrote {res.record} (Record + ground truth{noise})")
    print(f"wrote {res.csv} and {res.png}")
    print("\n".join(res.summary()))
    return 0
