"""``estimate(record) -> FrictionEstimate`` with a trained network (Algorithm 3 steps 4-6).

Without a network named, the network is chosen per record (:func:`default_model_for`): on a
record of Well B (inside its training domain, :mod:`.domain`) the Well B network
``estimators/ml/models/reference_well.{npz,json}`` (NN2, trained on DS2: bit depth 1700-2870
m, 120 s from rest at 100 Hz, 10 dB); on any other well the every-well network
``every_well.{npz,json}``: dimensionless features (:mod:`.prior_features`: the torque over the
well's Coulomb scale, the frequencies over its first torsional mode, the rig's groups), trained
once over the prior of wells (:mod:`harness.well_prior`, same records), so it needs no
retraining; a record outside the prior is refused, naming the quantity (:mod:`.prior_domain`),
and it withholds mu_s where its own error scale for the record says the record does not
identify it. ``case_depth_2500m`` is the Tables II/III network. See docs/ml.md.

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
from ..spectrum import T_START_S
from .domain import model_domain
from .features import FEATURE_DEFINITION, FEATURE_NAMES, RecordFeatures, record_features
from .model_io import MODELS_DIR, PRIOR_FEATURES, SHIPPED_NAME, load_model, model_stem
from .network import TARGET_NAMES, TrainedNetwork
from .prior_domain import prior_differences
from .prior_features import PriorFeatures, prior_features
from .training import RELATIVE_SCALE

#: The every-well network, trained once over the prior of wells: the default.
EVERY_WELL_MODEL = MODELS_DIR / "every_well"
#: The shipped model for the reference well (Well B, depth 1700-2870 m; NN2).
REFERENCE_WELL_MODEL = MODELS_DIR / "reference_well"
#: The shipped model for Tables II/III (Well B at the case depth 2500 m).
CASE_DEPTH_MODEL = MODELS_DIR / "case_depth_2500m"
#: The network ``get_model()`` loads when none is named (older callers); ``estimate`` without
#: a network chooses per record (:func:`default_model_for`).
DEFAULT_MODEL = REFERENCE_WELL_MODEL
#: The network's outputs: the estimates, then (the every-well network) their error scales.
TARGETS = TARGET_NAMES
SCALE_TARGETS = ("mu_s_scale", "mu_k_scale")
#: How far beyond a feature's training range (a share of its width) a record may lie before
#: the network refuses it as an extrapolation.
EXTRAPOLATION_MARGIN = 0.1
#: Suffix of a network's interval calibration file, beside its .npz and .json.
CALIBRATION_SUFFIX = ".intervals.json"
#: What the features need: tau_m from t_start for two periods of the lowest frequency.
REQUIREMENTS = Requirements(
    "the ML estimator", ("tau_m",),
    min_duration=FEATURE_DEFINITION["t_start_s"] + 2.0 / FEATURE_DEFINITION["f_min_hz"])
#: The every-well network's: omega_td too (its mean is the speed scale).
PRIOR_REQUIREMENTS = Requirements(
    "the ML estimator", ("tau_m", "omega_td"), min_duration=REQUIREMENTS.min_duration)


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
    """The scale of a calibration score: the estimate for a relative calibration (the
    every-well network's), else 1 (one width everywhere: the Well B networks)."""
    return float(diagnostics.get("interval_scale", {}).get(name, 1.0))


def _interval_scale(cal: IntervalCalibration, name: str, value: float) -> float:
    p = cal.parameters.get(name)
    return value if p is not None and p.scale == RELATIVE_SCALE else 1.0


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


def default_model_for(record: Any) -> Path:
    """The network :func:`estimate` uses when none is named: the Well B network
    (:data:`REFERENCE_WELL_MODEL`) on a record of the well it was trained on (its training
    domain, :mod:`.domain`), the every-well network (:data:`EVERY_WELL_MODEL`) on any other.
    On Well B the Well B network is the more accurate (docs/ml.md, "The every-well network")."""
    domain = model_domain(get_model(REFERENCE_WELL_MODEL).info)
    try:
        inside = domain is not None and not domain.differences(record.parameter)
    except (KeyError, TypeError, ValueError):
        inside = False  # metadata it cannot compare: the every-well network's checks name it
    return REFERENCE_WELL_MODEL if inside else EVERY_WELL_MODEL


def _every_well_features(record: Any, net: TrainedNetwork) -> PriorFeatures:
    """The every-well network's features, the record's well checked against its prior."""
    check_record(record, PRIOR_REQUIREMENTS)
    check_noise_model(record, "the ML estimator")
    feats = prior_features(record)
    prior = net.info.get("prior")
    if prior:
        from harness.well import Well

        diffs = prior_differences(record.parameter, Well.from_record(record),
                                  feats.scales.omega_sp, prior)
        if diffs:
            raise EstimationError(
                f"the record's well lies outside the prior of wells of the network "
                f"{net.info.get('model_path', '(in memory)')}: {'; '.join(diffs)}; its "
                "estimate there would be an extrapolation")
    return feats


def checked_features(record: Any, net: TrainedNetwork, given: Sequence[float] = ()
                     ) -> tuple[RecordFeatures | PriorFeatures, np.ndarray, list[str]]:
    """The record's features for ``net``, checked: the record (:data:`REQUIREMENTS`), its
    well against the network's training domain (the Well B networks) or its prior of wells
    (the every-well network), and the features against their training range.

    Returns ``(features, row, outside)``: the row ``net.predict`` takes (the features, then
    ``given``) and the names of the features outside the training min..max (within
    :data:`EXTRAPOLATION_MARGIN`).

    Raises
    ------
    EstimationError
        As :func:`estimate` says.
    """
    if net.features == PRIOR_FEATURES:
        feats: RecordFeatures | PriorFeatures = _every_well_features(record, net)
        # trained on stick-slip only: a steady record's features lie outside that range, but
        # estimate() withholds both values on it with the reason, so it is no extrapolation
        steady = torque_oscillation(record.time, record.tau_m, T_START_S).steady
        return feats, *_in_range(feats.as_array(), given, net, refuse_far=not steady)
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
    return feats, *_in_range(feats.as_array(), given, net)


def _in_range(features: np.ndarray, given: Sequence[float], net: TrainedNetwork,
              refuse_far: bool = True) -> tuple[np.ndarray, list[str]]:
    """The network's row and the names of its values outside the training min..max;
    refused beyond :data:`EXTRAPOLATION_MARGIN` of the range (unless not ``refuse_far``)."""
    x = np.concatenate([features, np.asarray(given, dtype=float)])
    names = tuple(net.features.names) + tuple(net.given)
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
        if far and refuse_far:
            raise EstimationError(
                f"the record's features lie outside the training range of the network "
                f"{net.info.get('model_path', '(in memory)')} by more than "
                f"{EXTRAPOLATION_MARGIN:.0%} of it: {'; '.join(far[:3])}; the network would "
                "extrapolate " + ("(its training records all show stick-slip over the prior "
                                  "of wells: is this one's motion like theirs?)"
                                  if net.features == PRIOR_FEATURES else
                                  "(is this a record of the well and set-point it was trained "
                                  "on?)"))
    return x, outside


@dataclass(frozen=True)
class MlConfig:
    """How :func:`estimate` runs.

    Attributes
    ----------
    model : TrainedNetwork or path, optional
        The network (a stem, either file, or a folder from ``ml-study --well ... --ship``:
        :func:`~estimators.ml.model_io.model_stem`); default: chosen per record by
        :func:`default_model_for`.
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
    net = get_model(cfg.model if cfg.model is not None else default_model_for(record))
    if net.given or tuple(net.targets) not in (TARGETS, TARGETS + SCALE_TARGETS):
        raise EstimationError(
            f"the network {net.info.get('model_path', '(in memory)')} predicts "
            f"{', '.join(net.targets)} given {', '.join(net.given) or 'nothing'}: the ML "
            "estimator needs one that predicts mu_s and mu_k from the features alone (a network "
            "given mu_k is the hybrid estimator's, get_estimator('hybrid'))")
    feats, x, outside = checked_features(record, net)
    cal = cfg.calibration if cfg.calibration is not None else calibration_of(net)
    try:
        out = dict(zip(net.targets, (float(v) for v in net.predict(x)[0])))
    except ValueError as exc:
        raise EstimationError(f"features cannot enter the network: {exc}") from exc
    mu_s, mu_k = out["mu_s"], out["mu_k"]
    spec = net.info.get("dataset", {}).get("spec", {})
    osc = torque_oscillation(record.time, record.tau_m, FEATURE_DEFINITION["t_start_s"])
    found = Findings({"mu_s": mu_s, "mu_k": mu_k})
    if osc.steady:
        found.withhold("mu_s", osc.reason())
        found.withhold("mu_k", (
            "the network reads the stick-slip spectrum of tau_m and was trained on stick-slip "
            "records; on steady rotation it extrapolates (measured +7% to +9% of mu_k on a "
            "steady record): the RDF's or the observer's mu_k does not need stick-slip"))
    scales = {k: _interval_scale(cal, k, v) * out.get(f"{k}_scale", 1.0)
              for k, v in (("mu_s", mu_s), ("mu_k", mu_k))}
    for k, limit in net.info.get("identified_scale", {}).items():
        _withhold_unidentified(found, k, out[f"{k}_scale"], float(limit))
    estimates, reasons = found.returned, found.reasons
    scales = {k: s for k, s in scales.items() if estimates[k] is not None}
    return FrictionEstimate(
        method="ml", mu_s=estimates["mu_s"], mu_k=estimates["mu_k"], omega_c=None,
        runtime=time.perf_counter() - t0,
        intervals={k: cal.interval(k, v, scales[k]) for k, v in estimates.items()
                   if v is not None},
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
            "interval_scale": scales,
            "domain": _domain_text(net),
        },
    )


def _withhold_unidentified(found: Findings, name: str, scale: float, limit: float) -> None:
    """Withhold ``name`` when the every-well network's own error scale for the record (its
    expected |log(true/estimate)|) exceeds ``limit`` (the network's ``identified_scale``,
    chosen on its calibration set): the record does not identify it well."""
    if found.returned.get(name) is None or scale <= limit:
        return
    found.withhold(name, (
        f"the every-well network expects an error of {scale:.0%} on {name} for this record "
        f"(its error scale), more than the {limit:.0%} within which it returns {name}: the "
        "record's stick-slip does not identify it well"))


def _domain_text(net: TrainedNetwork) -> str:
    """How the record's well was checked (the diagnostics' ``domain``)."""
    if net.features == PRIOR_FEATURES:
        return ("inside the prior of wells it was trained on" if net.info.get("prior")
                else "no prior recorded in the model: not checked")
    domain = model_domain(net.info)
    return ("not recorded in the model: not checked" if domain is None
            else f"inside the training domain ({domain.source})")
