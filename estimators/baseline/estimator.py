"""The industry practice as an estimator: calibrate one friction factor so that a soft-string
torque-and-drag model gives the measured mean off-bottom rotating torque.

What a drilling engineer does today: take the surface torque while rotating off bottom, average
it over a window, and find the friction factor mu for which a torque-and-drag model matches it.
Here the model is the string's own, with the soft-string normal force of the well (buoyed
weight, tension and curvature; ``harness.well``), whatever normal-force model made the record,
and the same viscous damping as the plant:

    mean(tau_surface) = mu * C + k_t * mean(omega_td) * D,   C = int r_o F_N ds,  D = int rho J ds

The damping term is exact for the window's mean (the mean speed of every point of the string
over a long window is the top drive's). The Coulomb term is exact only in steady rotation:
in stick-slip the string spends part of the time stuck, held by static friction, and the mean
torque is not the kinetic torque (docs/baseline.md measures the bias). So the result is
returned as ``mu_k`` (the one friction factor), and ``mu_s`` is not estimated: a single
friction factor cannot tell static from kinetic friction.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from harness.record import Record
from harness.well import Well

from ..base import EstimationError, Findings, FrictionEstimate
from ..checks import Requirements, check_record, well_of
from ..rdf.uncertainty import mean_variance, symmetric
from ..regime import torque_oscillation

#: The model's own error in steady rotation, relative (the plant's grid against the continuous
#: soft-string integral: +0.13% measured on a steady soft-string record, tests/test_baseline.py).
SYSTEMATIC = 0.0025
#: The torque's correlation time in wave travel times (the Bartlett window of the mean's
#: variance, as the RDF's).
CORRELATION_TRAVEL_TIMES = 4.0
#: The rotation stops when the top-drive speed falls below this share of its median [-].
STOP_SHARE = 0.5
#: The bit may move this much in the averaging window [m].
MAX_DEPTH_CHANGE = 1.0
#: The bit is on bottom within this distance of the hole bottom [m].
ON_BOTTOM = 1.0
#: The soft-string factor and the record's own model's may differ by this share [-] (four times
#: the model's own error) before the factor stops being this string's mu_k.
MODEL_TOLERANCE = 4 * SYSTEMATIC
#: Why mu_s is None.
SINGLE_FACTOR = ("a single friction factor: the mean rotating torque gives one factor, which "
                 "cannot tell static from kinetic friction")


@dataclass(frozen=True)
class BaselineConfig:
    """Settings of the baseline.

    Attributes
    ----------
    window : (float, float) or None
        Start and end [s] of the averaging window (record time); None: from the end of the
        start-up (:func:`startup_end`) to the end of the record.
    torque : str
        ``"surface"`` (tau_surface, a torque sub; default when the record has it) or
        ``"motor"`` (tau_m; its mean equals the surface torque's over a window in which the
        top-drive speed does not drift, J_TD * d(omega_td)/dt averaging out).
    settle : float
        Seconds after the top-drive speed first reaches 95% of its late median that still
        count as start-up [s].
    normal_force : str
        The torque-and-drag model's normal force: ``"softString"`` (the industry practice,
        default) or ``"record"`` (the record's own ``normalForceModel``: separates the bias
        of the mean torque in stick-slip from that of the normal-force model).
    """

    window: tuple[float, float] | None = None
    torque: str | None = None
    settle: float = 10.0
    normal_force: str = "softString"


def startup_end(time: np.ndarray, omega_td: np.ndarray, settle: float = 10.0) -> float:
    """End of the start-up [s]: when the top-drive speed (1 s moving mean) first reaches 95% of
    its median over the second half of the record, plus ``settle`` seconds."""
    t = np.asarray(time, dtype=float)
    w = np.asarray(omega_td, dtype=float)
    fs = 1.0 / float(np.median(np.diff(t)))
    k = max(1, int(round(fs)))
    smooth = np.convolve(w, np.ones(k) / k, mode="same")
    late = float(np.median(w[t >= t[0] + 0.5 * (t[-1] - t[0])]))
    if not late > 0.0:
        raise EstimationError(f"the top drive does not rotate in the second half of the record "
                              f"(median omega_td {late:.3g} rad/s)")
    reached = np.flatnonzero(smooth >= 0.95 * late)
    return float(t[reached[0]]) + settle if reached.size else float(t[-1])


def check_one_state(record: Record, sel: np.ndarray) -> None:
    """Refuse an averaging window that mixes states a single factor cannot stand for: the
    rotation stopping (the top-drive speed's 1 s median below :data:`STOP_SHARE` of its
    median), the bit
    moving by more than :data:`MAX_DEPTH_CHANGE` (a record with depth channels), or the bit
    on bottom (closer than :data:`ON_BOTTOM` to the hole bottom: the bit's torque is in the
    mean). Each names where; cut the record into its off-bottom windows (the ``log``
    command does)."""
    from scipy.ndimage import median_filter

    t = np.asarray(record.time, dtype=float)[sel]
    fs = float(record.sample_rate)
    # the speed's 1 s moving median: the channel's noise is not a stop
    w = median_filter(np.asarray(record.omega_td, dtype=float),
                      size=max(1, int(round(fs))), mode="nearest")[sel]
    level = float(np.median(w))
    stopped = np.flatnonzero(w < STOP_SHARE * level)
    if stopped.size > max(1, int(0.01 * w.size)):
        raise EstimationError(
            f"the rotation stops in the averaging window (the top-drive speed below "
            f"{STOP_SHARE:.0%} of its median from t = {t[stopped[0]]:.1f} s): one friction "
            "factor cannot average a stop into the rotating torque; cut the record into its "
            "rotating windows")
    bit = getattr(record, "bit_depth", None)
    hole = getattr(record, "hole_depth", None)
    if bit is not None:
        b = np.asarray(bit, dtype=float)[sel]
        if float(np.nanmax(b) - np.nanmin(b)) > MAX_DEPTH_CHANGE:
            raise EstimationError(
                f"the bit moves by {float(np.nanmax(b) - np.nanmin(b)):.1f} m in the averaging "
                f"window (at most {MAX_DEPTH_CHANGE:g} m): the torque of one depth is one "
                "factor; cut the record at one depth")
        if hole is not None:
            gap = np.asarray(hole, dtype=float)[sel] - b
            on = np.flatnonzero(gap <= ON_BOTTOM)
            if on.size:
                raise EstimationError(
                    f"the bit is on bottom in the averaging window from t = {t[on[0]]:.1f} s "
                    f"(within {ON_BOTTOM:g} m of the hole bottom): the bit's torque is in the "
                    "mean; the baseline reads off-bottom rotation only")


def model_mismatch(mu: float, coulomb_torque: float, used: Well, own: Well) -> str:
    """Why the factor ``mu`` of the normal force ``used`` is not the string's mu_k: the
    record's ``own`` model (its well's ``normalForceModel``) puts a Coulomb integral under the
    same torque that gives a factor more than :data:`MODEL_TOLERANCE` away; "" if none.

    A factor absorbs every error of its normal force (on a near-vertical well the soft-string
    force, tension times curvature, is several times the gravity model's), so a confident
    soft-string factor of a string that the record says is another model is a wrong number.
    """
    if used.normal_force_model == own.normal_force_model:
        return ""
    mu_own = coulomb_torque / own.coulomb_integral()
    if abs(mu - mu_own) <= MODEL_TOLERANCE * abs(mu_own):
        return ""
    return (f"the normal force decides the factor: the soft-string force (the industry "
            f"practice) gives {mu:.4f}, the record's own {own.normal_force_model} model "
            f"{mu_own:.4f} ({100 * (mu / mu_own - 1):+.0f}%, more than the "
            f"{100 * MODEL_TOLERANCE:g}% the model allows): the string's mu_k is the one of "
            "its own normal force; BaselineConfig(normal_force='record') estimates with it")


def min_duration(config: BaselineConfig | None, well: Any, sample_rate: float) -> float:
    """The shortest record [s] :func:`estimate` can accept: the settling after the start-up
    (the start-up itself comes on top; its length shows only in the record) and two samples."""
    cfg = config or BaselineConfig()
    return float(cfg.settle) + 2.0 / sample_rate


def estimate(record: Record, config: BaselineConfig | None = None) -> FrictionEstimate:
    """The friction factor that makes the soft-string model match the mean rotating torque.

    Returns
    -------
    FrictionEstimate
        ``mu_k`` the calibrated factor; ``mu_s`` and ``omega_c`` None. Diagnostics: the window,
        the torque channel, the mean torque, the damping torque, the Coulomb integral C of the
        soft-string normal force, ``torque_oscillation`` and how the interval was made;
        ``reasons["mu_s"]`` says why mu_s is None; mu_k is None with a reason in stick-slip
        and where the soft-string factor and the record's own normal-force model's differ by
        more than :data:`MODEL_TOLERANCE` (:func:`model_mismatch`). The 90% interval of mu_k: the mean's
        standard error (Newey-West over 4 travel times) and the model's 0.25%; in stick-slip
        it spans the torque's 5-95% swing, since the mean cannot place the kinetic torque.

    Raises
    ------
    EstimationError
        The record checks of :mod:`estimators.checks` (a missing channel or parameter by
        name, non-finite samples, a gap), no usable window (too short, not rotating).
    """
    t0 = _time.perf_counter()
    cfg = config or BaselineConfig()
    torque = cfg.torque or ("surface" if record.tau_surface is not None else "motor")
    if torque not in ("surface", "motor"):
        raise EstimationError(f"torque must be 'surface' or 'motor', got {torque!r}")
    channel = "tau_surface" if torque == "surface" else "tau_m"
    fs = check_record(record, Requirements("the baseline", (channel, "omega_td"), ("k_t",)))
    t = np.asarray(record.time, dtype=float)
    w = np.asarray(record.omega_td, dtype=float)
    tau = np.asarray(record.channel(channel), dtype=float)
    start, end = cfg.window or (startup_end(t, w, cfg.settle), float(t[-1]))
    sel = (t >= start) & (t <= end)
    if sel.sum() < 2 or not end > start:
        why = ("" if cfg.window else
               f"the record lasts {t[-1] - t[0]:g} s; the baseline needs at least the start-up "
               f"and {cfg.settle:g} s of settling ({start - t[0]:.1f} s here) and a window after "
               "them: ")
        raise EstimationError(f"{why}the averaging window {start:.1f}-{end:.1f} s holds no "
                              f"samples (record {t[0]:.1f}-{t[-1]:.1f} s)")
    check_one_state(record, sel)
    omega_mean = float(w[sel].mean())
    if not omega_mean > 0.0:
        raise EstimationError(f"the string does not rotate in the window (mean omega_td "
                              f"{omega_mean:.3g} rad/s)")
    k_t = float(record.parameter("k_t"))
    if cfg.normal_force not in ("softString", "record"):
        raise EstimationError(f"normal_force must be 'softString' or 'record', got "
                              f"{cfg.normal_force!r}")
    well = record_well = well_of(record, "the baseline")
    if cfg.normal_force == "softString" and well.normal_force_model != "softString":
        # the soft-string force buoys the string: the mud density must be the record's, never
        # the Well class's default
        try:
            mud = float(record.parameter("mudDensity"))
        except KeyError:
            raise EstimationError(
                "the record has no mudDensity, which the baseline's soft-string normal force "
                "needs (buoyancy); give it with the well's metadata, or use "
                "BaselineConfig(normal_force='record')") from None
        well = replace(well, normal_force_model="softString", mud_density=mud)
    coulomb = well.coulomb_integral()
    damping = k_t * omega_mean * well.damping_integral()
    tau_mean = float(tau[sel].mean())
    mu = (tau_mean - damping) / coulomb
    if not math.isfinite(mu) or mu <= 0.0:
        raise EstimationError(f"the mean torque {tau_mean:.0f} N.m does not exceed the damping "
                              f"torque {damping:.0f} N.m: no positive friction factor fits")
    # the mean's own uncertainty: the torque's noise and oscillation, correlated over a few
    # travel times
    lags = int(round(CORRELATION_TRAVEL_TIMES * well.travel_time * fs))
    sd = math.sqrt(mean_variance(tau - tau_mean, sel, lags)) / coulomb
    interval = symmetric(mu, sd, SYSTEMATIC * mu)
    osc = torque_oscillation(t, tau, start)
    # sustained oscillation is stick-slip; a torsional ring-down after the start decays and
    # averages out: judged on the window's second half
    late = torque_oscillation(t, tau, 0.5 * (start + end))
    found = Findings({"mu_k": float(mu)})
    model_reason = model_mismatch(mu, tau_mean - damping, well, record_well)
    if model_reason:
        found.withhold("mu_k", model_reason)
    if not late.steady:
        # in stick-slip the mean torque is not the kinetic torque: the kinetic torque lies
        # somewhere in the torque's swing, which the mean cannot place (docs/baseline.md)
        lo, hi = (float(np.quantile(tau[sel], q)) for q in (0.05, 0.95))
        found.withhold("mu_k", (
            f"the torque keeps oscillating through the window (stick-slip: its largest "
            f"oscillation over the window's second half is {100 * late.ratio:.0f}% of its "
            f"mean): the mean torque is not the kinetic torque, "
            f"which lies anywhere in the swing ({(lo - damping) / coulomb:.3f} to "
            f"{(hi - damping) / coulomb:.3f} as a factor); the RDF's or the start-up "
            "estimator's mu_k does not need steady rotation"))
    diagnostics: dict[str, Any] = {
        "window": (float(start), float(end)), "torque": torque, "samples": int(sel.sum()),
        "tau_mean": tau_mean, "omega_td_mean": omega_mean, "damping_torque": damping,
        "coulomb_integral": coulomb, "normal_force_model": well.normal_force_model,
        "torque_oscillation": osc,
        "interval": "the mean's standard error and the model's 0.25%",
    }
    diagnostics.update(found.unidentified())
    mu_k = found.returned["mu_k"]
    return FrictionEstimate(method="baseline", mu_k=mu_k, runtime=_time.perf_counter() - t0,
                            intervals={"mu_k": interval} if mu_k is not None else {},
                            reasons={"mu_s": SINGLE_FACTOR, **found.reasons},
                            diagnostics=diagnostics)
