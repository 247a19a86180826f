"""``estimate(record) -> FrictionEstimate`` by the combined methodology (paper VI-D).

1. mu_k (and omega_c when the record identifies it) from the RDF, on the record's first
   ``short_duration`` seconds (the length the RDF and the network are made for; the whole
   record if shorter). The RDF's mu_k is the most robust of the three (docs/robustness.md).
2. mu_s candidates, each with mu_k fixed at the RDF's value:

   - ``replay | mu_k`` (:mod:`estimators.hybrid.replay`): the record's own string and top-drive
     controller replayed from rest with its set-point, mu_s fitted by least squares to the
     first 20 s (mu_k within the RDF's interval); decisive when the replay reproduces the
     record; it needs the record's constant set-point and controller parameters;
   - ``observer | mu_k``: the adaptive observer with law (13) off (``l_k = 0``, mu_k_hat held
     at the RDF's mu_k) on the whole record, its start-up stage scanning mu_s alone at that
     mu_k (``k_half_width = 0``); it needs a 600 s record (docs/observer.md) and gives mu_s
     from the breakaway when the record is clean: where the stage has full weight (25 dB and
     up, a fit that leaves only the noise) it is decisive and used alone;
   - ``ml | mu_k``: a network trained for mu_s alone with mu_k as an input
     (:mod:`workflows.hybrid_network`), on the same first seconds as the RDF; its interval is
     widened by how far the network's mu_s moves across the RDF's mu_k interval.

3. mu_s is their combination by intervals (:func:`estimators.hybrid.combine.combine`: the
   decisive ones alone when there are any); a candidate that does not apply (no set-point,
   record too short, another well, steady rotation) is left out with its reason, and
   contradicting candidates give None with both values.

``diagnostics["sources"]`` says where each returned number came from.
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from harness.fmu import FmuError
from harness.record import Record

from ..base import EstimationError, FrictionEstimate
from ..ml.estimator import MODELS_DIR, calibration_of, checked_features, get_model
from ..ml.features import FEATURE_DEFINITION
from ..observer import ObserverConfig
from ..observer import estimate as observer_estimate
from ..rdf import estimate as rdf_estimate
from ..rdf.estimator import min_duration as rdf_min_duration
from ..regime import torque_oscillation
from .combine import Candidate, combine
from .replay import REPLAY_SOURCE, ReplayConfig, replay_candidate

#: The shipped network for mu_s with mu_k given (Well B at the case depth 2500 m).
HYBRID_MODEL = MODELS_DIR / "hybrid_case_depth_2500m"
OBSERVER_SOURCE = "observer | mu_k"
ML_SOURCE = "ml | mu_k"


@dataclass(frozen=True)
class HybridConfig:
    """How the hybrid runs.

    Attributes
    ----------
    short_duration : float
        The RDF and the network read the record's first ``short_duration`` seconds [s] (the
        network knows 120 s records from rest).
    ml_model : path or None
        The network for mu_s given mu_k (default :data:`HYBRID_MODEL`); its training domain
        decides on which wells it is used.
    observer : ObserverConfig
        The observer's settings; the hybrid sets ``l_k = 0``, ``mu_k_0`` and the start-up
        stage's ``k_half_width = 0`` on top of them.
    replay : ReplayConfig
        The closed-loop replay of the start-up (:mod:`estimators.hybrid.replay`).
    sources : tuple of str
        The mu_s candidates to run (:data:`OBSERVER_SOURCE`, :data:`ML_SOURCE`,
        :data:`REPLAY_SOURCE`).
    """

    short_duration: float = 120.0
    ml_model: str | os.PathLike | None = None
    observer: ObserverConfig = field(default_factory=ObserverConfig)
    replay: ReplayConfig = field(default_factory=ReplayConfig)
    sources: tuple[str, ...] = (REPLAY_SOURCE, OBSERVER_SOURCE, ML_SOURCE)

    def __post_init__(self) -> None:
        if not self.short_duration > 0.0:
            raise ValueError(f"short_duration = {self.short_duration} s must be > 0")
        known = (REPLAY_SOURCE, OBSERVER_SOURCE, ML_SOURCE)
        bad = [s for s in self.sources if s not in known]
        if bad or not self.sources:
            raise ValueError(f"sources must be among {', '.join(map(repr, known))}; got "
                             f"{self.sources}")


def observer_candidate(record: Record, mu_k: float, cfg: HybridConfig) -> Candidate:
    """mu_s of the observer with mu_k held at ``mu_k`` (module docstring)."""
    t0 = time.perf_counter()
    base = cfg.observer
    oc = replace(base, gains={**base.gains, "l_k": 0.0}, mu_k_0=mu_k,
                 startup=replace(base.startup, k_half_width=0.0) if base.startup else None)
    try:
        est = observer_estimate(record, oc)
    except (EstimationError, FmuError) as exc:
        return Candidate(OBSERVER_SOURCE, None, None, str(exc), time.perf_counter() - t0)
    if est.mu_s is None:
        return Candidate(OBSERVER_SOURCE, None, None, est.reasons["mu_s"],
                         time.perf_counter() - t0)
    fit = est.diagnostics.get("startup")
    return Candidate(OBSERVER_SOURCE, est.mu_s, est.intervals["mu_s"], "",
                     time.perf_counter() - t0, decisive=fit is not None and fit.weight >= 1.0)


def ml_candidate(record: Record, mu_k: float, mu_k_interval: tuple[float, float],
                 cfg: HybridConfig) -> Candidate:
    """mu_s of the network given ``mu_k`` (module docstring)."""
    t0 = time.perf_counter()
    try:
        net = get_model(cfg.ml_model if cfg.ml_model is not None else HYBRID_MODEL)
        if tuple(net.given) != ("mu_k",) or tuple(net.targets) != ("mu_s",):
            raise EstimationError(
                f"the network {net.info.get('model_path', '(in memory)')} predicts "
                f"{', '.join(net.targets)} given {', '.join(net.given) or 'nothing'}; the hybrid "
                "needs one for mu_s given mu_k (python -m workflows.hybrid_network)")
        _, x, _ = checked_features(record, net, given=(mu_k,))
    except (EstimationError, FileNotFoundError) as exc:
        return Candidate(ML_SOURCE, None, None, str(exc), time.perf_counter() - t0)
    osc = torque_oscillation(record.time, record.tau_m, FEATURE_DEFINITION["t_start_s"])
    if osc.steady:
        return Candidate(ML_SOURCE, None, None, osc.reason(), time.perf_counter() - t0)
    rows = np.vstack([x, x, x])
    rows[1, -1], rows[2, -1] = mu_k_interval
    pred = net.predict(rows)[:, 0]
    mu_s = float(pred[0])
    lo, hi = calibration_of(net).interval("mu_s", mu_s)
    spread = 0.5 * abs(float(pred[2] - pred[1]))  # the RDF's mu_k interval carried through
    return Candidate(ML_SOURCE, mu_s, (lo - spread, hi + spread), "", time.perf_counter() - t0)


def min_duration(config: HybridConfig | None, well: Any, sample_rate: float) -> float:
    """The shortest record [s] :func:`estimate` accepts: the RDF's on its first
    ``short_duration`` seconds (without the RDF's mu_k the hybrid refuses)."""
    return rdf_min_duration(None, well, sample_rate)


def estimate(record: Record, config: HybridConfig | None = None) -> FrictionEstimate:
    """Estimate mu_k, mu_s (and omega_c where identified) by the combined methodology.

    Parameters
    ----------
    record : Record
        What the RDF needs (tau_surface, omega_td, the string) on its first ``short_duration``
        seconds; the replay needs the record's set-point and controller from rest, the observer
        candidate a 600 s record, the network's a record of the well it was trained on.
    config : HybridConfig, optional

    Returns
    -------
    FrictionEstimate
        ``method="hybrid"``: mu_k and its interval from the RDF; mu_s from the combined
        candidates (None with the reason when none applies or they contradict each other);
        omega_c as the RDF gives it. ``diagnostics``: ``sources`` (parameter -> where it
        came from), ``candidates`` (each mu_s candidate: source, value, interval, reason,
        runtime), ``weights`` (of the candidates used), ``rdf`` (the RDF's mu_k, its interval,
        samples used), ``short_duration`` [s], ``replay`` (the replay's slow-residual ratios,
        channels, runtime, mu_k row and a held-back value; empty when not run).

    Raises
    ------
    EstimationError
        When the RDF refuses the record (the hybrid has no mu_k to fix).
    """
    cfg = config or HybridConfig()
    t0 = time.perf_counter()
    short = (record.head(cfg.short_duration, measured=True)
             if record.duration > cfg.short_duration else record)
    try:
        rdf = rdf_estimate(short)
    except EstimationError as exc:
        raise EstimationError(f"the hybrid takes mu_k from the RDF, which refuses this "
                              f"record: {exc}") from exc
    if rdf.mu_k is None:
        raise EstimationError("the hybrid takes mu_k from the RDF, which identifies none on this "
                              f"record: {rdf.reasons.get('mu_k', 'no reason given')}")
    mu_k, mu_k_interval = float(rdf.mu_k), rdf.intervals["mu_k"]
    candidates = []
    replay: dict[str, Any] = {}
    if REPLAY_SOURCE in cfg.sources:
        candidate, replay = replay_candidate(record, mu_k, mu_k_interval, cfg.replay)
        candidates.append(candidate)
    if OBSERVER_SOURCE in cfg.sources:
        candidates.append(observer_candidate(record, mu_k, cfg))
    if ML_SOURCE in cfg.sources:
        candidates.append(ml_candidate(short, mu_k, mu_k_interval, cfg))
    mu_s = combine(candidates, "mu_s")
    intervals = {"mu_k": mu_k_interval}
    reasons: dict[str, str] = {}
    if mu_s.value is not None:
        assert mu_s.interval is not None
        intervals["mu_s"] = mu_s.interval
    else:
        reasons["mu_s"] = mu_s.reason
    if rdf.omega_c is not None:
        intervals["omega_c"] = rdf.intervals["omega_c"]
    elif "omega_c" in rdf.reasons:
        reasons["omega_c"] = rdf.reasons["omega_c"]
    sources = {"mu_k": "rdf", "mu_s": mu_s.source or None,
               "omega_c": "rdf" if rdf.omega_c is not None else None}
    return FrictionEstimate(
        method="hybrid", mu_s=mu_s.value, mu_k=mu_k, omega_c=rdf.omega_c,
        runtime=time.perf_counter() - t0, intervals=intervals, reasons=reasons,
        diagnostics={
            "sources": sources,
            "candidates": [asdict(c) for c in candidates],
            "weights": mu_s.weights,
            "rdf": {"mu_k": mu_k, "interval": mu_k_interval, "runtime": rdf.runtime,
                    "samples_used": rdf.diagnostics.get("samples_used")},
            "short_duration": float(short.duration),
            "replay": replay,
        })


__all__ = ["HYBRID_MODEL", "HybridConfig", "ML_SOURCE", "OBSERVER_SOURCE", "estimate",
           "ml_candidate", "observer_candidate"]
