"""``estimate``: one method on rig data (with its well file) or on a saved record."""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any, Sequence

from estimators.methods import NAMES, method, method_help
from harness.record import Record
from harness.rig_data import MAX_BRIDGE

from .args import (CliError, finite_float, parse_assignments, positive_float,
                   refuse_unless)
from .paths import FIGURE_SUFFIXES, output_file
from .common import (add_rig_columns, estimate_text, network_arg, network_label, read_record,
                     read_rig, rig_columns)

SUMMARY = "estimate the friction factors of rig data or a saved record with one method"
DESCRIPTION = (
    "Run one estimator with its default settings and print mu_s, mu_k, omega_c with\n"
    "their 90% intervals (n/a where the method does not estimate it; 'not identified'\n"
    "with the reason where this record does not identify it; a record the method cannot\n"
    "use gives one line: what is wrong). DATA is rig data (CSV, LAS 2.0 or Parquet of\n"
    "time, omega_td, tau_m and optionally tau_surface) with --well WELL.toml, or a\n"
    "record (.npz) written by the harness. --plot replays the well with the estimate and\n"
    "says how well it fits (docs/well-file.md). Examples:\n"
    "python -m harness estimate rig.csv --well well.toml --method rdf --unit omega_td=rpm\n"
    "  --unit tau_m=kft*lbf --plot fit.png\n"
    "python -m harness simulate --record rec.npz --snr 10 &&\n"
    "python -m harness estimate rec.npz --method rdf")


def add_arguments(e: argparse.ArgumentParser) -> None:
    add_rig_columns(e, "record", "rig data (.csv, .txt, .tsv, .las, .parquet) or a harness "
                    "record (.npz)", "the well file of rig data: its string, survey, damping, "
                    "top drive", False, "time, omega_td, tau_m, tau_surface")
    e.add_argument("--sample-rate", type=positive_float, default=None, metavar="HZ",
                   help="resample the rig data to this rate (default: its own)")
    e.add_argument("--max-bridge", type=finite_float, default=None, metavar="S",
                   help=f"bridge holes in the rig data up to this long by linear interpolation; "
                        f"longer ones split it ({MAX_BRIDGE:g} s)")
    e.add_argument("--plot", type=output_file(FIGURE_SUFFIXES, "a figure"), metavar="PNG",
                   default=None,
                   help="replay the well with the estimate, compare with the data, write the "
                        "figure and say how good the fit is")
    e.add_argument("--method", choices=list(NAMES), required=True, help=method_help())
    e.add_argument("--ml-model", type=Path, default=None, metavar="PATH",
                   help="with --method ml: the network, a model stem or a folder from ml-study "
                        "--well ... --ship (default estimators/ml/models/reference_well, NN2: "
                        "Well B, 1700-2870 m)")
    e.add_argument("--json", action="store_true",
                   help="print one JSON object (estimates, intervals, reasons)")
    e.add_argument("--torque-offset", action="append", default=[], metavar="CHANNEL=N.m",
                   help="a known zero offset of tau_m or tau_surface, subtracted first")
    e.add_argument("--torque-scale", action="append", default=[], metavar="CHANNEL=FACTOR",
                   help="a known scale of tau_m or tau_surface (reading = scale*true + offset)")


def _torque_numbers(items: Sequence[str], option: str) -> dict[str, float]:
    """``CHANNEL=NUMBER`` items of ``--torque-offset``/``--torque-scale``, each a finite number."""
    out = {}
    for name, text in parse_assignments(items, option, "tau_m=120", "CHANNEL").items():
        try:
            value = float(text)
        except ValueError:
            raise CliError(f"{option} {name}={text}: not a number") from None
        refuse_unless(math.isfinite(value), f"{option} {name}={text}: not a finite number")
        out[name] = value
    return out


def _corrected(rec: Record, args: argparse.Namespace) -> Record:
    """The record with the known torque offsets and scales of ``--torque-offset`` and
    ``--torque-scale`` applied (as is without them)."""
    from estimators.sensor import TorqueCorrection, correct_torque

    offset = _torque_numbers(args.torque_offset, "--torque-offset")
    scale = _torque_numbers(args.torque_scale, "--torque-scale")
    if not (offset or scale):
        return rec
    try:
        return correct_torque(rec, TorqueCorrection(offset, scale))
    except ValueError as exc:
        raise CliError(" ".join(str(exc).split())) from None


