"""What several commands share: a subcommand's parser, the FMU and record arguments, the
network rule, and the text of an estimate."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

from estimators.methods import METHODS, method
from harness.fmu import check_fmi2, default_fmu, enumeration_items, read_fmu_description
from harness.record import Record, RecordFileError, load_record
from harness.start_values import check_start_values
from harness.units import RPM

from .args import CliError, parse_assignments, refuse_unless

if TYPE_CHECKING:
    from estimators.base import FrictionEstimate

#: A command's function: the parsed arguments -> exit status.
Command = Callable[[argparse.Namespace], int]


def subcommand(sub: Any, common: argparse.ArgumentParser, name: str, func: Command | None,
               summary: str, description: str, epilog: str | None = None,
               aliases: Sequence[str] = ()) -> argparse.ArgumentParser:
    """A subcommand's parser with its help, ``--debug`` and ``func`` (also named ``aliases``)."""
    parser = sub.add_parser(name, parents=[common], help=summary, description=description,
                            epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter,
                            aliases=list(aliases))
    parser.set_defaults(func=func)
    return parser


def model_description(fmu: Path) -> Any:
    """The model description of an FMI 2.0 FMU (:func:`harness.fmu.read_fmu_description`)."""
    md = read_fmu_description(fmu)
    check_fmi2(md, fmu)
    return md


def fmu_arg(path: Path | None, name: str = "DrillString") -> Path:
    """``--fmu``, or the built FMU ``name``."""
    if path is not None:
        return path
    try:
        return default_fmu(name)
    except FileNotFoundError as exc:
        raise CliError(str(exc)) from None


def start_values_of(items: Sequence[str], fmu: Path) -> dict[str, Any]:
    """``--set`` items checked against the FMU's XML (type, causality, limits)."""
    md = model_description(fmu)
    enums = enumeration_items(fmu, md)
    out = {}
    for name, text in parse_assignments(items).items():
        try:
            out.update(check_start_values(md, {name: text}, enums))
        except ValueError as exc:
            raise CliError(f"--set {name}={text}: {exc}") from None
    return out


def read_record(path: Path) -> Record:
    """A harness record file, or a one-line error."""
    try:
        return load_record(path)
    except RecordFileError as exc:
        raise CliError(str(exc)) from None


def network_arg(path: Path | None, methods: Sequence[str], default: Path | None) -> Path | None:
    """The network of ``--ml-model`` for the methods that take one (their descriptor's
    ``network``; ``default`` when it is not given: None lets the estimator choose per
    record), None when no such method runs; refused
    when given for methods that take none, or when no trained network is there."""
    takers = [m for m in methods if method(m).network is not None]
    named = ", ".join(m.name for m in METHODS if m.network is not None)
    if path is None:
        return default if takers else None
    refuse_unless(bool(takers), f"--ml-model {path} is for --method {named}, which is not run")
    from estimators.ml.model_io import model_stem

    stem = model_stem(path)
    refuse_unless(stem.with_suffix(".json").is_file() and stem.with_suffix(".npz").is_file(),
                  f"--ml-model {path}: no trained network there (expected {stem}.json and "
                  f"{stem}.npz, e.g. estimators/ml/models/reference_well)")
    return stem


def network_label(stem: Path) -> str:
    """A network's path and what it was trained on."""
    from estimators.ml.estimator import get_model

    info = get_model(stem).info
    ds = info.get("dataset", {}).get("spec", {})
    trained = f", trained on {ds['name']}" if ds.get("name") else ""
    return f"{stem}{trained}"


def _parameter_text(est: FrictionEstimate, name: str, unit: float = 1.0, fmt: str = ".4f",
                    suffix: str = "") -> str:
    value = getattr(est, name)
    if value is None:
        return f"{name} {'not identified' if name in est.reasons else 'n/a'}"
    lo, hi = est.intervals[name]
    return f"{name} {value / unit:{fmt}}{suffix} [{lo / unit:{fmt}}, {hi / unit:{fmt}}]"


def estimate_text(est: FrictionEstimate) -> list[str]:
    """Each parameter with its 90% interval ("n/a": the method does not estimate it), then
    one line per parameter not identified with the reason."""
    lines = [f"{est.method}: {_parameter_text(est, 'mu_s')}  {_parameter_text(est, 'mu_k')}  "
             f"{_parameter_text(est, 'omega_c', RPM, '.2f', ' rpm')}  ({est.runtime:.2f} s; "
             f"[...]: {est.level:.0%} intervals)"]
    lines += [f"  {name} not identified: {why}" for name, why in est.reasons.items()]
    zero = est.diagnostics.get("torque_zero")
    if zero is not None:
        lines.append(f"  {zero.describe()} (not applied; --torque-offset applies an offset)")
    return lines


#: The rig reader's parameters (harness.rig_data.read_rig_segments) as the commands' flags.
RIG_FLAGS = {"columns": "--column", "units": "--unit", "sample_rate": "--sample-rate",
             "max_bridge": "--max-bridge", "max_frozen": "--max-frozen"}


def rig_flag(name: str, key: str | None, value: str | None) -> str:
    """A reader's parameter as its flag: ``units["tau_m"] = "x"`` -> ``--unit tau_m=x``."""
    flag = RIG_FLAGS.get(name, name)  # a parameter without a flag keeps its name
    if key is not None:
        return f"{flag} {key}={'...' if value is None else value}"
    return flag if value is None else f"{flag} {value}"


def add_rig_columns(p: argparse.ArgumentParser, dest: str, data: str, well: str,
                    well_required: bool, channels: str) -> None:
    """The arguments of the commands that read rig data: the file (argument ``dest``,
    ``data`` its help), its ``--well`` (``well`` its help), and ``--column`` and ``--unit``
    (``channels``: the channels the command reads)."""
    from .args import existing_file

    p.add_argument(dest, type=existing_file, metavar="DATA", help=data)
    p.add_argument("--well", type=existing_file, metavar="WELL.toml", default=None,
                   required=well_required, help=well)
    p.add_argument("--column", action="append", default=[], metavar="CHANNEL=HEADER",
                   help=f"the column of a channel ({channels}); default: the channel's name "
                        "(repeatable)")
    p.add_argument("--unit", action="append", default=[], metavar="CHANNEL=UNIT",
                   help="the unit of a channel (pint: rpm, ft*lbf, kN*m, kft*lbf, ft, ms ...); "
                        "default: a header's [UNIT], the LAS/Parquet unit, else SI (repeatable)")


def rig_columns(args: argparse.Namespace) -> tuple[dict[str, str], dict[str, str]]:
    """The ``--column`` and ``--unit`` items of a command, checked."""
    return (parse_assignments(args.column, "--column", "omega_td=TD_RPM", "CHANNEL"),
            parse_assignments(args.unit, "--unit", "omega_td=rpm", "CHANNEL"))


def read_rig(path: Path, well: Any, columns: dict[str, str], units: dict[str, str],
             **kwargs: Any) -> Any:
    """:func:`harness.rig_data.read_rig_segments`, its errors naming this command's flags."""
    from harness.rig_data import RigDataError, read_rig_segments, rename_parameters

    try:
        return read_rig_segments(path, well, columns, units, **kwargs)
    except RigDataError as exc:  # the reader names its parameters; say the flags
        raise RigDataError(rename_parameters(str(exc), rig_flag)) from None


__all__ = ["Command", "estimate_text", "fmu_arg", "model_description", "network_arg",
           "network_label", "read_record", "read_rig", "rig_columns", "rig_flag",
           "add_rig_columns", "start_values_of",
           "subcommand"]
