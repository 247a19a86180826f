"""Dimensionless features of the every-well network: the record read in its well's own units.

One network serves every well of the prior of wells (:mod:`harness.well_prior`) because its
inputs carry no unit of a particular well: each torque is divided by the well's Coulomb
torque scale at unit friction, each frequency by the string's first torsional mode, each speed
by the stick band, and the rig enters through the groups that shape its stick-slip. From the
record's metadata (:class:`harness.well.Well`: sections, survey, normal force) and the rig's
parameters (``k_t``, ``omega_c``, ``J_TD``, ``kp``, ``ki``):

- C = int r_o*F_N ds [N*m], the Coulomb torque of the rotating string at unit friction
  (:meth:`~harness.well.Well.coulomb_integral`: the steady kinetic torque is mu_k*C plus the
  damping torque k_t*omega*D, D = int rho*J ds);
- omega_1 [rad/s], the string's lowest torsional mode with the top held and the bit free
  (:meth:`~harness.well.Well.lowest_mode`), and T, the wave's travel time surface to bit;
- Z, the drill pipe's torsional impedance at the top [N*m*s]; omega_sp, the top drive's mean
  speed after ``t_start`` (the PI's integral action holds it at the set-point) [rad/s].

The record's observables, after ``t_start`` (20 s: the start-up left out) unless said:

======================  ==================================================================
``tau_mean``            mean tau_m / C
``tau_high``            95th percentile of tau_m low-passed at 8 f_1, / C (the torque that
                        breaks the stuck string free: near mu_s*C in deep stick-slip)
``tau_low``             5th percentile of the same, / C
``tau_peak``            its 99.5th percentile, / C (the cycle's peak)
``tau_skew``            its skewness (the waveform's asymmetry: slow wind-up, fast release)
``gain_1``, ``gain_2``  the two dominant spectral peaks of tau_m (:mod:`estimators.spectrum`), / C
``freq_1``, ``freq_2``  their frequencies / f_1 (f_1 = omega_1 / 2 pi)
``tau_startup_peak``    largest low-passed tau_m before ``t_start``, / C (the first breakaway)
``startup_peak_time``   its time from the record's start, times omega_1
``speed_swing``         standard deviation of the low-passed omega_td / omega_sp
``speed_low``           its 5th percentile / omega_sp (how far the top drive slows in a stick)
``speed_skew``          its skewness
======================  ==================================================================

The well's and the rig's groups (what the physics of a torsional string with distributed
Coulomb friction, a stick band and a PI top drive says shapes the motion):

======================  ==================================================================
``damping_share``       k_t*omega_sp*D / C: the damping torque against the Coulomb torque
``wave_share``          Z*omega_sp / C: the torque a wave carries at the set-point speed
                        against the Coulomb torque (the stick-slip number)
``speed_ratio``         omega_sp / omega_c
``mode_travel``         omega_1*T: the BHA's inertia lowers it below pi/2
``damping_travel``      k_t*T: a wave's decay over one travel
``kp_impedance``        kp / Z: with ki and J_TD the top drive's impedance at the mode, which
``ki_impedance``        ki / (Z*omega_1)   sets how much of a wave the top reflects:
``inertia_impedance``   J_TD*omega_1 / Z   r = (Z - Z_td)/(Z + Z_td), Z_td = kp + ki/(i w) + i w J_TD
``setpoint_filter``     the set-point filter's time constant times omega_1 (how fast the
                        start-up drives the string: it shapes the first breakaway)
``coulomb_centroid``    the travel-time centroid of the Coulomb torque along the string, / T
                        (friction at the bit or spread along the pipe)
``mean_inclination``    length-weighted mean inclination of the drill pipe [rad]
``soft_string``         1 for the softString normal-force model, 0 for gravity
======================  ==================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from harness.filters import lowpass
from harness.well import Well

from ..base import EstimationError
from ..spectrum import T_START_S, dominant_peaks

#: The observables, then the groups, in the order of a feature row.
OBSERVABLES = ("tau_mean", "tau_high", "tau_low", "tau_peak", "tau_skew", "gain_1", "gain_2",
               "freq_1", "freq_2", "tau_startup_peak", "startup_peak_time", "speed_swing",
               "speed_low", "speed_skew")
GROUPS = ("damping_share", "wave_share", "speed_ratio", "mode_travel", "damping_travel",
          "kp_impedance", "ki_impedance", "inertia_impedance", "setpoint_filter",
          "coulomb_centroid", "mean_inclination", "soft_string")
PRIOR_FEATURE_NAMES: tuple[str, ...] = OBSERVABLES + GROUPS
#: Inputs the network takes as their logarithm (positive, spanning decades).
PRIOR_LOG_FEATURES = ("gain_1", "gain_2", "wave_share", "damping_share", "kp_impedance",
                      "ki_impedance", "inertia_impedance")
#: The low-pass of the percentiles: this many times the first mode's frequency [-] (the
#: stick-slip waveform's first harmonics kept, the white noise cut), at most 0.4 fs.
LOWPASS_MODES = 8.0
#: Percentiles of the low-passed torque [%]: high, low, peak.
PERCENTILES = (95.0, 5.0, 99.5)
#: The rig parameters the groups read (a record without one is refused, naming it).
RIG_PARAMETERS = ("k_t", "omega_c", "J_TD", "kp", "ki", "setpointTimeConstant")

PRIOR_FEATURE_DEFINITION = {
    "name": "every-well/1",
    "t_start_s": T_START_S,
    "signals": "tau_m [N*m], omega_td [rad/s]",
    "features": list(PRIOR_FEATURE_NAMES),
    "log_features": list(PRIOR_LOG_FEATURES),
    "lowpass": f"zero-phase Butterworth at {LOWPASS_MODES:g} f_1 (at most 0.4 fs)",
    "percentiles": list(PERCENTILES),
    "scales": "C = int r_o F_N ds (Well.coulomb_integral), f_1 = Well.lowest_mode()/(2 pi), "
              "T = Well.travel_time, Z = the top section's impedance, omega_sp = mean omega_td "
              "after t_start",
}


@dataclass(frozen=True)
class WellScales:
    """A well's own units and groups, from its metadata and the record's mean speed.

    Attributes
    ----------
    coulomb : float
        C = int r_o*F_N ds [N*m].
    damping_integral : float
        D = int rho*J ds [kg*m^2].
    mode : float
        omega_1, the lowest torsional mode [rad/s].
    travel_time : float
        T [s].
    impedance : float
        Z of the top section [N*m*s].
    omega_sp : float
        Mean top-drive speed after t_start [rad/s].
    groups : dict
        :data:`GROUPS` -> value [-] (``mean_inclination`` in rad).
    """

    coulomb: float
    damping_integral: float
    mode: float
    travel_time: float
    impedance: float
    omega_sp: float
    groups: dict[str, float]


def _rig(record: Any) -> dict[str, float]:
    out = {}
    for name in RIG_PARAMETERS:
        try:
            out[name] = float(record.parameter(name))
        except KeyError as exc:
            raise EstimationError(f"the every-well network needs {name} in the record's "
                                  f"metadata: {exc}") from exc
    return out


def coulomb_centroid(well: Well) -> float:
    """Travel-time centroid of the Coulomb torque density along the string, over T [-]."""
    prof = well.profile()
    c = np.array([s.c for s in well.sections])[well.section_index(prof.md)]
    steps = np.diff(prof.md)
    tau = np.concatenate([[0.0], np.cumsum(steps / (0.5 * (c[1:] + c[:-1])))])
    dC = np.diff(prof.cumulative)
    total = float(np.sum(dC))
    if not total > 0:
        return 0.5
    return float(np.sum(0.5 * (tau[1:] + tau[:-1]) * dC) / total / well.travel_time)


def well_scales(record: Any, omega_sp: float) -> WellScales:
    """The well's scales and groups for a record whose top drive turns at ``omega_sp``.

    Raises
    ------
    EstimationError
        When the metadata does not describe a well (missing or invalid), or its Coulomb
        integral is zero (a vertical string without side force has no friction scale).
    """
    try:
        well = Well.from_record(record)
    except (KeyError, ValueError, OSError) as exc:
        raise EstimationError(f"the record's well cannot be built: {exc}") from exc
    rig = _rig(record)
    C, D = well.coulomb_integral(), well.damping_integral()
    if not C > 0:
        raise EstimationError(f"the well's Coulomb integral is {C:g} N*m: no side force, no "
                              "friction torque to scale by")
    w1, T, Z = well.lowest_mode(), well.travel_time, well.sections[0].Z
    groups = {
        "damping_share": rig["k_t"] * omega_sp * D / C,
        "wave_share": Z * omega_sp / C,
        "speed_ratio": omega_sp / rig["omega_c"],
        "mode_travel": w1 * T,
        "damping_travel": rig["k_t"] * T,
        "kp_impedance": rig["kp"] / Z,
        "ki_impedance": rig["ki"] / (Z * w1),
        "inertia_impedance": rig["J_TD"] * w1 / Z,
        "setpoint_filter": rig["setpointTimeConstant"] * w1,
        "coulomb_centroid": coulomb_centroid(well),
        "mean_inclination": well.mean_inclination("pipe"),
        "soft_string": 1.0 if well.normal_force_model == "softString" else 0.0,
    }
    return WellScales(C, D, w1, T, Z, omega_sp, groups)


@dataclass(frozen=True)
class PriorFeatures:
    """The every-well network's inputs for one record (:data:`PRIOR_FEATURE_NAMES`).

    Attributes
    ----------
    observables : dict
        :data:`OBSERVABLES` -> value [-].
    scales : WellScales
        The well's units and groups.
    """

    observables: dict[str, float]
    scales: WellScales

    def as_array(self) -> np.ndarray:
        values = {**self.observables, **self.scales.groups}
        return np.array([values[n] for n in PRIOR_FEATURE_NAMES], dtype=float)

    def as_dict(self) -> dict[str, float]:
        return dict(zip(PRIOR_FEATURE_NAMES, self.as_array().tolist()))


def _skewness(x: np.ndarray) -> float:
    """Sample skewness E[(x - mean)^3]/std^3 [-] (0 for a flat signal): the stick-slip
    waveform's asymmetry (a slow build-up and a fast release)."""
    d = x - np.mean(x)
    sd = float(np.sqrt(np.mean(d * d)))
    return float(np.mean(d**3) / sd**3) if sd > 0 else 0.0


