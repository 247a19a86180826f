"""``well show``: what a well file says, and its figures."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .args import OneLineParser, existing_file

SUMMARY = "a well file: what follows from it (well show)"
DESCRIPTION = "Commands on a well file (docs/well-file.md): well show WELL.toml [--out DIR]."
SHOW_HELP = "sections, wave travel time, Coulomb integral, impedances, FMU start values"
SHOW_DESCRIPTION = (
    "Read and check a well file (docs/well-file.md), print what follows from it (the "
    "sections and their lengths, wave speeds and impedances, the surface-to-bit travel "
    "time, the Coulomb integral C = int r_o F_N ds, the top drive, the FMU start "
    "values) and draw the well path in 3D and the normal force along the string. "
    "Example: python -m harness well show examples/example_well.toml")


def add_arguments(w: argparse.ArgumentParser, common: argparse.ArgumentParser) -> None:
    wsub: Any = w.add_subparsers(dest="well_command", required=True, parser_class=OneLineParser,
                                 metavar="SUBCOMMAND")
    ws = wsub.add_parser("show", parents=[common], help=SHOW_HELP, description=SHOW_DESCRIPTION)
    ws.add_argument("well_file", type=existing_file, metavar="WELL.toml", help="the well file")
    ws.add_argument("--out", metavar="DIR", default=None,
                    help="folder of the figures (out/well/<file name>)")
    ws.set_defaults(func=run_show)


def run_show(args: argparse.Namespace) -> int:
    """``well show WELL.toml``: what the well file says, and its figures."""
    from harness.plots import plot_normal_force, plot_well_path
    from harness.well_file import read_well_file

    from ..field import describe_well

    wf = read_well_file(args.well_file)
    for line in describe_well(wf):
        print(line)
    out = Path(args.out) if args.out else Path("out") / "well" / args.well_file.stem
    labels = [s.name for s in reversed(wf.sections)]
    a = plot_well_path(wf.well(), out / "well_path.png", title=wf.name, labels=labels)
    b = plot_normal_force(wf.well(), out / "normal_force.png", labels=labels)
    print(f"\nwrote {a} and {b}")
    return 0
