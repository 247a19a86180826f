"""The command line's one error path: argument types, checks before any work, one-line errors.

Every user mistake ends in :class:`CliError`; :func:`workflows.cli.main` prints it as one line
``error: ...`` (naming the argument, the value and what would be right) and exits with status
2. argparse's own errors take the same path (:class:`OneLineParser`).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any, Callable, Sequence

from harness.cluster import ComputeOptions
from harness.simulation import MAX_SAMPLES

class CliError(Exception):
    """A user mistake: printed as ``error: <message>``, exit status 2."""


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are :class:`CliError` (one line, no usage dump)."""

    def error(self, message: str) -> Any:  # argparse calls this for every parse error
        prog = self.prog.split()[-1] if self.prog else ""
        hint = f" (see {self.prog} --help)" if prog else ""
        raise CliError(f"{message}{hint}")


def _number(kind: Callable[[str], Any], text: str, what: str) -> Any:
    try:
        value = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if isinstance(value, float) and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return value


def finite_float(text: str) -> float:
    """A finite number."""
    return _number(float, text, "a finite number")


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _number(float, text, "a number > 0")
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    value = _number(int, text, "a whole number >= 1")
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def nonnegative_int(text: str) -> int:
    """A whole number >= 0."""
    value = _number(int, text, "a whole number >= 0")
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return value


def int_at_least(low: int) -> Callable[[str], int]:
    """A type: a whole number >= ``low``."""
    def parse(text: str) -> int:
        value = _number(int, text, f"a whole number >= {low}")
        if value < low:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {low}, got {text!r}")
        return value

    parse.__name__ = f"int_at_least_{low}"
    return parse


def existing_file(text: str) -> Path:
    """A path to a file that exists."""
    p = Path(text)
    if not p.exists():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    if not p.is_file():
        raise argparse.ArgumentTypeError(f"{text}: not a file")
    return p


def scheduler_address(text: str) -> str:
    """A dask scheduler address, ``tcp://HOST:PORT`` (or another protocol's)."""
    proto, sep, rest = text.partition("://")
    host, colon, port = rest.rpartition(":")
    if not sep or not proto or not colon or not host or not port.isdigit():
        raise argparse.ArgumentTypeError(f"expected an address such as tcp://10.0.0.5:8786, "
                                         f"got {text!r}")
    return text


def whole_steps(stop_time: float, step: float, stop_flag: str = "--stop-time",
                step_flag: str = "--step") -> int:
    """The number of steps of ``step`` in ``stop_time``; refused when it is not whole or when
    the record would exceed :data:`MAX_SAMPLES`."""
    n = round(stop_time / step)
    if n < 1 or abs(n * step - stop_time) > 1e-9 * max(1.0, stop_time):
        fit = stop_time / max(1, math.ceil(stop_time / step))
        raise CliError(f"{stop_flag} {stop_time:g} is not a whole number of {step_flag} "
                       f"{step:g} steps ({stop_time / step:.6g}); e.g. {step_flag} {fit:.6g}")
    if n + 1 > MAX_SAMPLES:
        raise CliError(f"{stop_flag} {stop_time:g} at {step_flag} {step:g} is {n + 1:.3g} "
                       f"samples; at most {MAX_SAMPLES:.0e} per record")
    return n


def refuse_unless(condition: bool, message: str) -> None:
    """A :class:`CliError` with ``message`` unless ``condition``."""
    if not condition:
        raise CliError(message)


def add_cluster_options(p: argparse.ArgumentParser, default_workers: str = "one per core",
                        progress: str = "no progress bar") -> None:
    """``--workers``, ``--scheduler`` and ``--no-progress`` of the commands that run on dask."""
    p.add_argument("--workers", type=nonnegative_int, default=None, metavar="N",
                   help=f"local dask worker processes (default: {default_workers}; 0: serial, "
                        "in this process)")
    p.add_argument("--scheduler", type=scheduler_address, metavar="ADDR", default=None,
                   help="address of a running dask scheduler, e.g. tcp://10.0.0.5:8786 "
                        "(its workers need this project installed; the FMUs are sent to them)")
    p.add_argument("--no-progress", action="store_true", help=progress)


def add_resume_options(p: argparse.ArgumentParser, force_help: str) -> None:
    """``--retry-failed`` and ``--force`` of the commands that resume an output folder."""
    p.add_argument("--retry-failed", action="store_true",
                   help="re-run runs recorded as failed (by default they are skipped)")
    p.add_argument("--force", action="store_true", help=force_help)


def compute_options(args: argparse.Namespace, default_workers: int | None = None) -> ComputeOptions:
    """The one :class:`~harness.cluster.ComputeOptions` of a command, from the cluster, resume
    and batch options it has, checked."""
    scheduler = getattr(args, "scheduler", None)
    workers = args.workers
    refuse_unless(scheduler is None or workers is None,
                  f"--workers {workers} and --scheduler {scheduler}: give one (the "
                  "scheduler's workers do the work)")
    if workers is None and scheduler is None:
        workers = default_workers
    return ComputeOptions(workers=workers, scheduler=scheduler,
                          progress=not getattr(args, "no_progress", False),
                          retry_failed=getattr(args, "retry_failed", False),
                          force=getattr(args, "force", False),
                          batch_size=getattr(args, "batch_size", None))


def parse_assignments(items: Sequence[str], option: str = "--set", example: str = "mu_s=0.45",
                      key: str = "NAME") -> dict[str, str]:
    """The ``KEY=VALUE`` items of a repeatable option (``--set``, ``--column``, ``--unit``):
    ``["mu_s=0.45", "surveyFile=a.csv"]`` -> ``{"mu_s": "0.45", ...}``, names and values
    stripped, each name once, no empty value. Texts: the FMU's types and limits are applied by
    :func:`harness.start_values.check_start_values`, a rig file's columns and units by
    :mod:`harness.rig_data`."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, text = (x.strip() for x in item.partition("="))
        refuse_unless(bool(sep and name and text), f"{option} {item!r}: expected {key}=VALUE, "
                                                   f"e.g. {option} {example}")
        refuse_unless(name not in out, f"{option} {name} is given twice ({out.get(name)!r} "
                                       f"and {text!r})")
        out[name] = text
    return out


__all__ = ["CliError", "FIGURE_SUFFIXES", "FOLDER_KINDS", "MAX_SAMPLES", "OneLineParser",
           "add_cluster_options", "add_resume_options", "check_output_dir", "compute_options",
           "existing_file", "finite_float", "folder_kind", "output_dir", "output_file",
           "int_at_least", "nonnegative_int", "parse_assignments", "positive_float",
           "positive_int", "refuse_unless", "scheduler_address", "whole_steps"]
