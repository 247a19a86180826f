"""``rdf``: the recursive dynamics framework (Algorithm 2) on a saved record."""

from __future__ import annotations

import argparse

from .args import existing_file
from .paths import FIGURE_SUFFIXES, output_file
from .common import estimate_text, read_record

SUMMARY = "recursive dynamics framework estimator (Algorithm 2) on a saved record"
DESCRIPTION = (
    "Estimate mu_k and omega_c from a record saved by the harness (.npz), using\n"
    "tau_surface and omega_td (or only tau_m with --torque motor). Example:\n"
    "python -m harness rdf out/campaign/runs/0000-abc.npz --plot s_curve.png")


def add_arguments(r: argparse.ArgumentParser) -> None:
    r.add_argument("record", type=existing_file, help="a record file (.npz) written by the harness")
    r.add_argument("--torque", choices=["surface", "motor"], default="surface",
                   help="surface: tau_surface (default); motor: rebuild it from tau_m")
    r.add_argument("--fit-damping", action="store_true", help="fit k_t jointly with mu_k")
    r.add_argument("--plot", type=output_file(FIGURE_SUFFIXES, "a figure"), metavar="PNG",
                   help="write the S-versus-bound curve")


def run(args: argparse.Namespace) -> int:
    from estimators.rdf import RdfConfig, estimate
    from estimators.rdf.plot import plot_s_curve

    rec = read_record(args.record)
    est = estimate(rec, RdfConfig(torque=args.torque, fit_damping=args.fit_damping))
    d = est.diagnostics
    print("\n".join(estimate_text(est)))
    print(f"  samples {d['samples_used']}, residual {d['residual_rms']:.0f} N.m")
    if args.plot:
        plot_s_curve(est, args.plot)
        print(f"wrote {args.plot}")
    return 0
