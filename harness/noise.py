"""Measurement noise (docs/design.md section 4).

Gaussian white noise is added to each measured channel of a record. The level is a
signal-to-noise ratio in dB with the signal power *measured* over the record: for a channel x
of N samples,

    P_x = mean(x**2),   sigma = sqrt(P_x / 10**(snr_db / 10)),   x_noisy = x + sigma * z,

with z standard normal (the convention of MATLAB's ``awgn(x, snr_db, 'measured')``). The level
is set per channel; the paper's "SNR 10" is 10 dB on every measured channel. Noise goes into
what the estimators see, not into what the PI controller sees (the plant runs noise-free).

Band-limited (coloured) noise, for studies of what the estimators do when the noise is not
white (a sensor's bandwidth, data filtered before it is logged): ``bandwidth`` [Hz] passes the
same white draw through a zero-phase 4th-order Butterworth low-pass at that cut-off
(:func:`harness.filters.lowpass`) and scales it to the same sigma (so the SNR is the same;
only the spectrum differs). The draw is longer than the record by :func:`band_margin`
samples at each end, filtered, and cut to the record:
a zero-phase filter's output near the ends of what it filters is not stationary (it is pinned
to the end samples, about 3 sigma at 5 Hz and 100 Hz), and a record starts at rest.

Seeds: the noise of channel c with seed s is drawn from ``numpy.random.default_rng`` seeded
with ``SeedSequence([s, key(c)])``, where key(c) is a fixed hash of the channel's name. The noise
of a channel therefore depends only on (seed, channel name, number of samples): not on the order
of the channels, nor on which other channels get noise. The co-simulation master draws its
noise the same way (:mod:`harness.cosim`), so offline and online noise agree sample for sample.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from .filters import lowpass
from .record import MEASURED_CHANNELS, Record

SnrSpec = float | Mapping[str, float]


def channel_key(channel: str) -> int:
    """A fixed 64-bit integer for a channel name (stable across processes and Python versions)."""
    return int.from_bytes(hashlib.sha256(channel.encode("utf-8")).digest()[:8], "little")


def channel_rng(seed: int, channel: str) -> np.random.Generator:
    """The random generator of one channel for one seed (independent of the other channels)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"noise seed must be a non-negative integer, got {seed!r}")
    return np.random.default_rng(np.random.SeedSequence([int(seed), channel_key(channel)]))


def signal_power(x: np.ndarray) -> float:
    """Measured power of a signal: mean(x**2) [unit**2]."""
    x = np.asarray(x, dtype=float)
    return float(np.mean(x * x))


def noise_sigma(x: np.ndarray | float, snr_db: float) -> float:
    """Noise standard deviation [unit of x] for ``snr_db`` relative to the measured power of x.

    ``x`` is the signal (its power is measured) or, as a float, a power already measured.
    """
    power = float(x) if np.ndim(x) == 0 else signal_power(np.asarray(x))
    return math.sqrt(power / 10.0 ** (snr_db / 10.0))


def empirical_snr_db(clean: np.ndarray, noisy: np.ndarray) -> float:
    """SNR [dB] of a noisy signal against its clean version: 10*log10(P_clean / P_noise)."""
    clean = np.asarray(clean, dtype=float)
    n = np.asarray(noisy, dtype=float) - clean
    return 10.0 * math.log10(signal_power(clean) / signal_power(n))


def white_noise(seed: int, channel: str, n: int, sigma: float) -> np.ndarray:
    """``n`` samples of N(0, sigma**2) noise for one channel and seed."""
    return sigma * channel_rng(seed, channel).standard_normal(n)


def band_limited(z: np.ndarray, bandwidth: float, sample_rate: float) -> np.ndarray:
    """``z`` through a zero-phase 4th-order Butterworth low-pass at ``bandwidth`` [Hz], scaled
    back to the standard deviation ``z`` had.

    The first and last :func:`band_margin` samples of the result are not stationary (the
    filter's ends); :func:`band_limited_noise` draws them beyond the record and drops them.
    """
    y = lowpass(z, bandwidth, sample_rate, what="noise bandwidth")
    return y * (float(np.std(z)) / float(np.std(y)))


def band_margin(bandwidth: float, sample_rate: float) -> int:
    """Samples at each end of :func:`band_limited` output that are not yet stationary.

    The filter's slowest pole pair (damping 0.38) decays as exp(-0.38 * 2*pi*bandwidth * t), so
    after 10/bandwidth [s] its memory of the end is below exp(-23).
    """
    return int(math.ceil(10.0 * sample_rate / bandwidth))


def band_limited_noise(seed: int, channel: str, n: int, sigma: float, bandwidth: float,
                       sample_rate: float) -> np.ndarray:
    """``n`` samples of stationary band-limited noise of standard deviation about ``sigma``
    for one channel and seed: a white draw :func:`band_margin` samples longer at each end,
    through :func:`band_limited`, cut to the middle ``n``."""
    m = band_margin(bandwidth, sample_rate)
    return band_limited(white_noise(seed, channel, n + 2 * m, sigma), bandwidth,
                        sample_rate)[m:m + n]


