"""``estimate(record) -> FrictionEstimate``: mu_s and mu_k from one start-up from rest, the
field data's estimator (docs/drilling-log.md).

A rig starts the string from rest after every connection, off bottom: the breakaway shows
the static friction, the rotation after it the kinetic friction. The window (60-180 s of
top-drive speed and top-drive torque, no torque sub, 1-10 Hz) is replayed from rest through
DrillString.fmu at trial frictions and mu_s and mu_k are fitted together
(:mod:`.fit`). The top drive of the replay is the rig's controller when the record states it
(``kp``, ``ki``, ``setpointTimeConstant``: the well file's ``[top_drive]``), else the measured
speed imposed (:mod:`.replay`); the first that reproduces the window is used and the estimate
says which (``diagnostics["drive"]``). A window neither reproduces (its best replay leaves more
than :data:`RESIDUAL_LIMIT` times the noise in the comparison band) gives None with the
reason: its string, its drive or its data are not what the model says.

Record checks (:mod:`estimators.checks`): tau_m and omega_td finite and uniform, at least
:data:`MIN_DURATION` long, at 0.5 Hz or more, the string, survey, ``omega_c``, ``k_t`` and
``J_TD`` given; the window must start at rest (the top-drive speed within its noise of zero
over the first samples) and rotate in its second half.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from harness.record import Record

from ..base import EstimationError, Findings, FrictionEstimate
from ..calibration import IntervalCalibration, shipped
from ..checks import Requirements, check_record, well_of
from ..noise_level import noise_level, snr_db
from .fit import WindowFit, safe_fit
from .replay import LOW_RATE_HZ, WindowReplay, drive_of

#: Shortest window [s]: the acceleration, the breakaway and enough rotation for the tail.
MIN_DURATION = 40.0
#: Lowest sample rate [Hz].
MIN_RATE = 0.5
#: A replay reproduces the window when its head cost per channel is at most this [-] (the
#: noise explains the residual) ...
RESIDUAL_LIMIT = 2.5
#: ... or when its RMS torque residual over the head is at most this share of the head's
#: torque swing (a model error small against the signal: a speed imposed from a noisy trace
#: leaves more than the noise, but not much of the torque).
MISFIT_LIMIT = 0.2
#: The shipped interval calibration (estimators/calibration/startup.json).
CALIBRATION = "startup"
#: Below this sample rate [Hz] the intervals have calibration entries of their own
#: (``mu_s@low_rate``, ``mu_k@low_rate``).
LOW_RATE = LOW_RATE_HZ
LOW_RATE_SUFFIX = "@low_rate"
#: How far below the lowest SNR of the calibration (its provenance's ``snr_db``) a window's
#: own SNR estimate may fall [dB]: at 10 Hz the estimate came within 2.5 dB of the noise added
#: (17.5-21.8 dB on 20 dB windows), and at 10 dB the fit was off by up to 41% in mu_s across
#: wells.
SNR_MARGIN_DB = 7.0
REQUIREMENTS = Requirements("the start-up estimator", ("tau_m", "omega_td"),
                            ("omega_c", "k_t", "J_TD"), min_duration=MIN_DURATION)


def min_duration(config: Any, well: Any, sample_rate: float) -> float:
    """The shortest window [s] :func:`estimate` accepts (:data:`MIN_DURATION`, on any well
    and at any rate it takes)."""
    return MIN_DURATION


@dataclass(frozen=True)
class StartupConfig:
    """How :func:`estimate` runs.

    Attributes
    ----------
    drives : tuple of str
        The drives to try, in order (``"controller"``, ``"speed"``).
    ratio_max : float
        Largest mu_s/mu_k tried [-].
    fmu : path or None
        DrillString.fmu (default: the built one).
    calibration : IntervalCalibration or None
        Scales of the intervals; None reads the shipped one.
    """

    drives: tuple[str, ...] = ("controller", "speed")
    ratio_max: float = 2.5
    fmu: Any = None
    calibration: IntervalCalibration | None = None


def _check_start(record: Record) -> None:
    w = np.asarray(record.omega_td, dtype=float)
    fs = float(record.sample_rate)
    sigma = noise_level(w, fs).sigma
    n = max(2, int(round(0.5 * fs)))
    if abs(float(np.mean(w[:n]))) > max(3.0 * sigma, 0.05):
        raise EstimationError(
            f"the window does not start at rest: the top-drive speed averages "
            f"{float(np.mean(w[:n])):.3g} rad/s over its first {n} samples (the start-up "
            "estimator replays a start from rest)")


def window_snr(record: Record) -> dict[str, float]:
    """Each compared channel's SNR estimate [dB] (:func:`estimators.noise_level.snr_db`)."""
    fs = float(record.sample_rate)
    return {c: float(snr_db(np.asarray(record.channel(c), dtype=float), fs))
            for c in ("tau_m", "omega_td")}


