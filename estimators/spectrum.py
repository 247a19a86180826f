"""The amplitude spectrum of a record channel and its dominant peaks (shared by the ML features
and the stick-slip test of :mod:`estimators.regime`).

- :func:`amplitude_spectrum`: the mean removed, a Hann window applied, zero-padded to ``pad``
  times the length (next power of two) for a finer frequency grid; the single-sided amplitude
  spectrum scaled so that a sinusoid of amplitude A shows a peak of height A (|X| divided by
  the window's sum, times 2).
- :func:`dominant_peaks`: over the part of the record after ``t_start`` (the start-up from
  rest is not the stick-slip regime the spectrum describes), the two largest local maxima
  above ``f_min`` (to leave out the residual trend) and at or below ``f_max``, at least
  ``min_separation`` apart, each refined by quadratic interpolation of the log amplitude over
  its three bins (exact for a Gaussian-shaped peak; for the Hann window the frequency error
  is below 1% of a bin).

The defaults below are the ML network's feature definition (``estimators.ml.features.
FEATURE_DEFINITION`` stores them beside every trained model) and the band in which
:mod:`estimators.regime` looks for stick-slip.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .base import EstimationError

#: The part of a record before this time [s] is left out (the start-up from rest).
T_START_S = 20.0
#: Zero-padding factor of the spectrum.
PAD = 4
#: The band of the peaks [Hz]: above the residual trend, below the string's higher modes.
F_MIN_HZ = 0.05
F_MAX_HZ = 5.0
#: The two dominant peaks lie at least this far apart [Hz].
MIN_SEPARATION_HZ = 0.05


@dataclass(frozen=True)
class SpectralPeaks:
    """The two dominant peaks of the motor-torque spectrum.

    Attributes
    ----------
    gain_1, gain_2 : float
        Peak amplitudes [N*m], gain_1 >= gain_2.
    freq_1, freq_2 : float
        Their frequencies [Hz].
    """

    gain_1: float
    freq_1: float
    gain_2: float
    freq_2: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def amplitude_spectrum(
    signal: np.ndarray, sample_rate: float, pad: int = PAD
) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of a mean-removed, Hann-windowed signal.

    Returns frequencies [Hz] and amplitudes [signal units]: a sinusoid of amplitude A at a
    bin frequency shows a peak of height A.
    """
    x = np.asarray(signal, dtype=float)
    x = x - x.mean()
    w = np.hanning(x.size)
    n_fft = 1 << int(np.ceil(np.log2(max(1, pad * x.size))))
    spec = np.fft.rfft(x * w, n=n_fft)
    amp = 2.0 * np.abs(spec) / w.sum()
    freq = np.fft.rfftfreq(n_fft, d=1.0 / sample_rate)
    return freq, amp


def _refine(freq: np.ndarray, amp: np.ndarray, k: int) -> tuple[float, float]:
    """Quadratic interpolation of log amplitude around bin k: (frequency, amplitude)."""
    if k <= 0 or k >= amp.size - 1:
        return float(freq[k]), float(amp[k])
    a, b, c = np.log(np.maximum(amp[k - 1 : k + 2], 1e-300))
    denom = a - 2.0 * b + c
    delta = 0.5 * (a - c) / denom if denom < 0 else 0.0
    delta = float(np.clip(delta, -0.5, 0.5))
    df = freq[1] - freq[0]
    return float(freq[k] + delta * df), float(np.exp(b - 0.25 * (a - c) * delta))


def dominant_peaks(
    time: np.ndarray,
    tau_m: np.ndarray,
    t_start: float = T_START_S,
    pad: int = PAD,
    f_min: float = F_MIN_HZ,
    f_max: float = F_MAX_HZ,
    min_separation: float = MIN_SEPARATION_HZ,
) -> SpectralPeaks:
    """The two dominant peaks of the motor-torque spectrum (see the module docstring).

    Raises
    ------
    EstimationError
        When the record after ``t_start`` is shorter than 2 periods of ``f_min`` or 256
        samples, when the torque is flat, or when fewer than two peaks exist in the band.
    """
    t = np.asarray(time, dtype=float)
    y = np.asarray(tau_m, dtype=float)
    if t.size != y.size or t.size < 2:
        raise EstimationError("tau_m and time must be arrays of the same length (>= 2)")
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        raise EstimationError("time must increase")
    sel = t >= t_start
    n = int(sel.sum())
    need_s = 2.0 / f_min  # two periods of the lowest frequency of the band
    if n < 256 or n * dt < need_s:
        raise EstimationError(
            f"tau_m after t_start = {t_start:g} s covers {n * dt:.1f} s ({n} samples); the "
            f"spectral features need at least {need_s:.0f} s and 256 samples"
        )
    x = y[sel]
    if not np.all(np.isfinite(x)):
        raise EstimationError("tau_m holds non-finite values")
    scale = max(1.0, float(np.max(np.abs(x))))
    if float(np.std(x)) <= 1e-9 * scale:
        raise EstimationError("tau_m is flat after t_start: no spectrum to learn from")
    freq, amp = amplitude_spectrum(x, 1.0 / dt, pad=pad)
    band = np.flatnonzero((freq >= f_min) & (freq <= f_max))
    k = band[(band > 0) & (band < amp.size - 1)]
    is_peak = (amp[k] >= amp[k - 1]) & (amp[k] > amp[k + 1])
    cand = k[is_peak]
    if cand.size == 0:
        raise EstimationError("no spectral peak in the band")
    cand = cand[np.argsort(amp[cand])[::-1]]
    chosen: list[tuple[float, float]] = []
    for c in cand:
        f_c, a_c = _refine(freq, amp, int(c))
        if all(abs(f_c - f) >= min_separation for f, _ in chosen):
            chosen.append((f_c, a_c))
        if len(chosen) == 2:
            break
    if len(chosen) < 2:
        raise EstimationError("fewer than two separated spectral peaks in the band")
    (f1, a1), (f2, a2) = chosen
    return SpectralPeaks(gain_1=a1, freq_1=f1, gain_2=a2, freq_2=f2)


__all__ = ["F_MAX_HZ", "F_MIN_HZ", "MIN_SEPARATION_HZ", "PAD", "SpectralPeaks", "T_START_S",
           "amplitude_spectrum", "dominant_peaks"]
