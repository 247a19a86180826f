"""Architecture choice by k-fold cross-validation, then a final fit on the whole training set.

``cross_validate`` trains every candidate :class:`~estimators.ml.network.Architecture` on k-1
folds and scores it on the held-out fold (the scalers are fitted on the training folds only);
the chosen architecture has the lowest mean validation loss (mean squared error of the
standardised targets, averaged over mu_s and mu_k and over the folds). ``train_model`` does
that and refits the chosen one on all rows; the CV table goes into the model's ``info``, and
so do the split-conformal quantiles of the chosen architecture's held-out errors
(``info["intervals"]``, :mod:`estimators.calibration`): the intervals the network gives for
records like its training set until a calibration on held-out simulations replaces them.

Folds: a permutation of the rows from ``numpy.random.default_rng(fold_seed)``, cut into k
nearly equal parts; the noisy copies of one simulated point (same run id) stay in one fold.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ..calibration import IntervalCalibration
from .network import (DEFAULT_INPUTS, TARGET_NAMES, Architecture, TrainConfig, TrainedNetwork, fit,
                      metrics)

#: The scale of a relative interval calibration: scores (true - estimate)/estimate.
RELATIVE_SCALE = "estimate"
#: The candidates of the shipped models' cross-validation.
DEFAULT_CANDIDATES: tuple[Architecture, ...] = tuple(
    Architecture(h, wd)
    for h in ((8,), (16,), (32,), (16, 16), (32, 32))
    for wd in (0.0, 1e-3)
)


@dataclass(frozen=True)
class CvRow:
    """Cross-validation result of one candidate (means over the folds; std over the folds).

    Attributes
    ----------
    architecture : Architecture
    loss : float
        Mean validation loss (standardised MSE) [-].
    loss_std : float
        Its standard deviation over the folds [-].
    r2_mu_s, r2_mu_k, mae_mu_s, mae_mu_k : float
        Mean validation R^2 [-] and MAE [-] per target (nan for one the network does not
        predict, e.g. mu_k of the hybrid's network, which is given mu_k).
    fit_time : float
        Mean wall time of one fit [s].
    """

    architecture: Architecture
    loss: float
    loss_std: float
    r2_mu_s: float
    r2_mu_k: float
    mae_mu_s: float
    mae_mu_k: float
    fit_time: float

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["architecture"] = self.architecture.to_dict()
        d["label"] = self.architecture.label()
        return d


@dataclass
class CvResult:
    """The CV table and the chosen architecture."""

    rows: list[CvRow]
    chosen: Architecture
    k: int
    fold_seed: int
    config: TrainConfig
    held_out: np.ndarray | None = None  # the chosen one's prediction of each row, from its fold

    def to_dict(self) -> dict[str, Any]:
        return {"k": self.k, "fold_seed": self.fold_seed, "config": self.config.to_dict(),
                "criterion": "lowest mean validation loss (standardised MSE over the targets)",
                "chosen": self.chosen.to_dict(), "table": [r.to_dict() for r in self.rows]}

    def markdown(self) -> str:
        """The CV table as Markdown (the chosen row marked)."""
        lines = ["| architecture | val. loss (std) | R2 mu_s | R2 mu_k | MAE mu_s | MAE mu_k | fit [s] |",
                 "|---|---|---|---|---|---|---|"]
        for r in self.rows:
            mark = " **(chosen)**" if r.architecture == self.chosen else ""
            lines.append(f"| {r.architecture.label()}{mark} | {r.loss:.4f} ({r.loss_std:.4f}) | "
                         f"{r.r2_mu_s:.3f} | {r.r2_mu_k:.3f} | {r.mae_mu_s:.4f} | "
                         f"{r.mae_mu_k:.4f} | {r.fit_time:.1f} |")
        return "\n".join(lines)


def kfold_indices(n: int, k: int, seed: int, groups: Sequence[str] | None = None) -> list[np.ndarray]:
    """Validation indices of k folds over n rows; rows of one group share a fold."""
    if groups is None:
        groups = [str(i) for i in range(n)]
    uniq = list(dict.fromkeys(groups))
    if k < 2 or k > len(uniq):
        raise ValueError(f"k = {k} folds need 2 <= k <= {len(uniq)} groups")
    order = np.random.default_rng(seed).permutation(len(uniq))
    fold_of = {uniq[g]: f for f, part in enumerate(np.array_split(order, k)) for g in part}
    f_row = np.array([fold_of[g] for g in groups])
    return [np.flatnonzero(f_row == f) for f in range(k)]


def cross_validate(x: np.ndarray, y: np.ndarray,
                   candidates: Sequence[Architecture] = DEFAULT_CANDIDATES,
                   config: TrainConfig = TrainConfig(), k: int = 5, fold_seed: int = 0,
                   groups: Sequence[str] | None = None,
                   progress: Callable[[str], None] | None = None,
                   inputs: Sequence[str] = DEFAULT_INPUTS, given: Sequence[str] = (),
                   targets: Sequence[str] = TARGET_NAMES) -> CvResult:
    """k-fold CV of each candidate; see the module docstring (``given`` and ``targets`` as in
    :func:`~estimators.ml.network.fit`)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float).reshape(x.shape[0], len(targets))
    folds = kfold_indices(x.shape[0], k, fold_seed, groups)
    rows: list[CvRow] = []
    held_out: dict[Architecture, np.ndarray] = {}
    for arch in candidates:
        losses, r2s, maes, times = [], [], [], []
        held_out[arch] = np.empty_like(y)
        for val in folds:
            train = np.setdiff1d(np.arange(x.shape[0]), val)
            net = fit(x[train], y[train], arch, config, inputs, given, targets)
            pred = net.predict(x[val])
            held_out[arch][val] = pred
            z_err = (pred - y[val]) / net.y_scaler.std
            losses.append(float(np.mean(z_err**2)))
            m = metrics(y[val], pred, targets)
            r2s.append([m.of(t)[0] for t in TARGET_NAMES])
            maes.append([m.of(t)[1] for t in TARGET_NAMES])
            times.append(net.train_time)
        r2 = np.mean(r2s, axis=0)
        mae = np.mean(maes, axis=0)
        row = CvRow(arch, float(np.mean(losses)), float(np.std(losses)), float(r2[0]),
                    float(r2[1]), float(mae[0]), float(mae[1]), float(np.mean(times)))
        rows.append(row)
        if progress is not None:
            progress(f"CV {arch.label()}: loss {row.loss:.4f}, R2 {row.r2_mu_s:.3f}/{row.r2_mu_k:.3f}")
    best = min(rows, key=lambda r: r.loss)
    return CvResult(rows, best.architecture, k, fold_seed, config, held_out[best.architecture])