def _smooth(x: np.ndarray, fs: float, mode_hz: float) -> np.ndarray:
    return lowpass(x, min(LOWPASS_MODES * mode_hz, 0.4 * fs), fs)


def prior_features(record: Any, t_start: float = T_START_S) -> PriorFeatures:
    """All inputs of the every-well network for a :class:`harness.record.Record` (tau_m and
    omega_td, and the well's metadata; see the module docstring).

    Raises
    ------
    EstimationError
        When the spectral peaks cannot be computed (:func:`estimators.spectrum.dominant_peaks`),
        the record has no omega_td or its top drive does not turn, or the metadata lacks what
        the scales need (named).
    """
    t = np.asarray(record.time, dtype=float)
    tau = np.asarray(record.tau_m, dtype=float)
    try:
        omega = np.asarray(record.channel("omega_td"), dtype=float)
    except KeyError as exc:
        raise EstimationError("the every-well network needs omega_td (the top drive's mean "
                              "speed is its speed scale)") from exc
    after = t >= t_start
    omega_sp = float(np.mean(omega[after]))
    if not omega_sp > 0:
        raise EstimationError(f"the top drive's mean speed after {t_start:g} s is "
                              f"{omega_sp:.3g} rad/s: it does not turn")
    peaks = dominant_peaks(t, tau, t_start=t_start)
    sc = well_scales(record, omega_sp)
    fs = 1.0 / float(np.median(np.diff(t)))
    f1 = sc.mode / (2.0 * math.pi)
    smooth_tau = _smooth(tau, fs, f1)
    hi, lo, peak = np.percentile(smooth_tau[after], PERCENTILES)
    smooth_w = _smooth(omega, fs, f1)[after]
    C = sc.coulomb
    head = smooth_tau[~after] if np.any(~after) else smooth_tau[:1]
    k_peak = int(np.argmax(head))
    obs = {
        "tau_mean": float(np.mean(tau[after])) / C,
        "tau_high": float(hi) / C,
        "tau_low": float(lo) / C,
        "tau_peak": float(peak) / C,
        "tau_skew": _skewness(smooth_tau[after]),
        "gain_1": peaks.gain_1 / C,
        "gain_2": peaks.gain_2 / C,
        "freq_1": peaks.freq_1 / f1,
        "freq_2": peaks.freq_2 / f1,
        "tau_startup_peak": float(head[k_peak]) / C,
        "startup_peak_time": float(t[k_peak] - t[0]) * sc.mode,
        "speed_swing": float(np.std(smooth_w)) / omega_sp,
        "speed_low": float(np.percentile(smooth_w, PERCENTILES[1])) / omega_sp,
        "speed_skew": _skewness(smooth_w),
    }
    return PriorFeatures(obs, sc)


__all__ = ["GROUPS", "OBSERVABLES", "PRIOR_FEATURE_DEFINITION", "PRIOR_FEATURE_NAMES",
           "PRIOR_LOG_FEATURES", "PriorFeatures", "WellScales", "coulomb_centroid",
           "prior_features", "well_scales"]