def noise_reason(snr: dict[str, float], cal: IntervalCalibration, fs: float) -> str:
    """Why the window is noisier than the intervals are calibrated for, or "". Not below
    :data:`LOW_RATE` [Hz]: there the estimate takes a sampled stick-slip cycle for noise
    (12.7-12.9 dB of tau_m on 30 dB windows at 1 Hz)."""
    calibrated = cal.provenance.get("snr_db") or []
    if not calibrated or fs < LOW_RATE:
        return ""
    floor = float(min(calibrated)) - SNR_MARGIN_DB
    worst = min(snr, key=snr.__getitem__)
    if snr[worst] >= floor:
        return ""
    return (f"the window is noisier than the intervals are calibrated for: {worst} has an SNR "
            f"of {snr[worst]:.1f} dB, and the calibration spans "
            f"{min(calibrated):g}-{max(calibrated):g} dB (trusted down to {floor:g} dB); at "
            "10 dB the fit was measured off by up to 41% in mu_s across wells "
            "(docs/drilling-log.md)")


def half_widths(fit: WindowFit) -> dict[str, float]:
    """The fit's own 90% half-widths, the larger side [-]."""
    return {name: max(hi - v, v - lo, 0.0) for name, v, (lo, hi) in (
        ("mu_s", fit.mu_s, fit.mu_s_interval), ("mu_k", fit.mu_k, fit.mu_k_interval))}


def error_scale(name: str, value: float, half_width: float) -> float:
    """The scale of an estimate's error that the calibration multiplies [-].

    mu_k: 1% of the estimate. The fit's own half-width (the tail mean's standard error over
    the replay's slope) does not predict the error: a steady tail has almost no spread, yet
    the replay's chaos and the speed's smoothing leave their 0.2-2%; a relative width,
    calibrated, is 1.9 times the RMSE on the calibration set against 12-38 times for the
    half-width. mu_s: the likelihood set's half-width with 3% of the estimate in quadrature
    (the head's cost is piecewise constant: a narrow set may sit on a plateau beside the
    truth), 1.7-2.3 times the RMSE.
    """
    if name == "mu_k":
        return 0.01 * abs(value)
    return math.hypot(half_width, 0.03 * value)


def interval_scales(fit: WindowFit) -> dict[str, float]:
    """:func:`error_scale` of each estimate of the fit."""
    half = half_widths(fit)
    return {name: error_scale(name, v, half[name])
            for name, v in (("mu_s", fit.mu_s), ("mu_k", fit.mu_k))}


def calibrated_name(name: str, fs: float) -> str:
    """The calibration's entry for ``name`` at sample rate ``fs`` [Hz]: the intervals are
    calibrated apart below :data:`LOW_RATE` (a 1 Hz log samples a stick-slip cycle a few
    times: the head's fit is looser than its likelihood set says)."""
    return name if fs >= LOW_RATE else f"{name}{LOW_RATE_SUFFIX}"


def calibration_scale(diagnostics: dict[str, Any], name: str) -> float:
    """The scale of ``name``'s error from an estimate's (kept) diagnostics."""
    return float(diagnostics["interval_scale"][name])


def calibration_path(config: "StartupConfig | None" = None) -> Any:
    """Where the start-up estimator reads its calibration."""
    from ..calibration import CALIBRATION_DIR

    return CALIBRATION_DIR / f"{CALIBRATION}.json"


