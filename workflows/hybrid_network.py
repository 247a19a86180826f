"""The hybrid estimator's network: mu_s from the motor-torque features with mu_k given.

Paper VI-D: "fixing one parameter in the machine learning algorithm and training for the
other one". The network takes the seven features of :mod:`estimators.ml.features` and the
true mu_k of each training point (the RDF's mu_k at estimation time, docs/hybrid.md) and
predicts mu_s alone. Training set: :data:`workflows.ml_datasets.HYBRID_DATASET` (Well B at the
case depth 2500 m, 1500 points, mu_s 0.2-0.83, mu_k/mu_s 0.2-0.85, two 10 dB noise copies
each; the steady-rotation points are left out: mu_s leaves no trace there). The architecture
is chosen by 5-fold cross-validation like the paper's networks (:mod:`estimators.ml.training`)
and the intervals are the split-conformal quantiles of the held-out folds.

    .venv/bin/python -m workflows.hybrid_network [--out out/hybrid] [--ship]

simulates the dataset (resuming, about 4 min on 2 workers), trains (about 3 min) and with
``--ship`` copies the model to ``estimators/ml/models/hybrid_case_depth_2500m``.
"""

from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path

import numpy as np

from estimators.ml.model_io import MODELS_DIR, save_model
from harness.cluster import ComputeOptions
from estimators.ml.network import Architecture, TrainConfig, TrainedNetwork
from estimators.ml.training import train_model

from .ml_datasets import HYBRID_DATASET, Dataset, generate
from .ml_study import ship

#: The shipped model's name in estimators/ml/models.
SHIPPED = "hybrid_case_depth_2500m"
#: What the network is given besides the features, and what it predicts.
GIVEN = ("mu_k",)
TARGETS = ("mu_s",)
#: The cross-validation's candidates (one and two hidden layers; no weight decay was better
#: on this set in a first trial: R2 0.90 against 0.89-0.90).
CANDIDATES = tuple(Architecture(h, wd) for h in ((16,), (32,), (32, 32)) for wd in (0.0, 1e-3))


def training_rows(ds: Dataset) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(x, y, groups): the stick-slip rows' features with their true mu_k appended, their mu_s,
    and their run ids (the noise copies of a point stay in one fold)."""
    t = ds.table
    keep = ~t.steady
    x = np.column_stack([t.X, t.y[:, 1]])[keep]
    return x, t.y[keep, :1], list(np.asarray(t.run_ids)[keep])


def train(ds: Dataset, progress: bool = True) -> TrainedNetwork:
    """Cross-validate :data:`CANDIDATES`, refit the chosen one on every stick-slip row."""
    x, y, groups = training_rows(ds)
    prov = {**ds.provenance, "spec": ds.spec.to_dict(), "counts": asdict(ds.counts),
            "table_sha256": ds.table.digest(),
            "rows": "stick-slip rows only (steady rotation left out)"}
    model = train_model(x, y, candidates=CANDIDATES, config=TrainConfig(), k=5, groups=groups,
                        provenance=prov, progress=print if progress else None,
                        given=GIVEN, targets=TARGETS)
    model.info["name"] = SHIPPED
    return model


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("out/hybrid"))
    ap.add_argument("--ship", action="store_true",
                    help=f"copy the model to {MODELS_DIR / SHIPPED}")
    args = ap.parse_args(argv)
    ds = generate(HYBRID_DATASET, args.out / "dataset",
                  compute=ComputeOptions(workers=2, progress=False))
    print(f"dataset: {ds.counts}")
    model = train(ds)
    stem = args.out / "models" / SHIPPED
    save_model(model, stem)
    cv = model.info["cv"]
    print(f"chosen {cv['chosen']}; model in {stem}")
    if args.ship:
        ship(stem, SHIPPED)
        print(f"shipped to {MODELS_DIR / SHIPPED}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
