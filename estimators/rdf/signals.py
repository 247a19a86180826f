"""Signal conditioning for the RDF estimator: zero-phase filters, the noise level of the data,
the surface torque from the motor torque, and how measurement noise reaches omega_hat.

Everything here is linear and time-invariant, as is the sideways march in kinematic mode, so
the noise that reaches omega_hat(t, L) can be predicted exactly from the march's impulse
response (:class:`NoisePropagation`). Units: s, Hz, rad/s, N*m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness import filters

from ..noise_level import NoiseLevel, white_noise_sigma
from .march import MarchGrid, march

__all__ = ["FILTER_ORDER", "ImpulseResponse", "NoisePropagation", "lowpass",
           "surface_torque_from_motor", "white_noise_sigma"]

#: A channel's noise: its level (white or band-limited), or a white-noise sigma.
Noise = NoiseLevel | float

#: Order of the Butterworth low-pass applied forward and backward (zero phase, 8th-order roll-off).
FILTER_ORDER = filters.FILTER_ORDER
#: The record is extended evenly over this many periods of the cut-off before filtering.
PAD_PERIODS = 3.0


def lowpass(x: np.ndarray, cutoff: float | None, fs: float, order: int = FILTER_ORDER) -> np.ndarray:
    """Zero-phase Butterworth low-pass (:func:`harness.filters.lowpass`) at ``cutoff`` [Hz];
    None = no filter.

    The record is padded by reflection over ``PAD_PERIODS`` periods of the cut-off (several
    time constants of the filter) so that its ends (a start from rest, the last samples) do
    not ring.
    """
    return filters.lowpass(x, cutoff, fs, order, even_pad_periods=PAD_PERIODS)


def surface_torque_from_motor(tau_m: np.ndarray, omega_td: np.ndarray, J_TD: float, fs: float,
                              cutoff: float | None) -> np.ndarray:
    """tau(t, 0) = tau_m - J_TD * d(omega_td)/dt with the speed low-passed at ``cutoff`` [Hz]
    before the (central-difference) derivative; None differentiates the raw samples.

    Parameters
    ----------
    tau_m : ndarray
        Motor torque [N*m].
    omega_td : ndarray
        Top-drive speed [rad/s].
    J_TD : float
        Top-drive inertia [kg*m^2].
    fs : float
        Sample rate [Hz].
    """
    w = lowpass(omega_td, cutoff, fs)
    return np.asarray(tau_m, dtype=float) - J_TD * np.gradient(w, 1.0 / fs)


@dataclass(frozen=True)
class ImpulseResponse:
    """Impulse responses of omega_hat(t, L) (mu_k = 0) to the surface torque and speed.

    Attributes
    ----------
    h_tau : ndarray
        Response to a unit impulse in tau(t, 0) [rad/s per N*m].
    h_omega : ndarray
        Response to a unit impulse in omega(t, 0) [-].
    """

    h_tau: np.ndarray
    h_omega: np.ndarray

    @classmethod
    def of(cls, grid: MarchGrid, k_t: float) -> "ImpulseResponse":
        """Compute both responses by marching a unit impulse."""
        n = 4 * grid.loss + 1
        delta = np.zeros(n)
        delta[n // 2] = 1.0
        zeros = np.zeros(n)
        return cls(h_tau=march(grid, delta, zeros, k_t).omega_bit,
                   h_omega=march(grid, zeros, delta, k_t).omega_bit)


@dataclass(frozen=True)
class NoisePropagation:
    """Power spectra of the impulse responses, for fast noise predictions.

    Attributes
    ----------
    freqs : ndarray
        FFT frequencies [Hz].
    p_tau, p_omega : ndarray
        |H_tau(f)|^2 and |H_omega(f)|^2.
    fs : float
        Sample rate [Hz].
    """

    freqs: np.ndarray
    p_tau: np.ndarray
    p_omega: np.ndarray
    fs: float

    @classmethod
    def of(cls, grid: MarchGrid, k_t: float, n_fft: int = 1 << 15) -> "NoisePropagation":
        resp = ImpulseResponse.of(grid, k_t)
        n_fft = max(n_fft, 2 * resp.h_tau.size)
        fs = 1.0 / grid.dt
        return cls(freqs=np.fft.fftfreq(n_fft, d=grid.dt),
                   p_tau=np.abs(np.fft.fft(resp.h_tau, n_fft)) ** 2,
                   p_omega=np.abs(np.fft.fft(resp.h_omega, n_fft)) ** 2, fs=fs)

    def _power(self, noise: Noise) -> np.ndarray | float:
        """The noise's power spectrum on this grid (a scalar sigma^2 for white noise)."""
        if isinstance(noise, NoiseLevel):
            return noise.sigma**2 if noise.white else noise.spectrum(self.freqs, self.fs)
        return float(noise) ** 2

    def bit_speed_noise(self, sigma_tau: Noise, sigma_omega: Noise, cutoff: float | None) -> float:
        """Standard deviation [rad/s] of omega_hat(t, L) caused by noise on tau(t, 0) [N*m]
        and omega(t, 0) [rad/s] (white of that sigma, or a :class:`NoiseLevel`, white or
        band-limited), after :func:`lowpass` at ``cutoff`` [Hz] (Parseval: the mean over
        frequency of the noise's power spectrum times |H G|^2)."""
        g2 = filters.lowpass_power_gain(self.freqs, cutoff, self.fs)  # |G|^2 of lowpass
        var = np.mean((self._power(sigma_tau) * self.p_tau + self._power(sigma_omega)
                       * self.p_omega) * g2)
        return float(math.sqrt(var))

    def cutoff_for(self, sigma_tau: Noise, sigma_omega: Noise, target: float,
                   f_min: float) -> float | None:
        """The highest cut-off [Hz] (None: no filter at all) at which the bit-speed noise is at
        most ``target`` [rad/s]; ``f_min`` when even that does not reach it.

        The noise falls monotonically with the cut-off, so bisection on log(f) between f_min and
        0.45*fs finds it (to 1%).
        """
        if self.bit_speed_noise(sigma_tau, sigma_omega, None) <= target:
            return None
        lo, hi = math.log(f_min), math.log(0.45 * self.fs)
        if self.bit_speed_noise(sigma_tau, sigma_omega, f_min) > target:
            return f_min
        if self.bit_speed_noise(sigma_tau, sigma_omega, math.exp(hi)) <= target:
            return math.exp(hi)
        while hi - lo > 0.01:
            mid = 0.5 * (lo + hi)
            if self.bit_speed_noise(sigma_tau, sigma_omega, math.exp(mid)) <= target:
                lo = mid
            else:
                hi = mid
        return math.exp(lo)