def resolve_snr(
    snr_db: SnrSpec, channels: Sequence[str] | None, available: Sequence[str]
) -> dict[str, float]:
    """The SNR [dB] per channel asked for.

    ``snr_db`` is one level for all ``channels`` or a mapping channel -> dB. ``channels`` None
    means: the mapping's channels, or (for one level) every channel in ``available``.
    """
    if isinstance(snr_db, Mapping):
        levels = {str(k): float(v) for k, v in snr_db.items()}
        chosen = list(channels) if channels is not None else list(levels)
        missing = [c for c in chosen if c not in levels]
        if missing:
            raise ValueError(f"no SNR given for channel(s) {missing}; snr_db has {sorted(levels)}")
        out = {c: levels[c] for c in chosen}
    else:
        chosen = list(channels) if channels is not None else list(available)
        out = {c: float(snr_db) for c in chosen}
    for c, level in out.items():
        if c not in MEASURED_CHANNELS:
            raise ValueError(f"'{c}' is not a measured channel; choose from {MEASURED_CHANNELS}")
        if c not in available:
            raise ValueError(f"the record has no channel '{c}' to add noise to")
        if math.isnan(level):
            raise ValueError(f"SNR of '{c}' is NaN")
    return out


def add_noise(
    record: Record,
    snr_db: SnrSpec = 10.0,
    seed: int = 0,
    channels: Sequence[str] | None = None,
    bandwidth: float | None = None,
) -> Record:
    """A copy of ``record`` with white Gaussian noise at ``snr_db`` on its measured channels.

    Parameters
    ----------
    record : Record
        A noise-free record (adding noise twice is refused: add it to the clean record).
    snr_db : float or mapping
        Signal-to-noise ratio [dB], one for all channels or per channel, e.g.
        ``{"tau_m": 10, "omega_td": 10, "tau_surface": 20}``; ``inf`` leaves a channel clean.
        The signal power is the mean square of that channel over the whole record.
    seed : int
        Non-negative noise seed; the same seed gives the same noise, channel by channel.
    channels : sequence of str, optional
        Which channels get noise: by default those named in a ``snr_db`` mapping, else every
        measured channel the record has (tau_m, omega_td and tau_surface when present).
    bandwidth : float, optional
        Band-limited noise: the white draw low-passed at this cut-off [Hz] and scaled to the
        same sigma (module docstring); None (default) is white noise.

    Returns
    -------
    Record
        The noisy record; ``record.noise`` holds ``snr_db`` and ``sigma`` per channel (sigma
        in the channel's SI unit), the seed and the convention.
    """
    if record.noise is not None:
        raise ValueError("this record already carries noise; add noise to the clean record")
    levels = resolve_snr(snr_db, channels, record.channels)
    changes: dict[str, Any] = {}
    sigmas: dict[str, float] = {}
    for c, level in levels.items():
        x = record.channel(c)
        if math.isinf(level) and level > 0:
            sigmas[c] = 0.0
            continue
        sigma = noise_sigma(x, level)
        sigmas[c] = sigma
        if bandwidth is None:
            z = white_noise(seed, c, x.shape[0], sigma)
        else:
            z = band_limited_noise(seed, c, x.shape[0], sigma, float(bandwidth),
                                   float(record.sample_rate))
        changes[c] = x + z
    changes["noise"] = {
        "model": "white Gaussian" if bandwidth is None else
                 f"Gaussian, band-limited to {float(bandwidth):g} Hz (4th-order Butterworth, "
                 "zero phase)",
        "convention": "measured",
        "snr_db": levels,
        "sigma": sigmas,
        "seed": int(seed),
    }
    if bandwidth is not None:
        changes["noise"]["bandwidth"] = float(bandwidth)
    return dataclasses.replace(record, **changes)


@dataclass(frozen=True)
class NoiseSpec:
    """Noise settings without the seed (a campaign pairs them with each run's seed).

    ``snr_db`` [dB] is one level or a per-channel mapping; ``channels`` as in :func:`add_noise`.
    """

    snr_db: float | dict[str, float] = 10.0
    channels: tuple[str, ...] | None = None

    def apply(self, record: Record, seed: int) -> Record:
        """``add_noise(record, self.snr_db, seed, self.channels)``."""
        return add_noise(record, self.snr_db, seed, self.channels)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"snr_db": self.snr_db}
        if self.channels is not None:
            out["channels"] = list(self.channels)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "NoiseSpec":
        unknown = set(data) - {"snr_db", "channels"}
        if unknown:
            raise ValueError(f"noise: unknown key(s) {sorted(unknown)}; expected snr_db, channels")
        snr = data.get("snr_db", 10.0)
        snr = {str(k): float(v) for k, v in snr.items()} if isinstance(snr, Mapping) else float(snr)
        ch = data.get("channels")
        return cls(snr_db=snr, channels=tuple(ch) if ch is not None else None)
