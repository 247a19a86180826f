"""``compare``: the main job, Tables II/III: the estimators on N noisy runs per case."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any, Sequence

from estimators.methods import NAMES, PAPER_METHODS, method, method_help
from harness.campaign_spec import MAX_RUNS

from .. import cases
from .args import (add_cluster_options, add_resume_options, compute_options, finite_float,
                   nonnegative_int, positive_float, positive_int, refuse_unless, whole_steps)
from .paths import output_dir
from .common import network_arg

SUMMARY = "the main job: Tables II/III, the three estimators on N noisy runs per case"
DESCRIPTION = (
    "For each case, N noisy runs (noise seeds), each estimated by the adaptive observer\n"
    "(600 s record), the RDF and the ML estimator (its first 120 s, same noise seed),\n"
    "on a local dask cluster with a progress bar; one file per run in\n"
    "DIR/cases/<case>/runs/ (a re-run resumes; failures are recorded). Writes\n"
    "DIR/compare.json (mean, std, bias, RMSE, n, the paper's mean and std, runtime per\n"
    "estimate), DIR/report.md (Tables II/III beside the paper's) and DIR/figures/.\n"
    "Exit status 0 when every run is done and estimated, 3 when some failed or are\n"
    "pending, 2 on a usage error.")
EPILOG = "example: python -m harness compare --case 1 --case 2 --runs 75 --out out/compare"


def add_arguments(k: argparse.ArgumentParser) -> None:
    k.add_argument("--case", action="append", choices=list(cases.CASES), default=None,
                   help=f"a case (repeatable; default: {', '.join(cases.CASES)})")
    k.add_argument("--runs", type=positive_int, default=cases.N_RUNS,
                   help=f"noisy runs per case ({cases.N_RUNS}, the paper's)")
    k.add_argument("--out", type=output_dir("compare"), required=True, metavar="DIR",
                   help="output folder (resumed if it exists)")
    add_cluster_options(k, progress="no progress bars")
    k.add_argument("--snr", type=finite_float, default=cases.SNR_DB,
                   help=f"SNR of the noise [dB] ({cases.SNR_DB:g})")
    k.add_argument("--first-seed", type=nonnegative_int, default=0, help="first noise seed (0)")
    k.add_argument("--observer-duration", type=positive_float, default=cases.OBSERVER_DURATION,
                   help=f"simulated record, the observer's [s] ({cases.OBSERVER_DURATION:g})")
    k.add_argument("--duration", type=positive_float, default=cases.SHORT_DURATION,
                   help=f"the RDF's and ML estimator's record, its first part [s] "
                        f"({cases.SHORT_DURATION:g})")
    k.add_argument("--method", action="append", choices=list(NAMES), default=None,
                   help=f"an estimator (repeatable; default the paper's three: "
                        f"{', '.join(PAPER_METHODS)}): {method_help()}")
    k.add_argument("--ml-model", type=Path, default=None, metavar="PATH",
                   help="the ML network (default estimators/ml/models/case_depth_2500m)")
    add_resume_options(k, "continue in DIR although it was made with other settings")
    k.add_argument("--no-report", action="store_true",
                   help="compare.json only: no report, no figures")


def _check_compare_args(args: argparse.Namespace, methods: Sequence[str]) -> None:
    refuse_unless(args.runs <= MAX_RUNS, f"--runs {args.runs}: a campaign lists at most "
                                         f"{MAX_RUNS:.0e} runs (one per noise seed of a case)")
    refuse_unless(len(set(methods)) == len(methods), f"--method: each once, got {list(methods)}")
    refuse_unless(len(set(args.case or ())) == len(args.case or ()),
                  f"--case: each once, got {args.case}")
    refuse_unless(args.duration <= args.observer_duration,
                  f"--duration {args.duration:g} is longer than --observer-duration "
                  f"{args.observer_duration:g}: the short record is the first part of the long one")
    whole_steps(args.observer_duration, 1.0 / cases.SAMPLE_RATE, "--observer-duration",
                "sample step")
    whole_steps(args.duration, 1.0 / cases.SAMPLE_RATE, "--duration", "sample step")
    _check_record_lengths(args, methods)


def _check_record_lengths(args: argparse.Namespace, methods: Sequence[str]) -> None:
    """Refuse record lengths shorter than what a method needs (its descriptor's
    ``min_duration`` on the cases' well), before any run: every method below its minimum by
    name, with the option that sets its record."""
    well = cases.case_well()
    short = []
    for name in methods:
        m = method(name)
        flag, given = (("--observer-duration", args.observer_duration) if m.record == "long"
                       else ("--duration", args.duration))
        need = m.minimum_duration(well, cases.SAMPLE_RATE)
        if given < need:
            short.append(f"{name} needs at least {need:.4g} s ({flag} {given:g})")
    refuse_unless(not short, "records too short for these methods (each would refuse every "
                             "record): "
                             + "; ".join(short))


def _say_compare_outcome(res: Any) -> int:
    for c, cs in res.cases.items():
        for m, ms in cs["methods"].items():
            if ms["n_failed"]:
                first = ms["errors"][0]
                print(f"case {c}: {m} refused {ms['n_failed']} of {ms['n_ok'] + ms['n_failed']} "
                      f"records, e.g. seed {first['seed']}: {first['error']}")
    doc = res.doc
    print(f"runs: {doc['wall_s']:.0f} s wall on {doc['workers'] or 'no'} dask workers; total "
          f"{doc['total_wall_s']:.0f} s; load average {doc['machine']['load_avg_start']} -> "
          f"{doc['machine']['load_avg_end']}")
    print(f"wrote {res.out / 'compare.json'}" + (f" and {res.report}" if res.report else ""))
    lost = sum(s.get("lost_runs", 0) for s in doc["campaigns"].values())
    if lost:
        print(f"the compute cluster was lost: {lost} runs stay pending; run the same command "
              "again to resume")
    incomplete = any(cs["n_done"] < cs["n_runs"] for cs in res.cases.values())
    failed = any(ms["n_failed"] for cs in res.cases.values() for ms in cs["methods"].values())
    return 3 if incomplete or failed else 0


def run(args: argparse.Namespace) -> int:
    from estimators.ml.estimator import CASE_DEPTH_MODEL

    from ..compare import CompareConfig, run_compare
    from ..report import summary_table

    methods = tuple(args.method or PAPER_METHODS)
    compute = compute_options(args)
    _check_compare_args(args, methods)
    model = network_arg(args.ml_model, methods, CASE_DEPTH_MODEL)
    cfg = CompareConfig(
        cases=tuple(args.case or cases.CASES), runs=args.runs, first_seed=args.first_seed,
        snr_db=args.snr, observer_duration=args.observer_duration,
        short_duration=args.duration, methods=methods,
        ml_model=str(model) if model is not None else None,
    )
    command = shlex.join(["python", "-m", "harness", *sys.argv[1:]]) \
        if sys.argv[1:2] == ["compare"] else None
    res = run_compare(cfg, args.out, compute=compute, figures=not args.no_report,
                      command=command, say=print)
    print()
    print(summary_table(res.doc))
    print()
    return _say_compare_outcome(res)
