"""Command line: ``python -m harness COMMAND --help``."""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import Sequence

from .analysis import RPM, stick_slip_cycles
from .fmu import FmuError, FmuRunner, StartValue, default_fmu
from .plots import plot_time_series

SIM_OUTPUTS = ["omega_td", "omega_bit", "tau_m", "tau_surface", "stuck_fraction", "min_omega"]


def parse_assignments(items: Sequence[str]) -> dict[str, StartValue]:
    """``["mu_s=0.45", "surveyFile=a.csv"]`` -> ``{"mu_s": 0.45, "surveyFile": "a.csv"}``."""
    out: dict[str, StartValue] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise SystemExit(f"--set {item!r}: expected NAME=VALUE, e.g. --set mu_s=0.45")
        value: StartValue
        try:
            value = int(text)
        except ValueError:
            try:
                value = float(text)
            except ValueError:
                value = text
        out[name.strip()] = value
    return out


def cmd_simulate(args: argparse.Namespace) -> int:
    runner = FmuRunner(args.fmu or default_fmu())
    start = parse_assignments(args.set)
    for name in start:
        if name not in runner.variables:
            print(f"error: {runner.md.modelName} has no variable '{name}'", file=sys.stderr)
            return 2
    try:
        res = runner.run(start, stop_time=args.stop_time, step=args.step, outputs=SIM_OUTPUTS)
    except FmuError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        runner.close()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "simulation.csv"
    with csv_path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + SIM_OUTPUTS)
        for k in range(res.time.size):
            w.writerow([f"{res.time[k]:.6g}"] + [f"{res[n][k]:.9g}" for n in SIM_OUTPUTS])
    title = ", ".join(f"{k}={v}" for k, v in start.items()) or "reference case (defaults)"
    png = plot_time_series(
        res.time, res["omega_td"], res["omega_bit"], res["tau_m"], out / "simulation.png",
        title=title, tau_surface=res["tau_surface"],
    )
    cyc = stick_slip_cycles(res.time, res["omega_bit"], res["tau_m"], t_min=min(20.0, args.stop_time / 4))
    print(f"wrote {csv_path} and {png}")
    print(
        f"grid: {res.calculated['nNodes']} nodes, solver step {res.calculated['solverStep']:.6g} s"
    )
    sel = res.time >= min(20.0, args.stop_time / 4)
    print(
        f"bit speed {res['omega_bit'][sel].min() / RPM:.1f} .. {res['omega_bit'][sel].max() / RPM:.1f} rpm, "
        f"motor torque {res['tau_m'][sel].min() / 1e3:.2f} .. {res['tau_m'][sel].max() / 1e3:.2f} kN.m"
    )
    if cyc.n_cycles:
        print(
            f"stick-slip: {cyc.n_cycles} cycles, mean period {cyc.mean_period:.2f} s, "
            f"mean peak-to-peak motor torque {cyc.mean_peak_to_peak / 1e3:.2f} kN.m"
        )
    else:
        print("no stick-slip cycle found (steady rotation or stuck)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m harness",
        description="Run the drill-string FMU and friction estimators.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser(
        "simulate",
        help="run DrillString.fmu once; write a CSV and a PNG",
        description=(
            "Run DrillString.fmu from rest and write DIR/simulation.csv (SI units: rad/s, N.m) "
            "and DIR/simulation.png (rpm, kN.m). Example: python -m harness simulate "
            "--set mu_s=0.45 --set mu_k=0.28 --set bitDepth=2700 --out out/run1"
        ),
    )
    s.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="start value of an FMU variable (repeatable); SI units, e.g. omega_c=1.466")
    s.add_argument("--stop-time", type=float, default=120.0, help="record length [s] (120)")
    s.add_argument("--step", type=float, default=0.01, help="communication/sample step [s] (0.01)")
    s.add_argument("--out", default="out/simulate", help="output folder (out/simulate)")
    s.add_argument("--fmu", default=None, help="FMU file (dist/DrillString.fmu)")
    s.set_defaults(func=cmd_simulate)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))
