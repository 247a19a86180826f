"""The every-well network: campaigns over the prior of wells, features, training, calibration.

``python -m workflows.ml_prior --out DIR [--ship]`` (:func:`run`) makes the ML estimator's
default network (docs/ml.md, "The every-well network"):

1. three noise-free campaigns over the prior of wells (:mod:`harness.well_prior`), each run its
   own drawn well, friction pair and set-point, 120 s from rest at 100 Hz (:data:`SETS`):
   ``train`` (8000 draws, seed 1001), ``calib`` (800, seed 1002) and ``test`` (600, seed
   1003; never seen by the training or the calibration). The prior's shear modulus is widened
   to 60-81 GPa (:data:`PRIOR_OVERRIDES`) to hold the project's wells (61-67 GPa);
2. the feature table of each (:func:`feature_table`): 10 dB white noise on tau_m and omega_td,
   seed ``noise_seed0 + index`` per run, then :func:`estimators.ml.prior_features.prior_features`;
   each row keeps the record's steady flag (:mod:`estimators.regime`, what the estimator uses)
   and the well's classes;
3. the network (:func:`train`), on the train set's stick-slip rows: per target (log mu_s,
   log mu_k) five members, each fitted on four of five folds, their mean the estimate; and
   per target an error-scale output learning the log of each row's held-out
   |log(true/estimate)|, the record's own expected error. mu_s is returned only where that
   scale is at most :data:`IDENTIFIED_SCALE` (else withheld as not identified);
4. split-conformal intervals from the calibration set (scores (true - estimate) / (estimate *
   scale) on the rows returned, :func:`calibrate`), written beside the network.

Training (step 3) takes about 6 minutes on 2 cores, the campaigns about 10 (1000 runs/min),
their features 2.5.

``--ship`` copies the network, its calibration and the campaign specs to
``estimators/ml/models/every_well.*``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from harness.campaign import CampaignSpec, run_campaign
from harness.campaign_folder import CampaignFolder
from harness.cluster import ComputeOptions
from harness.noise import add_noise
from harness.record import Record, load_run, to_json
from harness.well_prior import WellPrior

from estimators.base import EstimationError
from estimators.calibration import IntervalCalibration
from estimators.ml.estimator import SCALE_TARGETS, TARGETS
from estimators.ml.model_io import MODELS_DIR, PRIOR_FEATURES, save_model
from estimators.ml.network import (Architecture, Scaler, TrainConfig, TrainedNetwork, fit,
                                   input_transform, merge)
from estimators.ml.prior_features import PRIOR_FEATURE_NAMES, prior_features
from estimators.ml.training import RELATIVE_SCALE, kfold_indices
from estimators.regime import torque_oscillation
from estimators.spectrum import T_START_S

#: What the training campaigns change in :class:`harness.well_prior.WellPrior`: G down to 60
#: GPa, so that the project's wells (effective G 61-67 GPa, tool joints folded in) lie inside.
PRIOR_OVERRIDES: dict[str, Any] = {"shear_modulus": [60e9, 81e9]}
#: The shipped network's name (estimators/ml/models/every_well.*).
SHIPPED_NAME = "every_well"
SNR_DB = 10.0
STOP_TIME = 120.0
SAMPLE_RATE = 100.0
#: Each member network: two hidden layers of 64 sigmoid units, weight decay 1e-4 (on 8000
#: draws it held out mu_s to a median 10.7% and mu_k to 1.8%, against 11.4% and 1.7% for 128
#: units, 32 units and no decay worse).
ARCHITECTURE = Architecture((64, 64), 1e-4)
TRAIN_CONFIG = TrainConfig(lr=0.01, steps=3000, seed=0, threads=2)
#: Folds: one member per fold and target, fitted on the other folds; the shipped network is
#: their mean, and each row's prediction by the member that did not see it is its held-out
#: prediction (what the error-scale networks learn from).
FOLDS = 5
FOLD_SEED = 0
#: The largest error scale (the network's expected |log(true/estimate)| for a record) at
#: which the estimator returns a value; above it the value is withheld as not identified. On
#: the calibration set mu_s at scale <= 0.10 had a median |error| of 7.5% (49% of its
#: stick-slip rows; all of them: 10.7%); mu_k needs no limit (median 1.7% held out).
IDENTIFIED_SCALE = {"mu_s": 0.10}
#: Added to |log(true/estimate)| before its logarithm is learnt (a perfect held-out row must
#: not weigh as -infinity) [-].
SCALE_FLOOR = 1e-3

@dataclass(frozen=True)
class PriorSet:
    """One campaign over the prior of wells.

    Attributes
    ----------
    name : str
        ``train``, ``calib`` (the calibration set) or ``test``.
    n, seed : int
        Draws and the prior's seed.
    noise_seed0 : int
        Run i's noise seed is ``noise_seed0 + i``.
    """

    name: str
    n: int
    seed: int
    noise_seed0: int

    def spec(self) -> dict[str, Any]:
        """The campaign spec (noise-free: the noise is added per run with the features)."""
        return {"name": f"every-well-{self.name}",
                "description": f"ML every-well network: {self.name} set, {self.n} draws of "
                               f"the prior of wells (seed {self.seed}), G widened to 60-81 GPa "
                               "to hold the project's wells; noise-free (noise is added per "
                               "run when the features are computed)",
                "wells": {"prior": {"n": self.n, "seed": self.seed, **PRIOR_OVERRIDES}},
                "seeds": [0], "stop_time": STOP_TIME, "sample_rate": SAMPLE_RATE,
                "tau_surface": False}


SETS = {s.name: s for s in (PriorSet("train", 8000, 1001, 1_100_000),
                            PriorSet("calib", 800, 1002, 1_200_000),
                            PriorSet("test", 600, 1003, 1_300_000))}


def training_prior() -> WellPrior:
    """The prior the network is trained on (the default with :data:`PRIOR_OVERRIDES`)."""
    return WellPrior.from_dict(PRIOR_OVERRIDES)


@dataclass
class PriorTable:
    """Features of a campaign's runs (10 dB noise, one seed per run).

    Attributes
    ----------
    X : ndarray (n, len(PRIOR_FEATURE_NAMES))
    y : ndarray (n, 2)
        True mu_s, mu_k.
    steady : ndarray of bool
        The noisy record shows no stick-slip after t_start (:mod:`estimators.regime`).
    run_ids : list of str
    classes : list of dict
        Each run's well classes (trajectory, depth, normal_force).
    excluded : dict
        Run id -> why it has no features.
    """

    X: np.ndarray
    y: np.ndarray
    steady: np.ndarray
    run_ids: list[str]
    classes: list[dict[str, str]]
    excluded: dict[str, str]

    def save(self, path: Path) -> None:
        np.savez(path, X=self.X, y=self.y, steady=self.steady,
                 run_ids=np.array(self.run_ids, dtype=str),
                 classes=np.array([json.dumps(c) for c in self.classes], dtype=str),
                 excluded=np.array(json.dumps(self.excluded)),
                 feature_names=np.array(PRIOR_FEATURE_NAMES, dtype=str))

    @classmethod
    def load(cls, path: Path) -> "PriorTable":
        with np.load(path, allow_pickle=False) as z:
            if [str(s) for s in z["feature_names"]] != list(PRIOR_FEATURE_NAMES):
                raise ValueError(f"{path}: made with other features")
            return cls(z["X"], z["y"], z["steady"].astype(bool), [str(s) for s in z["run_ids"]],
                       [json.loads(str(c)) for c in z["classes"]],
                       json.loads(str(z["excluded"])))


def noisy(record: Record, seed: int, snr_db: float = SNR_DB) -> Record:
    """The record with white noise on tau_m and omega_td (the estimator's view)."""
    return add_noise(record, snr_db, seed, channels=["tau_m", "omega_td"])


def _row(args: tuple[str, int]) -> tuple[str, Any]:
    path, seed = args
    record, _ = load_run(path)
    rec = noisy(record, seed)
    try:
        x = prior_features(rec).as_array()
    except EstimationError as exc:
        return "excluded", str(exc)
    steady = torque_oscillation(rec.time, rec.tau_m, T_START_S).steady
    tf = record.true_friction or {}
    return "ok", (x, [tf["mu_s"], tf["mu_k"]], steady,
                  dict(record.meta.get("well", {}).get("classes", {})))


def feature_table(folder: Path, noise_seed0: int, workers: int = 2) -> PriorTable:
    """The features of every finished run of a campaign folder (module docstring, step 2)."""
    folder = Path(folder)
    spec = CampaignSpec.load(folder / "spec.json")
    index_of = {r.id: r.index for r in spec.runs()}
    files = sorted(CampaignFolder(folder).record_files(index_of))
    jobs = [(str(p), noise_seed0 + index_of[p.stem]) for p in files]
    with ProcessPoolExecutor(max(1, workers)) as pool:
        results = list(pool.map(_row, jobs, chunksize=16))
    X, y, steady, ids, classes, excluded = [], [], [], [], [], {}
    for p, (status, value) in zip(files, results):
        if status != "ok":
            excluded[p.stem] = value
            continue
        X.append(value[0])
        y.append(value[1])
        steady.append(value[2])
        classes.append(value[3])
        ids.append(p.stem)
    return PriorTable(np.array(X).reshape(-1, len(PRIOR_FEATURE_NAMES)), np.array(y).reshape(-1, 2),
                      np.array(steady, dtype=bool), ids, classes, excluded)


def training_rows(table: PriorTable) -> np.ndarray:
    """The rows a network learns from: those whose record shows stick-slip (the estimator
    withholds mu_s on the others, :mod:`estimators.regime`)."""
    return ~table.steady


def train(table: PriorTable, provenance: dict[str, Any],
          architecture: Architecture = ARCHITECTURE, config: TrainConfig = TRAIN_CONFIG,
          folds: int = FOLDS, progress: Any = None) -> TrainedNetwork:
    """The every-well network from the table's training rows: per target, one member per fold
    fitted on the other folds (log target), their mean the estimate; then one network per
    target learning the log of each row's held-out |log(true/estimate)| (+ SCALE_FLOOR), the
    record's own error scale. All merged into one MLP with outputs TARGETS + SCALE_TARGETS;
    the prior's ranges in ``info["prior"]`` for the estimator's check."""
    rows = training_rows(table)
    x, y = table.X[rows], table.y[rows]
    groups = [table.run_ids[i] for i in np.flatnonzero(rows)]
    x_scaler = Scaler.fit(input_transform(x, PRIOR_FEATURE_NAMES, (), PRIOR_FEATURES))
    parts = kfold_indices(x.shape[0], folds, FOLD_SEED, groups)
    members, held_out = [], np.empty_like(y)
    t0 = time.perf_counter()
    for j, target in enumerate(TARGETS):
        for k, val in enumerate(parts):
            rest = np.setdiff1d(np.arange(x.shape[0]), val)
            m = _member(x[rest], y[rest, j], target, replace(config, seed=config.seed + k),
                        architecture, x_scaler)
            held_out[val, j] = m.predict(x[val])[:, 0]
            members.append(m)
            if progress:
                progress(f"{target} fold {k + 1}/{folds}: {time.perf_counter() - t0:.0f} s")
    log_error = np.abs(np.log(y / held_out))
    for j, target in enumerate(SCALE_TARGETS):
        members.append(_member(x, log_error[:, j] + SCALE_FLOOR, target, config, architecture,
                               x_scaler))
    model = merge(members, TARGETS + SCALE_TARGETS)
    rel = np.abs(held_out - y) / y
    model.info = {
        "train_rows": int(x.shape[0]),
        "feature_range": {"min": np.min(x, axis=0).tolist(), "max": np.max(x, axis=0).tolist()},
        "held_out": {t: {"median_rel_error": float(np.median(rel[:, j])),
                         "p90_rel_error": float(np.percentile(rel[:, j], 90))}
                     for j, t in enumerate(TARGETS)},
        "members": {"folds": folds, "fold_seed": FOLD_SEED, "architecture":
                    architecture.to_dict(), "per_target": True},
        "dataset": provenance,
        "prior": training_prior().to_dict(),
        "identified_scale": dict(IDENTIFIED_SCALE),
    }
    return model


def _member(x: np.ndarray, y: np.ndarray, target: str, config: TrainConfig,
            architecture: Architecture, x_scaler: Scaler) -> TrainedNetwork:
    return fit(x, y.reshape(-1, 1), architecture, config, PRIOR_FEATURE_NAMES, (), (target,),
               PRIOR_FEATURES, True, x_scaler)


def calibrate(model: TrainedNetwork, table: PriorTable, provenance: dict[str, Any]
              ) -> IntervalCalibration:
    """Split-conformal quantiles of the normalised scores (true - estimate)/(estimate*s), s
    the network's own error scale for the record, on the calibration table's stick-slip rows
    (each its own well, independent of the training) that the estimator returns (s within
    the network's ``identified_scale``)."""
    rows = training_rows(table)
    pred = model.predict(table.X[rows])
    est, scale = pred[:, :len(TARGETS)], pred[:, len(TARGETS):]
    scores = (table.y[rows] - est) / (est * scale)
    limits = model.info.get("identified_scale", {})
    kept = {n: scale[:, j] <= limits.get(n, np.inf) for j, n in enumerate(TARGETS)}
    return IntervalCalibration.fit(
        "ml", {n: scores[kept[n], j] for j, n in enumerate(TARGETS)},
        scales={n: RELATIVE_SCALE for n in TARGETS},
        provenance={**provenance, "rows": {n: int(k.sum()) for n, k in kept.items()},
                    "score": "(true - estimate) / (estimate * s), s the network's error scale "
                             "for the record (its output <target>_scale): the interval scales "
                             "with the estimate and with how well the record identifies it"})


def _say(text: str) -> None:
    print(text, flush=True)


def build_set(name: str, out: Path, compute: ComputeOptions,
              workers: int = 2) -> tuple[PriorTable, dict[str, Any]]:
    """Simulate one set (resuming) and compute its feature table (cached in
    ``out/<name>/features.npz``)."""
    s = SETS[name]
    folder = out / name
    spec = CampaignSpec.from_dict(s.spec())
    t0 = time.perf_counter()
    summary = run_campaign(spec, folder, compute=compute)
    t_sim = time.perf_counter() - t0
    cache = folder / "features.npz"
    t0 = time.perf_counter()
    if cache.is_file():
        table = PriorTable.load(cache)
    else:
        table = feature_table(folder, s.noise_seed0, workers)
        table.save(cache)
    info = {"set": name, "n": s.n, "prior_seed": s.seed, "noise_seed0": s.noise_seed0,
            "snr_db": SNR_DB, "campaign_spec": spec.to_dict(), "rows": len(table.run_ids),
            "steady_rows": int(table.steady.sum()), "excluded": table.excluded,
            "fmu_guid": summary.fmu_guid, "simulation_wall_s": t_sim,
            "features_wall_s": time.perf_counter() - t0}
    return table, info


def run(out: Path, ship: bool = False, workers: int = 2) -> TrainedNetwork:
    """Steps 1-4 of the module docstring; with ``ship`` copy the result to
    ``estimators/ml/models/every_well.*``."""
    out.mkdir(parents=True, exist_ok=True)
    compute = ComputeOptions(workers=workers)
    tables, infos = {}, {}
    for name in ("train", "calib"):
        tables[name], infos[name] = build_set(name, out, compute, workers)
        _say(f"{name}: {infos[name]['rows']} rows ({infos[name]['steady_rows']} steady), "
             f"simulation {infos[name]['simulation_wall_s']:.0f} s, features "
             f"{infos[name]['features_wall_s']:.0f} s")
    t0 = time.perf_counter()
    model = train(tables["train"], {"train": infos["train"]}, progress=_say)
    model.info["train_wall_s"] = time.perf_counter() - t0
    _say(f"trained {model.architecture.label()} in {model.info['train_wall_s']:.0f} s; held "
         f"out: {json.dumps(model.info['held_out'])}")
    stem = out / SHIPPED_NAME
    save_model(model, stem)
    cal = calibrate(model, tables["calib"], {"calibration": infos["calib"]})
    cal.save(stem.with_name(stem.name + ".intervals.json"))
    _say(f"calibration: {json.dumps({k: [v.q_low, v.q_high] for k, v in cal.parameters.items()})}")
    if ship:
        ship_model(stem)
    return model


def ship_model(stem: Path) -> None:
    """Copy a network, its calibration and the campaign specs to estimators/ml/models/."""
    for suffix in (".npz", ".json", ".intervals.json"):
        shutil.copyfile(str(stem) + suffix, MODELS_DIR / f"{SHIPPED_NAME}{suffix}")
    specs = {name: s.spec() for name, s in SETS.items()}
    (MODELS_DIR / f"{SHIPPED_NAME}.campaigns.json").write_text(
        to_json({"made_by": "python -m workflows.ml_prior --out DIR --ship", "snr_db": SNR_DB,
                 "noise_seed0": {n: s.noise_seed0 for n, s in SETS.items()}, "sets": specs},
                indent=1) + "\n")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m workflows.ml_prior", description=__doc__.split(
        "\n")[0])
    ap.add_argument("--out", required=True, type=Path, help="working folder (campaigns, tables)")
    ap.add_argument("--ship", action="store_true", help="copy the result to estimators/ml/models")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    run(args.out, args.ship, args.workers)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
