"""``estimate(record) -> FrictionEstimate`` with a trained network (Algorithm 3 steps 4-6).

The default model is the one shipped for the reference well (Well B):
``estimators/ml/models/reference_well.{npz,json}``, trained on DS2 (bit depth 1700-2870 m,
mu_s 0.2-0.83, mu_k/mu_s 0.2-0.65, 120 s records from rest at 100 Hz, 10 dB SNR); see
docs/ml.md for how it was made and how to retrain for another well.

The record is checked first (:mod:`estimators.checks`: tau_m finite and uniformly sampled,
long enough for the features, the string and survey metadata present by name). mu_s is
returned only when the motor torque after the start-up shows stick-slip
(:mod:`estimators.regime`); in steady rotation both mu_s and mu_k are None with the reasons
(mu_s leaves no trace; the network, trained on stick-slip, extrapolates for mu_k). Intervals:
split conformal, calibrated on held-out simulations (:mod:`estimators.calibration`): the shipped
networks' files ``<model>.intervals.json`` beside them; a network trained here carries the
quantiles of its cross-validation's held-out folds (``info["intervals"]``), which hold for
records like its training set (docs/ml.md, "Intervals").
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..base import EstimationError, Findings, FrictionEstimate
from ..calibration import IntervalCalibration
from ..checks import Requirements, check_record
from ..noise_check import check_noise_model
from ..regime import torque_oscillation
from ..sensor import torque_zero
from .domain import model_domain
from .features import FEATURE_DEFINITION, FEATURE_NAMES, RecordFeatures, record_features
from .model_io import MODELS_DIR, SHIPPED_NAME, load_model, model_stem
from .network import TrainedNetwork

#: The shipped model for the reference well (Well B, depth 1700-2870 m).
DEFAULT_MODEL = MODELS_DIR / "reference_well"
#: The shipped model for Tables II/III (Well B at the case depth 2500 m).
CASE_DEPTH_MODEL = MODELS_DIR / "case_depth_2500m"
#: How far beyond a feature's training range (a share of its width) a record may lie before
#: the network refuses it as an extrapolation.
EXTRAPOLATION_MARGIN = 0.1
#: Suffix of a network's interval calibration file, beside its .npz and .json.
CALIBRATION_SUFFIX = ".intervals.json"
#: What the features need: tau_m from t_start for two periods of the lowest frequency.
REQUIREMENTS = Requirements(
    "the ML estimator", ("tau_m",),
    min_duration=FEATURE_DEFINITION["t_start_s"] + 2.0 / FEATURE_DEFINITION["f_min_hz"])


def calibration_of(net: TrainedNetwork) -> IntervalCalibration:
    """The interval calibration of a network: the file beside a loaded model, else the
    quantiles of its own cross-validation (``info["intervals"]``)."""
    path = net.info.get("model_path")
    if path is not None:
        sidecar = Path(path).with_name(Path(path).name + CALIBRATION_SUFFIX)
        if sidecar.is_file():
            return IntervalCalibration.load(sidecar)
    doc = net.info.get("intervals")
    if doc:
        return IntervalCalibration.from_dict(doc)
    raise EstimationError(
        f"the network {path or '(in memory)'} has no interval calibration: put one beside it "
        f"({Path(path or 'MODEL').name}{CALIBRATION_SUFFIX}, benchmarks/coverage.py "
        "--calibrate) or train it with estimators.ml.training.train_model, which keeps the "
        "quantiles of its cross-validation")


def network_files(model: str | os.PathLike | None = None) -> tuple[Path, ...]:
    """The files of a network (default :data:`DEFAULT_MODEL`) that must sit side by side:
    its .npz, its .json and, when there, its interval calibration."""
    stem = model_stem(model if model is not None else DEFAULT_MODEL)
    files = [stem.with_suffix(".npz"), stem.with_suffix(".json")]
    sidecar = stem.with_name(stem.name + CALIBRATION_SUFFIX)
    return tuple(files + ([sidecar] if sidecar.is_file() else []))


def calibration_path(config: "MlConfig | None" = None) -> Path:
    """Where the network of ``config`` reads its interval calibration (beside it)."""
    model = config.model if config is not None else None
    stem = model_stem(model if model is not None else DEFAULT_MODEL)
    return stem.with_name(stem.name + CALIBRATION_SUFFIX)


def calibration_scale(diagnostics: Mapping[str, Any], name: str) -> float:
    """The network's intervals have one width everywhere: scale 1."""
    return 1.0