def _fits(record: Record, cfg: StartupConfig) -> tuple[WindowFit | None, dict[str, str],
                                                        list[WindowFit]]:
    """The first drive whose replay reproduces the window; why each other one did not."""
    well = well_of(record, REQUIREMENTS.method)
    coulomb, damping = well.coulomb_integral(), well.damping_integral()
    k_t = float(record.parameter("k_t"))
    why = dict(drive_of(record))
    tried: list[WindowFit] = []
    for drive in cfg.drives:
        if why.get(drive):
            continue
        fit, failed = safe_fit(WindowReplay(record, drive, cfg.fmu), coulomb, damping, k_t,
                               cfg.ratio_max)
        if fit is None:
            why[drive] = failed
            continue
        tried.append(fit)
        if fit.head_cost <= RESIDUAL_LIMIT or fit.misfit <= MISFIT_LIMIT:
            return fit, why, tried
        why[drive] = (f"its best replay leaves {fit.head_cost:.1f} times the noise in the "
                      f"comparison band (at most {RESIDUAL_LIMIT:g}) and "
                      f"{fit.misfit:.0%} of the torque's swing (at most {MISFIT_LIMIT:.0%})")
    return None, why, tried


def estimate(record: Record, config: StartupConfig | None = None) -> FrictionEstimate:
    """mu_s and mu_k of a start-up window (module docstring).

    Returns
    -------
    FrictionEstimate
        ``method="startup"``: mu_s and mu_k with their 90% intervals, or both None with the
        reason when no drive reproduces the window (the best values in the diagnostics).
        Diagnostics: ``drive``, ``head_cost``, ``t_on`` [s], ``evaluations``,
        ``torque_and_drag_guess`` (mu_k of the soft-string torque), ``rows`` (the scanned
        rows), ``drives`` (why each other drive was not used), ``snr_db`` (each channel's
        SNR estimate), ``mu_s_unidentified``, ``mu_k_unidentified``. Both are None with the
        reason in a window (at 4 Hz or more) noisier than the calibration by more than
        :data:`SNR_MARGIN_DB` (:func:`noise_reason`), mu_s alone where its set reaches the largest mu_s tried.

    Raises
    ------
    EstimationError
        The record checks (a channel or parameter missing by name, non-finite samples, a
        gap, too short, too slow), a window that does not start at rest or does not rotate.
    """
    cfg = config or StartupConfig()
    fs = check_record(record, REQUIREMENTS)
    if fs < MIN_RATE:
        raise EstimationError(f"the record is sampled at {fs:g} Hz; the start-up estimator "
                              f"needs at least {MIN_RATE:g} Hz")
    _check_start(record)
    t0 = time.perf_counter()
    snr = window_snr(record)
    fit, why, tried = _fits(record, cfg)
    best = fit or (min(tried, key=lambda f: f.head_cost) if tried else None)
    found = Findings({"mu_s": best.mu_s if best else math.nan,
                      "mu_k": best.mu_k if best else math.nan})
    intervals: dict[str, tuple[float, float]] = {}
    if fit is None:
        reason = "no replay reproduces the window: " + "; ".join(
            f"{d}: {w}" for d, w in why.items() if w)
        found.withhold(("mu_s", "mu_k"), reason)
    else:
        cal = cfg.calibration if cfg.calibration is not None else shipped(CALIBRATION)
        if fit.mu_s_edge:
            found.withhold("mu_s", fit.mu_s_edge)
        noisy = noise_reason(snr, cal, fs)
        if noisy:
            found.withhold(("mu_s", "mu_k"), noisy)
        scales = interval_scales(fit)
        intervals = {k: cal.interval(calibrated_name(k, fs), v, scales[k]) for k, v in
                     (("mu_s", fit.mu_s), ("mu_k", fit.mu_k)) if k not in found.reasons}
    values = found.returned
    diag = {"drive": fit.drive if fit else None, "drives": {d: w for d, w in why.items() if w},
            "head_cost": best.head_cost if best else None,
            "likelihood_bound": best.bound if best else None, "snr_db": snr,
            "misfit": best.misfit if best else None, "t_on": best.t_on if best else None,
            "evaluations": sum(f.evaluations for f in tried),
            "torque_and_drag_guess": best.guess if best else None,
            "interval_scale": interval_scales(best) if best else None,
            "half_width": half_widths(best) if best else None,
            "rows": [asdict(r) for r in best.rows] if best else [],
            **{k: (None if v is None or not math.isfinite(v) else v)
               for k, v in found.unidentified().items()}}
    return FrictionEstimate(method="startup", mu_s=values["mu_s"], mu_k=values["mu_k"],
                            runtime=time.perf_counter() - t0, intervals=intervals,
                            reasons=dict(found.reasons), diagnostics=diag)


__all__ = ["MIN_DURATION", "REQUIREMENTS", "RESIDUAL_LIMIT", "StartupConfig", "estimate"]
