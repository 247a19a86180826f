"""How much measurement noise a channel carries, white or band-limited, from the data alone.

The estimators need the noise level of their input channels: the RDF to choose its filters
and the noise its intervals carry, the observer's start-up stage to judge a record's SNR.

**Second differences at several lags.** For a lag of k samples, d_k[n] = x[n+k] - 2x[n] +
x[n-k]; white noise of standard deviation sigma gives d_k of variance 6*sigma^2 at *every* k,
and s_k = median|d_k| / (0.6745*sqrt(6)) estimates sigma (the median ignores the few samples
where the physics itself jumps: wave fronts, stick-slip transitions). Lag 1 is the classic
white-noise estimate. Noise that is band-limited (a sensor's or an anti-alias filter's
bandwidth, data already filtered) is smooth from one sample to the next: s_1 reads far less
than its sigma (a 5 Hz band-limited noise at 100 Hz: s_1 = 0.02 sigma), but once the lag
exceeds the noise's correlation time s_k reaches sigma and stays there. The signal's own
part of s_k grows with the lag instead (like k^2 where it is smooth). So:

- white: ``max_k s_k <= COLOURED_RATIO * s_1`` over lags up to ``MAX_LAG`` s: sigma = s_1;
- band-limited: s_k rises above ``COLOURED_RATIO * s_1`` and then stays flat (within
  ``PLATEAU_RISE``) over a factor ``PLATEAU_SPAN`` of lags: a noise floor that the signal
  does not explain. sigma and the bandwidth f_b are fitted to s_k over the lags up to the end
  of the plateau, for noise modelled as white noise through a zero-phase 4th-order
  Butterworth low-pass at f_b (power spectrum :func:`band_shape`);
- otherwise s_k rises without a plateau: what it sees is the signal's own high-frequency
  content (a noise-free record looks like this), or noise band-limited below what the lags
  resolve; sigma = s_1 and ``resolved`` is False.

Measured on case 1 (120 s, 100 Hz; ``tests/test_noise_level.py``): white noise at 10-30 dB
is found white to 1%; 5 Hz band-limited noise at 10 and 20 dB is found band-limited with
sigma within 20% and f_b within a factor 1.5; the noise-free torque and speed have no
plateau (sigma = s_1, as before).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from harness.filters import FILTER_ORDER, lowpass_power_gain

#: Lags of the second differences [samples] (the ones up to MAX_LAG seconds are used).
LAGS = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64)
#: Longest lag [s]: beyond it the stick-slip signal's own curvature dominates s_k.
MAX_LAG = 0.65
#: s_k above this many times s_1 means the noise (or the signal) is not white.
COLOURED_RATIO = 2.0
#: A plateau: s_k rises by at most this factor over PLATEAU_SPAN of lags.
PLATEAU_RISE = 1.6
PLATEAU_SPAN = 4.0
#: Band-limited noise below about this bandwidth [Hz] has no plateau within MAX_LAG: the lags
#: do not resolve it (its correlation time times PLATEAU_SPAN exceeds them).
RESOLVED_BANDWIDTH = PLATEAU_SPAN / (2.0 * MAX_LAG)
#: Order of the band-limited noise model: the zero-phase Butterworth low-pass of
#: harness.noise's band-limited noise.
BAND_ORDER = FILTER_ORDER
_MEDIAN_TO_SIGMA = 0.6744897501960817 * math.sqrt(6.0)


def lag_sigma(x: np.ndarray, k: int = 1) -> float:
    """s_k = median|x[n+k] - 2x[n] + x[n-k]| / (0.6745*sqrt(6)) (sigma for white noise)."""
    x = np.asarray(x, dtype=float)
    if x.size < 2 * k + 1:
        return 0.0
    d2 = x[2 * k:] - 2.0 * x[k:-k] + x[:-2 * k]
    return float(np.median(np.abs(d2)) / _MEDIAN_TO_SIGMA)


def white_noise_sigma(x: np.ndarray) -> float:
    """Standard deviation of the white noise in ``x``, from its second differences (lag 1).

    The second difference of white noise has variance 6*sigma^2, and the median ignores the
    few samples where the physics itself jumps (wave fronts, stick-slip transitions). A
    noise-free record gives a value far below any noise of interest.
    """
    return lag_sigma(x, 1)


def band_shape(freqs: np.ndarray, bandwidth: float | None, fs: float) -> np.ndarray:
    """Relative power spectrum of the noise model at ``freqs`` [Hz]: 1 for white noise, else
    the power gain of a zero-phase 4th-order Butterworth low-pass at ``bandwidth`` [Hz]
    (:func:`harness.filters.lowpass_power_gain`; the bandwidth capped at 0.499 fs)."""
    cutoff = None if bandwidth is None else min(bandwidth, 0.499 * fs)
    return lowpass_power_gain(freqs, cutoff, fs, BAND_ORDER)


def band_share(bandwidth: float | None, gain: Callable[[np.ndarray], np.ndarray | float],
               fs: float, n: int = 4096) -> float:
    """The share of a noise's power (the model :func:`band_shape` at ``bandwidth``) that a
    power gain ``gain(freqs)`` passes, on ``n`` frequencies up to Nyquist."""
    f = (np.arange(n) + 0.5) * (fs / 2) / n
    shape = band_shape(f, bandwidth, fs)
    return float(np.mean(gain(f) * shape) / np.mean(shape))


def _lag_ratio(k: np.ndarray, bandwidth: float | None, fs: float) -> np.ndarray:
    """Expected s_k / sigma of the noise model (Gaussian noise: the median estimate is
    sqrt(var(d_k)/6))."""
    f = (np.arange(4096) + 0.5) * (fs / 2) / 4096
    shape = band_shape(f, bandwidth, fs)
    gain = 16.0 * np.sin(np.pi * np.outer(k, f) / fs) ** 4
    return np.sqrt((gain @ shape) / (6.0 * shape.sum()))


@dataclass(frozen=True)
class NoiseLevel:
    """The noise of one channel.

    Attributes
    ----------
    sigma : float
        Standard deviation of the noise [unit of the channel].
    bandwidth : float or None
        Cut-off of the band-limited noise model [Hz]; None for white noise.
    resolved : bool
        False when s_k rose with the lag without a plateau (module docstring): sigma is then
        the lag-1 estimate and noise band-limited below what the lags see would be missed.
    lags, lag_sigmas : tuple of float
        The lags [s] and the s_k [unit] they gave.
    """

    sigma: float
    bandwidth: float | None = None
    resolved: bool = True
    lags: tuple[float, ...] = field(default=(), repr=False)
    lag_sigmas: tuple[float, ...] = field(default=(), repr=False)

    @property
    def white(self) -> bool:
        return self.bandwidth is None

    def spectrum(self, freqs: np.ndarray, fs: float) -> np.ndarray:
        """Power spectrum on an FFT grid ``freqs`` [Hz] scaled so that its mean is sigma^2
        (Parseval: the mean over the grid of the spectrum is the variance)."""
        shape = band_shape(freqs, self.bandwidth, fs)
        return self.sigma**2 * shape / float(np.mean(shape))

    def describe(self, unit: str = "") -> str:
        u = f" {unit}" if unit else ""
        if self.white:
            return f"sigma {self.sigma:.3g}{u} (white)"
        return f"sigma {self.sigma:.3g}{u}, band-limited to about {self.bandwidth:.2g} Hz"


def noise_level(x: np.ndarray, fs: float) -> NoiseLevel:
    """The noise of a channel sampled at ``fs`` [Hz] (module docstring)."""
    x = np.asarray(x, dtype=float)
    lags = np.array([k for k in LAGS if k / fs <= MAX_LAG + 1e-12 and 4 * k < x.size] or [1])
    s = np.array([lag_sigma(x, int(k)) for k in lags])
    info = dict(lags=tuple(float(k / fs) for k in lags), lag_sigmas=tuple(float(v) for v in s))
    s1 = float(s[0])
    if not s1 > 0.0 or float(s.max()) <= COLOURED_RATIO * s1:
        return NoiseLevel(s1, None, True, **info)
    for j in range(1, lags.size):
        if s[j] < COLOURED_RATIO * s1:
            continue
        end = np.flatnonzero(lags >= PLATEAU_SPAN * lags[j])
        if end.size == 0:
            break
        stop = int(end[0])
        if float(np.max(s[j:stop + 1])) <= PLATEAU_RISE * float(s[j]):
            return _fit_band(lags[:stop + 1], s[:stop + 1], fs, info)
    return NoiseLevel(s1, None, False, **info)


def _fit_band(k: np.ndarray, s: np.ndarray, fs: float, info: dict) -> NoiseLevel:
    """Least squares of log s_k against log(sigma * ratio_k(f_b)) over a grid of f_b."""
    best = (math.inf, None, 0.0)
    log_s = np.log(s)
    for fb in np.geomspace(0.2, 0.45 * fs, 120):
        r = np.log(_lag_ratio(k, float(fb), fs))
        log_sigma = float(np.mean(log_s - r))
        err = float(np.sum((log_s - r - log_sigma) ** 2))
        if err < best[0]:
            best = (err, float(fb), math.exp(log_sigma))
    _, fb, sigma = best
    return NoiseLevel(sigma, fb, True, **info)


def snr_db(x: np.ndarray, sample_rate: float = 100.0) -> float:
    """Signal-to-noise ratio of a record channel sampled at ``sample_rate`` [Hz] [dB]: mean
    square over the noise variance (white or band-limited, :func:`noise_level`; inf when no
    noise is found)."""
    sigma = noise_level(x, sample_rate).sigma
    power = float(np.mean(np.square(x)))
    if sigma <= 0.0:
        return math.inf
    return 10.0 * math.log10(power / sigma**2)