@lru_cache(maxsize=8)
def _cached(path: str, mtime: float) -> TrainedNetwork:
    return load_model(path)


def get_model(model: TrainedNetwork | str | os.PathLike | None = None) -> TrainedNetwork:
    """A trained network: as given, loaded from a path (cached), or the default model.

    A path is a model's stem (``DIR/nn`` for ``DIR/nn.json`` and ``DIR/nn.npz``), either file,
    or a folder holding one model as ``model.json``/``model.npz`` (what ``ml-study --well ...
    --ship`` writes into its output folder).
    """
    if isinstance(model, TrainedNetwork):
        return model
    stem = model_stem(model if model is not None else DEFAULT_MODEL)
    js = stem.with_suffix(".json")
    if not js.is_file():
        raise FileNotFoundError(
            f"no trained model at {stem}; train one with `python -m harness ml-study --out DIR "
            f"--ship` (docs/ml.md)")
    return _cached(str(stem), js.stat().st_mtime)


def checked_features(record: Any, net: TrainedNetwork,
                     given: Sequence[float] = ()) -> tuple[RecordFeatures, np.ndarray, list[str]]:
    """The record's features for ``net``, checked: the record (:data:`REQUIREMENTS`), its
    well against the network's training domain, and the features against their training range.

    Returns ``(features, row, outside)``: the row ``net.predict`` takes (the features, then
    ``given``) and the names of the features outside the training min..max (within
    :data:`EXTRAPOLATION_MARGIN`).

    Raises
    ------
    EstimationError
        As :func:`estimate` says.
    """
    check_record(record, REQUIREMENTS)
    # trained on white noise: noise its features' estimates cannot see is outside its domain
    check_noise_model(record, "the ML estimator")
    domain = model_domain(net.info)
    if domain is not None:
        diffs = domain.differences(record.parameter)
        if diffs:
            more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
            raise EstimationError(
                f"the network {net.info.get('model_path', '(in memory)')} was trained on another "
                f"well: {'; '.join(diffs[:3])}{more}; train one for this well: python -m harness "
                f"ml-study --well WELL.toml --out DIR --ship, then --ml-model DIR")
    feats = record_features(record)
    x = np.concatenate([feats.as_array(), np.asarray(given, dtype=float)])
    names = tuple(FEATURE_NAMES) + tuple(net.given)
    rng = net.info.get("feature_range", {})
    outside: list[str] = []
    if rng:
        lo, hi = np.asarray(rng["min"]), np.asarray(rng["max"])
        tol = 1e-9 * np.maximum(1.0, np.abs(hi))
        outside = [n for n, v, a, b, t in zip(names, x, lo, hi, tol)
                   if v < a - t or v > b + t]
        # far outside what it was trained on the network's answer is an extrapolation with
        # nothing to bound it (random numbers gave mu_s 0.92, mu_k 0.56): refuse
        margin = EXTRAPOLATION_MARGIN * (hi - lo) + 1e-6 * np.maximum(1.0, np.abs(hi))
        far = [f"{n} = {v:.4g} (trained on {a:.4g} to {b:.4g})"
               for n, v, a, b, m in zip(names, x, lo, hi, margin)
               if not (a - m <= v <= b + m)]
        if far:
            raise EstimationError(
                f"the record's features lie outside the training range of the network "
                f"{net.info.get('model_path', '(in memory)')} by more than "
                f"{EXTRAPOLATION_MARGIN:.0%} of it: {'; '.join(far[:3])}; the network would "
                "extrapolate (is this a record of the well and set-point it was trained on?)")
    return feats, x, outside


@dataclass(frozen=True)
class MlConfig:
    """How :func:`estimate` runs.

    Attributes
    ----------
    model : TrainedNetwork or path, optional
        The network (a stem, either file, or a folder from ``ml-study --well ... --ship``:
        :func:`~estimators.ml.model_io.model_stem`); default :data:`DEFAULT_MODEL`.
    calibration : IntervalCalibration, optional
        The intervals' calibration; default :func:`calibration_of` the network.
    """

    model: TrainedNetwork | str | os.PathLike | None = None
    calibration: IntervalCalibration | None = None