@dataclass
class TrainingReport:
    """What :func:`train_model` did."""

    cv: CvResult
    cv_time: float
    fit_time: float
    info: dict[str, Any] = field(default_factory=dict)


def train_model(x: np.ndarray, y: np.ndarray, *,
                candidates: Sequence[Architecture] = DEFAULT_CANDIDATES,
                config: TrainConfig = TrainConfig(), k: int = 5, fold_seed: int = 0,
                groups: Sequence[str] | None = None, provenance: dict[str, Any] | None = None,
                progress: Callable[[str], None] | None = None,
                inputs: Sequence[str] = DEFAULT_INPUTS, given: Sequence[str] = (),
                targets: Sequence[str] = TARGET_NAMES) -> TrainedNetwork:
    """Choose the architecture by k-fold CV, refit it on all rows, attach the CV table.

    ``provenance`` (the dataset's spec, counts, FMU GUID ...) is stored in ``model.info``.
    """
    t0 = time.perf_counter()
    cv = cross_validate(x, y, candidates, config, k, fold_seed, groups, progress, inputs, given,
                        targets)
    cv_time = time.perf_counter() - t0
    model = fit(x, y, cv.chosen, config, inputs, given, targets)
    pred = model.predict(x)
    model.info = {
        "cv": cv.to_dict(),
        "cv_time_s": cv_time,
        "train_rows": int(x.shape[0]),
        "train_metrics": metrics(y, pred, targets).to_dict(),
        "feature_range": {"min": np.min(x, axis=0).tolist(), "max": np.max(x, axis=0).tolist()},
        "dataset": provenance or {},
    }
    assert cv.held_out is not None
    errors = np.asarray(y, dtype=float).reshape(cv.held_out.shape) - cv.held_out
    model.info["intervals"] = IntervalCalibration.fit(
        "ml", {n: errors[:, j] for j, n in enumerate(targets)},
        provenance={"source": f"the {k}-fold cross-validation's held-out predictions of the "
                              f"chosen architecture ({x.shape[0]} training rows)"}).to_dict()
    return model
