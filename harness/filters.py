"""The zero-phase Butterworth low-pass, one implementation for the noise model and the estimators.

:func:`lowpass` runs a Butterworth low-pass of order ``order`` (4 by default) forward and
backward (``scipy.signal.sosfiltfilt``), so its phase is zero and its power gain is the
filter's squared: :func:`lowpass_power_gain`, 1/(1 + (tan(pi f/fs)/tan(pi fc/fs))^(2n)) squared
(the bilinear transform's Butterworth). Its users: band-limited measurement noise
(:mod:`harness.noise`), the RDF's signal conditioning (``estimators.rdf.signals``), the slow
band of the hybrid's replay residual and of the torque-balance noise check, and the noise
model that describes band-limited noise (``estimators.noise_level``).

The ends: by default ``sosfiltfilt``'s own odd extension of the signal (a short one, a few
samples); with ``even_pad_periods`` an even (mirror) extension over that many periods of the
cut-off, so that a record that starts from rest does not ring at its start (the RDF's choice).
Units: Hz for ``cutoff`` and ``fs``.
"""

from __future__ import annotations

import math

import numpy as np

#: The order of the Butterworth low-pass run forward and backward (8th-order roll-off).
FILTER_ORDER = 4


def lowpass(x: np.ndarray, cutoff: float | None, fs: float, order: int = FILTER_ORDER, *,
            even_pad_periods: float | None = None, what: str = "cut-off") -> np.ndarray:
    """``x`` through a zero-phase Butterworth low-pass at ``cutoff`` [Hz] (module docstring).

    Parameters
    ----------
    x : array
        The signal, sampled at ``fs`` [Hz].
    cutoff : float or None
        The cut-off [Hz], in (0, fs/2); None returns a copy of ``x`` (no filter).
    fs : float
        Sample rate [Hz].
    order : int
        The Butterworth order of one pass.
    even_pad_periods : float, optional
        Extend ``x`` evenly over this many periods of the cut-off (at most its length less one
        sample) before filtering; None keeps ``sosfiltfilt``'s default odd extension.
    what : str
        What the cut-off is, for the error message (e.g. "noise bandwidth").

    Raises
    ------
    ValueError
        When ``cutoff`` is not in (0, fs/2), naming ``what`` and the limit.
    """
    from scipy.signal import butter, sosfiltfilt

    x = np.asarray(x, dtype=float)
    if cutoff is None:
        return x.copy()
    if not 0.0 < cutoff < fs / 2:
        raise ValueError(f"{what} {cutoff} Hz must be in (0, {fs / 2:g}) Hz (half the sample "
                         "rate)")
    sos = butter(order, cutoff, fs=fs, output="sos")
    if even_pad_periods is None:
        return sosfiltfilt(sos, x)
    padlen = min(x.size - 1, int(math.ceil(even_pad_periods * fs / cutoff)))
    return sosfiltfilt(sos, x, padtype="even", padlen=padlen)


def lowpass_power_gain(freqs: np.ndarray, cutoff: float | None, fs: float,
                       order: int = FILTER_ORDER) -> np.ndarray:
    """|G(f)|^2 of :func:`lowpass` at ``freqs`` [Hz] (either sign; 1 everywhere for None).

    The digital Butterworth (bilinear transform) has |H|^2 = 1/(1 + (tan(pi f/fs)/tan(pi
    fc/fs))^(2 order)); forward-backward filtering squares it. Frequencies are capped just
    below Nyquist, where the tangent diverges.
    """
    f = np.abs(np.asarray(freqs, dtype=float))
    if cutoff is None:
        return np.ones_like(f)
    ratio = np.tan(np.pi * np.minimum(f, fs / 2 * (1 - 1e-12)) / fs) / np.tan(np.pi * cutoff / fs)
    return (1.0 / (1.0 + ratio ** (2 * order))) ** 2


__all__ = ["FILTER_ORDER", "lowpass", "lowpass_power_gain"]