def min_duration(config: Any, well: Any, sample_rate: float) -> float:
    """The shortest record [s] :func:`estimate` accepts: what the features need
    (:data:`REQUIREMENTS`), the same for every network, well and rate."""
    return float(REQUIREMENTS.min_duration or 0.0)


def estimate(record: Any, config: MlConfig | TrainedNetwork | str | os.PathLike | None = None,
             calibration: IntervalCalibration | None = None) -> FrictionEstimate:
    """Estimate mu_s and mu_k of a record from the spectrum of its motor torque.

    Parameters
    ----------
    record : harness.record.Record
        Measured tau_m [N*m] (noisy is fine; 120 s from rest at 100 Hz like the training data)
        and the record's well metadata (``bitDepth``, survey, string sections).
    config : MlConfig, optional
        The network and the calibration. (Older callers pass the network itself, or a path,
        and ``calibration`` beside it: ``estimate(record, model, calibration)`` still works.)

    Returns
    -------
    FrictionEstimate
        ``method="ml"``, mu_s and mu_k [-] with their intervals (both None with their
        ``reasons`` when the torque shows no stick-slip; the network's values are then in
        ``diagnostics["mu_s_unidentified"]``, ``["mu_k_unidentified"]``), omega_c None.
        Diagnostics: ``features`` (name ->
        value, SI units), ``model`` (path or "in-memory"), ``outside_training_range`` (names of
        features outside the training set's min..max: the prediction is an extrapolation),
        ``record_duration`` [s] and ``training_duration`` [s] (the network knows only records
        of its training length), ``torque_oscillation``
        (:class:`~estimators.regime.TorqueOscillation`), ``torque_zero``
        (:func:`estimators.sensor.torque_zero`, or None), ``domain`` (how the record's well
        was checked against the network's training domain, :mod:`.domain`).

    Raises
    ------
    EstimationError
        When the record fails the checks of :mod:`estimators.checks`, or the features cannot
        be computed (flat torque, fewer than two spectral peaks), or when the record's well
        (string, survey, normal force, damping, top drive, bit depth) lies outside the
        network's training domain: a network knows only the well it was trained on.
    """
    t0 = time.perf_counter()
    cfg = config if isinstance(config, MlConfig) else MlConfig(config, calibration)
    net = get_model(cfg.model)
    if net.given or tuple(net.targets) != ("mu_s", "mu_k"):
        raise EstimationError(
            f"the network {net.info.get('model_path', '(in memory)')} predicts "
            f"{', '.join(net.targets)} given {', '.join(net.given) or 'nothing'}: the ML "
            "estimator needs one that predicts mu_s and mu_k from the features alone (a network "
            "given mu_k is the hybrid estimator's, get_estimator('hybrid'))")
    feats, x, outside = checked_features(record, net)
    domain = model_domain(net.info)
    cal = cfg.calibration if cfg.calibration is not None else calibration_of(net)
    try:
        mu_s, mu_k = (float(v) for v in net.predict(x)[0])
    except ValueError as exc:
        raise EstimationError(f"features cannot enter the network: {exc}") from exc
    spec = net.info.get("dataset", {}).get("spec", {})
    osc = torque_oscillation(record.time, record.tau_m, FEATURE_DEFINITION["t_start_s"])
    found = Findings({"mu_s": mu_s, "mu_k": mu_k})
    if osc.steady:
        found.withhold("mu_s", osc.reason())
        found.withhold("mu_k", (
            "the network reads the stick-slip spectrum of tau_m and was trained on stick-slip "
            "records; on steady rotation it extrapolates (measured +7% to +9% of mu_k on a "
            "steady record): the RDF's or the observer's mu_k does not need stick-slip"))
    estimates, reasons = found.returned, found.reasons
    return FrictionEstimate(
        method="ml", mu_s=estimates["mu_s"], mu_k=estimates["mu_k"], omega_c=None,
        runtime=time.perf_counter() - t0,
        intervals={k: cal.interval(k, v) for k, v in estimates.items() if v is not None},
        reasons=reasons,
        diagnostics={
            "features": feats.as_dict(),
            "model": net.info.get("model_path", "in-memory"),
            "outside_training_range": outside,
            "record_duration": float(record.duration),
            "training_duration": spec.get("stop_time"),
            "torque_oscillation": osc,
            "torque_zero": torque_zero(record),
            **found.unidentified(),
            "domain": "not recorded in the model: not checked" if domain is None
            else f"inside the training domain ({domain.source})",
        },
    )
