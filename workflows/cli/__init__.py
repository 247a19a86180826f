"""Command line: ``python -m harness COMMAND --help`` (installed: ``drillstring COMMAND``).

One module per command (parse its arguments, one library call, print); the work is in the
``workflows`` modules. One error path (:mod:`workflows.cli.args`): every argument is parsed and
checked before any work (types and ranges; start values against the FMU's XML); a user mistake
prints one line ``error: ...`` and exits with status 2; ``--debug`` shows the traceback. Exit
status 0 means done, 3 a campaign or comparison left runs failed or pending, 1 an unexpected
error, 130 interrupted, 141 the output closed early (``| head``).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from typing import Sequence

from harness.campaign_folder import FolderLocked, SpecMismatch
from harness.campaign_spec import CampaignSpecError
from harness.fmu import FmuError
from harness.record import RecordFileError
from harness.rig_data import RigDataError
from harness.well_file import WellFileError

from . import campaign, compare, estimate, log, ml_study, rdf, simulate, well
from .args import CliError, OneLineParser
from .common import subcommand

#: The commands, in the help's order: name -> module (SUMMARY, DESCRIPTION, add_arguments,
#: run; EPILOG where it has one).
COMMANDS = {"simulate": simulate, "campaign": campaign, "ml-study": ml_study, "rdf": rdf,
            "compare": compare, "estimate": estimate, "log": log}


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true",
                        help="on an error, show the Python traceback too")
    p = OneLineParser(prog="python -m harness", parents=[common],
                      description="Run the drill-string FMU and friction estimators.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser,
                           metavar="COMMAND")
    for name, mod in COMMANDS.items():
        mod.add_arguments(subcommand(sub, common, name, mod.run, mod.SUMMARY, mod.DESCRIPTION,
                                     getattr(mod, "EPILOG", None)))
    well.add_arguments(subcommand(sub, common, "well", None, well.SUMMARY, well.DESCRIPTION,
                                  aliases=("wells",)), common)
    return p


def _user_errors() -> tuple[type[BaseException], ...]:
    """Exceptions that mean "what you gave cannot be used", each with a message that says why."""
    from estimators.base import EstimationError

    from ..compare import ExperimentMismatch

    return (CliError, EstimationError, FmuError, FolderLocked, SpecMismatch, ExperimentMismatch,
            RecordFileError, WellFileError, RigDataError, CampaignSpecError)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 done, 2 a user mistake, 3 runs failed
    or pending, 1 an unexpected error, 130 interrupted, 141 stdout closed)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except KeyboardInterrupt:
        print("error: interrupted; what was written stays, a re-run resumes", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout closed early (| head): stop quietly, as cat does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as exc:
        if debug:
            traceback.print_exc()
        one_line = " ".join(str(exc).split())
        if isinstance(exc, _user_errors()):
            print(f"error: {one_line}", file=sys.stderr)
            return 2
        print(f"error: unexpected {type(exc).__name__}: {one_line} (a bug? --debug shows the "
              "traceback)", file=sys.stderr)
        return 1


def console() -> None:
    """The installed console script ``drillstring`` (and ``python -m harness``)."""
    status = main()
    if status == 130:
        _leave_now(status)
    sys.exit(status)


def _leave_now(status: int) -> None:
    """Exit at once after an interrupt: without dask's exit handlers, which wait for the
    workers and log every one lost. Logging is turned off, the worker processes (they ignore
    SIGINT) are killed, then the named semaphores released as a normal exit does
    (multiprocessing's finalisers), so its resource tracker has no leak to report."""
    import logging
    import multiprocessing
    import multiprocessing.util

    logging.disable(logging.CRITICAL)  # dask's scheduler would log each worker it loses
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        for child in multiprocessing.active_children():
            child.kill()
        multiprocessing.util._run_finalizers(0)  # noqa: SLF001 - what its atexit hook runs
    finally:
        os._exit(status)


__all__ = ["COMMANDS", "build_parser", "console", "main"]