def _fit(rec: Record, est: Any, assumed_mu_s: float | None, args: argparse.Namespace,
         title: str) -> Any:
    """``--plot``: the fit replay's report (None without it)."""
    if not args.plot:
        return None
    from ..fit_replay import fit_estimate

    try:
        return fit_estimate(rec, est, assumed_mu_s, args.plot, title)
    except ValueError as exc:
        raise CliError(f"--plot: {exc}") from None


def _say_fit(fit: Any, png: str) -> None:
    print(f"fit (replay with mu_s {fit.friction['mu_s']:.4f} {fit.settings['mu_s_source']}, "
          f"mu_k {fit.friction['mu_k']:.4f}): {fit.sentence}; wrote {png}")


def _network_used(network: Path | None, est: Any) -> Path | None:
    """The network named by --ml-model, else the one the estimator chose for the record."""
    chosen = est.diagnostics.get("model") if network is None else None
    return Path(chosen) if isinstance(chosen, str) and chosen != "in-memory" else network


def _record(args: argparse.Namespace, network: Path | None) -> int:
    """A saved record (.npz)."""
    for flag, value in (("--column", args.column), ("--unit", args.unit),
                        ("--sample-rate", args.sample_rate), ("--max-bridge", args.max_bridge)):
        refuse_unless(not value, f"{flag} is for rig data (CSV, LAS, Parquet) with --well; "
                                 f"{args.record} is a harness record")
    rec = _corrected(read_record(args.record), args)
    m = method(args.method)
    est = m.run(rec, m.setup(network=network))
    network = _network_used(network, est)
    fit = _fit(rec, est, None, args, args.record.name)
    if args.json:
        from ..field import estimate_document

        print(json.dumps(estimate_document(est, network=network, fit=fit)))
        return 0
    if network is not None:
        print(f"network: {network_label(network)}")
    print("\n".join(estimate_text(est)))
    if rec.true_friction:
        tf = rec.true_friction
        fmt = lambda x: "n/a" if x is None else f"{x:.4f}"  # noqa: E731
        print(f"true:  mu_s {fmt(tf.get('mu_s'))}  mu_k {fmt(tf.get('mu_k'))}")
    if fit is not None:
        _say_fit(fit, args.plot)
    return 0


def _rig_data(args: argparse.Namespace, network: Path | None) -> int:
    """``estimate DATA --well WELL.toml``: rig data (CSV, LAS, Parquet) through one estimator,
    on the pieces of the data it can use (:mod:`workflows.field`)."""
    from estimators import EstimationError
    from harness.well_file import read_well_file

    from ..field import estimate_document, estimate_rig_data

    refuse_unless(args.well is not None, f"{args.record} is rig data: give its well with "
                                         "--well WELL.toml (docs/well-file.md)")
    wf = read_well_file(args.well)
    columns, units = rig_columns(args)
    rig = read_rig(args.record, wf, columns, units, sample_rate=args.sample_rate,
                   max_bridge=MAX_BRIDGE if args.max_bridge is None else args.max_bridge)
    rig = replace(rig, segments=[_corrected(r, args) for r in rig.segments])
    try:
        fe = estimate_rig_data(rig, args.method, ml_model=network)
    except EstimationError as exc:
        raise EstimationError(f"{args.record}: {exc}") from None
    est = fe.estimate
    network = _network_used(network, est)
    fit = _fit(rig.segments[fe.replay_segment], est, wf.mu_s, args,
               f"{wf.name}, {args.record.name}")
    if args.json:
        print(json.dumps(estimate_document(est, network=network, fit=fit, well=wf.describe(),
                                           data=rig.report.to_dict(), **fe.as_dict()),
                         default=float))
        return 0
    rep = rig.report
    print(f"data: {args.record} ({rep.format}, {rep.rows} rows; " + ", ".join(
        f"{ch} <- '{col}' [{rep.units.get(ch)}]" for ch, col in rep.columns.items()) + ")")
    for line in rig.summary():
        print(f"  {line}")
    if network is not None:
        print(f"network: {network_label(network)}")
    print(f"{est.method} on {fe.how}")
    print("\n".join(estimate_text(est)))
    if fit is not None:
        _say_fit(fit, args.plot)
    return 0


def run(args: argparse.Namespace) -> int:
    network = network_arg(args.ml_model, [args.method], None)
    if args.well or args.record.suffix.lower() != ".npz":
        return _rig_data(args, network)
    return _record(args, network)
