"""``ml-study``: the ML estimator's datasets, training and generalisation study."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import cases
from harness.campaign_spec import MAX_RUNS

from .args import (compute_options, existing_file, int_at_least, nonnegative_int, positive_float,
                   positive_int, refuse_unless)
from .paths import output_dir

SUMMARY = "ML estimator: DS1/DS2/TS datasets, NN1/NN2 generalisation study, Tables II/III"
DESCRIPTION = (
    "Generate the paper's ML datasets (DS1, DS2, TS and a training set at the case\n"
    "depth 2500 m) through campaigns into DIR (resumed if there), train NN1 (DS1),\n"
    "NN2 (DS2) and NN-case with k-fold cross-validation, score NN1/NN2 on TS (R2, MAE,\n"
    "inside/outside DS1's depth range, scatter plots as Figures 2-3) and apply NN-case\n"
    "to 75 noisy runs of cases 1, 2 and 1-text. Writes DIR/report.md, DIR/metrics.json,\n"
    "DIR/models/, DIR/fig2_nn1_ts_scatter.png, DIR/fig3_nn2_ts_scatter.png.\n"
    "See docs/ml.md.")


def add_arguments(m: argparse.ArgumentParser) -> None:
    m.add_argument("--out", type=output_dir("ml-study"), required=True, metavar="DIR",
                   help="output folder (e.g. out/ml)")
    m.add_argument("--workers", type=nonnegative_int, default=2, metavar="N",
                   help="dask worker processes for the campaigns (2; 0: serial)")
    m.add_argument("--scale", type=positive_float, default=1.0,
                   help="fraction of the paper's dataset sizes (1.0: 1000/1000/125 points)")
    m.add_argument("--folds", type=int_at_least(2), default=5, help="cross-validation folds (5)")
    m.add_argument("--steps", type=positive_int, default=2000, help="full-batch Adam steps (2000)")
    m.add_argument("--lr", type=positive_float, default=0.01,
                   help="constant Adam learning rate (0.01)")
    m.add_argument("--seed", type=nonnegative_int, default=0,
                   help="seed of the initial weights (0)")
    m.add_argument("--case-runs", type=int_at_least(2), default=cases.N_RUNS,
                   help=f"noisy runs per test case ({cases.N_RUNS})")
    m.add_argument("--retrain", action="store_true",
                   help="train again even if DIR/models holds models of the same data")
    m.add_argument("--ship", action="store_true",
                   help="copy NN2 and NN-case to estimators/ml/models/ (the shipped models)")
    m.add_argument("--no-progress", action="store_true", help="no progress bars")
    m.add_argument("--well", type=existing_file, metavar="WELL.toml", default=None,
                   help="train for this well instead (a campaign on it, then training; "
                        "--ship writes DIR/model.{npz,json} for --ml-model DIR)")


def run(args: argparse.Namespace) -> int:
    from estimators.ml.network import TrainConfig

    from ..ml_study import StudyConfig, run_study

    refuse_unless(args.case_runs <= MAX_RUNS, f"--case-runs {args.case_runs}: a campaign lists "
                                              f"at most {MAX_RUNS:.0e} runs")
    from ..ml_study import dataset_specs

    largest = max(dataset_specs(args.scale).values(), key=lambda d: d.n)
    refuse_unless(largest.n <= MAX_RUNS, f"--scale {args.scale:g} makes dataset {largest.name} "
                                         f"of {largest.n:.3g} points; a campaign lists at most "
                                         f"{MAX_RUNS:.0e} runs")
    cfg = StudyConfig(
        out=Path(args.out), compute=compute_options(args), scale=args.scale, k=args.folds,
        config=TrainConfig(lr=args.lr, steps=args.steps, seed=args.seed),
        retrain=args.retrain, ship=args.ship, n_case_runs=args.case_runs,
    )
    if args.well:
        from harness.well_file import read_well_file

        from ..ml_well import run_well_study

        run_well_study(cfg, read_well_file(args.well))
        return 0
    run_study(cfg)
    return 0
