"""``well show``: what a well file says, and its figures; ``well sample``: wells drawn from the
prior of wells (``wells`` is the same command)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from harness.campaign_spec import MAX_RUNS

from .args import OneLineParser, existing_file, nonnegative_int, positive_int, refuse_unless
from .paths import check_output_dir, output_dir

SUMMARY = "a well file: what follows from it (well show); random wells (well sample)"
DESCRIPTION = ("Commands on well files (docs/well-file.md): well show WELL.toml [--out DIR]; "
               "well sample N --out DIR [--seed S] (also: wells sample ...).")
SAMPLE_HELP = "draw N wells from the prior of wells and write their well files and surveys"
SAMPLE_DESCRIPTION = (
    "Draw N random, physically sensible wells from the prior of wells (docs/well-prior.md: "
    "bit depth 1000-6000 m; vertical, J, S and horizontal surveys; 2-5 sections; both "
    "normal-force models; top drives, omega_c, damping and the friction pair over documented "
    "ranges) and write DIR/well_XXXX.toml, DIR/survey_XXXX.csv and DIR/index.json (every drawn "
    "value and the classes). The same seed gives the same files. "
    "Example: python -m harness wells sample 20 --out out/wells --seed 3")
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
    ws.add_argument("--out", type=output_dir("well show"), metavar="DIR", default=None,
                    help="folder of the figures (out/well/<file name>)")
    ws.set_defaults(func=run_show)
    wp = wsub.add_parser("sample", parents=[common], help=SAMPLE_HELP,
                         description=SAMPLE_DESCRIPTION)
    wp.add_argument("n", type=positive_int, metavar="N", help="how many wells to draw")
    wp.add_argument("--out", type=output_dir("well sample"), metavar="DIR", required=True,
                    help="folder for the files (created)")
    wp.add_argument("--seed", type=nonnegative_int, default=0, metavar="S",
                    help="seed (default 0); well i of seed S is the same whatever N is")
    wp.set_defaults(func=run_sample)


def run_show(args: argparse.Namespace) -> int:
    """``well show WELL.toml``: what the well file says, and its figures."""
    from harness.plots import plot_normal_force, plot_well_path
    from harness.well_file import read_well_file

    from ..field import describe_well

    out = args.out or check_output_dir(Path("out") / "well" / args.well_file.stem, "well show")
    wf = read_well_file(args.well_file)
    for line in describe_well(wf):
        print(line)
    labels = [s.name for s in reversed(wf.sections)]
    a = plot_well_path(wf.well(), out / "well_path.png", title=wf.name, labels=labels)
    b = plot_normal_force(wf.well(), out / "normal_force.png", labels=labels)
    print(f"\nwrote {a} and {b}")
    return 0


def run_sample(args: argparse.Namespace) -> int:
    """``well sample N --out DIR [--seed S]``: draw wells, write them, one line per well."""
    from harness.units import RPM
    from harness.well_prior import write_sample

    refuse_unless(args.n <= MAX_RUNS, f"N = {args.n}: a campaign takes at most {MAX_RUNS:.0e} "
                                      "runs, so at most that many wells are drawn at once")
    drawn = write_sample(args.n, args.out, args.seed)
    for w in drawn.wells:
        sections = ", ".join(s.name for s in w.sections)
        print(f"{w.name}: bit {w.bit_depth:7.1f} m, {w.shape:<10} {w.trajectory}/{w.depth_class}/"
              f"{w.normal_force_model}, {w.set_point / RPM:5.1f} rpm, mu_s {w.mu_s:.3f} mu_k "
              f"{w.mu_k:.3f}; {len(w.sections)} sections: {sections}")
    print(f"\nwrote {len(drawn.files)} well files and surveys to {drawn.folder} (seed "
          f"{args.seed}); what was drawn: {drawn.index}")
    return 0
