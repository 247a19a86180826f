"""Spectral features of the motor torque (paper section V, Algorithm 3 steps 1-2, 4-5).

Definition (``FEATURE_DEFINITION`` is stored beside every trained model):

- the part of the record after ``t_start`` (20 s by default: the start-up from rest is not
  part of the stick-slip regime the network learns);
- the amplitude spectrum of :mod:`estimators.spectrum` (shared with the stick-slip test of
  :mod:`estimators.regime`): the mean removed, a Hann window applied, zero-padded to ``pad``
  times the length (next power of two), scaled so that a sinusoid of amplitude A shows a peak
  of height A;
- its two dominant peaks (:func:`estimators.spectrum.dominant_peaks`): the two largest local
  maxima above ``f_min`` (0.05 Hz, to leave out the residual trend) and at or below ``f_max``
  (5 Hz), at least ``min_separation`` apart, each refined by quadratic interpolation of the log
  amplitude over its three bins;
- the mean of tau_m over the same part [N*m]: the k = 1 (zero-frequency) bin of the paper's DFT
  divided by the number of samples, ``|y_hat(1)|/M``. The paper's DFT keeps that bin, and for a
  motor torque it is by far the largest modulus (mean 8-30 kN*m against oscillation amplitudes
  of a few kN*m), so its "dominant peak" is this term; the peaks above are taken after removing
  it (the paper's "dominant peak after a given cut-off frequency"). It carries most of the
  information on mu_k (docs/ml.md: ablation);
- plus two well features from the record's metadata: the bit depth (MD) [m]
  (``record.parameter("bitDepth")``) and the length-weighted mean inclination of the drill pipe
  [rad], (1/L_pipe) * integral of inc(md) over the pipe's measured depths 0..bitDepth - L_below
  (L_below: BHA and intermediate sections), from the record's survey (``surveyFile``; the
  built-in Well B survey when empty).

:func:`record_features` returns all seven, in :data:`FEATURE_NAMES` order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from harness.well import Well

from ..base import EstimationError
from ..spectrum import (F_MAX_HZ, F_MIN_HZ, MIN_SEPARATION_HZ, PAD, T_START_S, SpectralPeaks,
                        amplitude_spectrum, dominant_peaks)

#: The features, in order (units: N*m, N*m, Hz, N*m, Hz, m, rad).
FEATURE_NAMES = ("mean_tau_m", "gain_1", "freq_1", "gain_2", "freq_2", "bit_depth", "mean_inclination")

FEATURE_DEFINITION = {
    "signal": "tau_m [N*m]",
    "t_start_s": T_START_S,
    "detrend": "mean removed",
    "window": "hann",
    "pad": PAD,
    "f_min_hz": F_MIN_HZ,
    "f_max_hz": F_MAX_HZ,
    "min_separation_hz": MIN_SEPARATION_HZ,
    "peak_refinement": "quadratic interpolation of log amplitude over 3 bins",
    "amplitude": "2*|X|/sum(window): a sinusoid of amplitude A gives A",
    "features": list(FEATURE_NAMES),
    "units": ["N*m", "N*m", "Hz", "N*m", "Hz", "m", "rad"],
    "mean_tau_m": "mean of tau_m after t_start = |DFT bin 0| / M [N*m]",
    "bit_depth": "record.parameter('bitDepth'), MD of the bit [m]",
    "mean_inclination": "length-weighted mean inclination of the drill pipe over its MD range [rad]",
}


@dataclass(frozen=True)
class RecordFeatures:
    """The network's inputs for one record (:data:`FEATURE_NAMES`).

    Attributes
    ----------
    mean_tau_m : float
        Mean motor torque after ``t_start`` (the zero-frequency DFT bin over M) [N*m].
    peaks : SpectralPeaks
        The two dominant peaks of the motor-torque spectrum (mean removed).
    bit_depth : float
        Bit depth (MD) [m].
    mean_inclination : float
        Length-weighted mean inclination of the drill pipe [rad].
    """

    mean_tau_m: float
    peaks: SpectralPeaks
    bit_depth: float
    mean_inclination: float

    def as_array(self) -> np.ndarray:
        p = self.peaks
        return np.array([self.mean_tau_m, p.gain_1, p.freq_1, p.gain_2, p.freq_2, self.bit_depth,
                         self.mean_inclination], dtype=float)

    def as_dict(self) -> dict[str, float]:
        return dict(zip(FEATURE_NAMES, self.as_array().tolist()))


def mean_pipe_inclination(record: Any) -> float:
    """Length-weighted mean inclination of the drill pipe [rad] from a record's metadata
    (:class:`harness.well.Well`: minimum curvature, the FMU's string layout)."""
    try:
        return float(Well.from_record(record).mean_inclination("pipe"))
    except (KeyError, ValueError, OSError) as exc:
        raise EstimationError(f"cannot compute the mean drill-pipe inclination: {exc}") from exc


def record_features(record: Any, t_start: float = FEATURE_DEFINITION["t_start_s"]) -> RecordFeatures:
    """All network inputs of a :class:`harness.record.Record` (see the module docstring).

    Raises
    ------
    EstimationError
        When the spectral features cannot be computed (too short, flat or non-finite torque,
        fewer than two peaks) or the record lacks the well metadata (bitDepth, survey).
    """
    peaks = dominant_peaks(record.time, record.tau_m, t_start=t_start)
    try:
        depth = float(record.parameter("bitDepth"))
    except KeyError as exc:
        raise EstimationError(f"the record has no bit depth: {exc}") from exc
    t = np.asarray(record.time, dtype=float)
    mean_tau = float(np.mean(np.asarray(record.tau_m, dtype=float)[t >= t_start]))
    return RecordFeatures(mean_tau, peaks, depth, mean_pipe_inclination(record))


__all__ = ["FEATURE_DEFINITION", "FEATURE_NAMES", "RecordFeatures", "SpectralPeaks",
           "amplitude_spectrum", "dominant_peaks", "mean_pipe_inclination", "record_features"]
