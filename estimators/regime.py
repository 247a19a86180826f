"""Does the record show stick-slip? What mu_s needs, for the observer and the ML estimator.

mu_s acts only where the string sticks (or is in the stick band). In steady rotation the
surface signals carry no trace of it after the start-up: the adaptive observer's law (12)
then leaves mu_s near its initial guess, and the ML network, which reads the motor torque's
spectrum after the start-up, returns whatever its regression gives for a flat spectrum
(measured: 0.01 to 0.7). So both return mu_s only when the part of the record they use shows
an oscillation of the motor torque: the largest spectral peak in 0.05-5 Hz (the amplitude
spectrum of :func:`estimators.spectrum.amplitude_spectrum`: a sinusoid of amplitude A
shows A) must be at least ``STEADY_RATIO`` of the mean motor torque.

Why 5%: stick-slip modulates the motor torque by the difference between the static and the
kinetic torque of the string, at least several percent of the mean torque. Measured (Well B,
60 rpm, 120 s, 10 dB; 80 draws of mu_s 0.25-0.5, mu_k/mu_s 0.5-0.85, 1800-2900 m): every
stick-slip record had a peak of 16-48% of the mean; the two steady ones 2%; one whose bit
turned steadily while part of the string stuck 4%. White noise at 10 dB adds a floor of
about 0.7% of the mean.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spectrum import F_MAX_HZ, F_MIN_HZ, PAD, amplitude_spectrum

#: Below this ratio of the motor torque's largest oscillation to its mean the string is taken
#: to rotate steadily [-].
STEADY_RATIO = 0.05


@dataclass(frozen=True)
class TorqueOscillation:
    """The motor torque's largest oscillation over part of a record.

    Attributes
    ----------
    amplitude : float
        Amplitude of the largest spectral peak in the band [N*m].
    frequency : float
        Its frequency [Hz].
    mean : float
        Mean motor torque over the part [N*m].
    t_from : float
        Start of the part [s].
    """

    amplitude: float
    frequency: float
    mean: float
    t_from: float

    @property
    def ratio(self) -> float:
        """amplitude / |mean| [-]."""
        return self.amplitude / abs(self.mean) if self.mean else float("inf")

    @property
    def steady(self) -> bool:
        return self.ratio < STEADY_RATIO

    def reason(self) -> str:
        """Why mu_s is not identified, for a steady record."""
        return (f"the string rotates steadily after t = {self.t_from:.0f} s (the motor torque's "
                f"largest oscillation is {100 * self.ratio:.1f}% of its mean, below "
                f"{100 * STEADY_RATIO:.0f}%): mu_s acts only where the string sticks, so this "
                "record does not identify it; a record with stick-slip (a lower set-point, or "
                "its start-up from rest on clean data) does")


def torque_oscillation(time: np.ndarray, tau_m: np.ndarray, t_from: float) -> TorqueOscillation:
    """The largest oscillation of ``tau_m`` [N*m] over ``time >= t_from`` [s]."""
    t = np.asarray(time, dtype=float)
    x = np.asarray(tau_m, dtype=float)[t >= t_from]
    fs = 1.0 / float(np.median(np.diff(t)))
    mean = float(np.mean(x))
    freq, amp = amplitude_spectrum(x, fs, pad=PAD)
    band = (freq >= F_MIN_HZ) & (freq <= F_MAX_HZ)
    if not np.any(band):
        return TorqueOscillation(0.0, float("nan"), mean, t_from)
    k = int(np.flatnonzero(band)[np.argmax(amp[band])])
    return TorqueOscillation(float(amp[k]), float(freq[k]), mean, t_from)
