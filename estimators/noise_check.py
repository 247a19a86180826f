"""Is a record's noise what its channels' noise estimates say? The top drive's torque balance.

Each channel's noise estimate (:mod:`estimators.noise_level`) comes from that channel alone, and
noise band-limited below about 3 Hz (``RESOLVED_BANDWIDTH``: a sensor's bandwidth, or data
low-passed before it was logged) looks to it like the string's own dynamics: its sigma is then
the lag-1 figure, a few percent of the truth, and an estimator that trusts it returns a number
with an interval far too narrow (the RDF on case 1 at 10 dB with the noise band-limited to 1 Hz:
-23% with an interval that misses; docs/rdf.md, "Limits").

Three channels together see it. The top drive's inertia links them, J_TD*omega_td' = tau_m -
tau_surface, so the residual

    r = tau_m - tau_surface - J_TD*omega_td' - c

holds only their noise and the model's discretisation error (the offset c, the mean, so that a
zero drift between the two torque sensors does not count as noise). J_TD is the record's: it
cannot be fitted here, the speed's noise would take it (errors in the regressor: at 10 dB the
fit returns a few percent of it). Below ``GATE_HZ`` the channels' noise models predict
r's power: each torque's sigma^2 times its noise's share of that band, and the speed's through
the derivative. Their ratio, measured over predicted (or over ``RESOLUTION`` times the slow
motor torque's standard deviation, squared, when that is larger: how well sampled channels
can balance at all; noise-free case 1 keeps 0.4% of it under PI, 9% under the switching
control mode, whose controller moves tau_m within a sample), is near 1 when the noise
estimates are right. Measured on Well B cases 1 and 2 and the example well, 120 s, 3 seeds
each (``benchmarks/coloured_noise.py --balance``): 0.92-1.08 at 10 dB with white noise and
with noise band-limited to 5 or 3 Hz (which the estimates resolve), 0.27-1.08 at 30 dB white
(the floor dominates), 340-2000 at 10 dB with noise band-limited to 2 or 1 Hz (which they do
not) and 8-47 at 30 dB and 1 Hz, with J_TD as told or 20% off either way; a clean record
stays under the floor (at most 0.06). ``RATIO_LIMIT`` lies between the two. Where a channel's
own dynamics read as noise to its estimate (tau_m under softTorque, whose feedback puts the
string's high frequencies into it), the prediction is large and the check sees nothing: it
can miss, it does not refuse falsely.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from harness.filters import lowpass
from harness.record import Record

from .base import EstimationError
from .noise_level import RESOLVED_BANDWIDTH, NoiseLevel, band_shape, band_share, noise_level

#: The slow band [Hz] in which the balance is compared with the noise.
GATE_HZ = 1.0
#: A clean record's balance may keep this share of the slow motor torque's std [-].
RESOLUTION = 0.1
#: Above this ratio the noise estimates do not explain the balance.
RATIO_LIMIT = 3.0
#: Seconds dropped at each end (the zero-phase filter's edges).
EDGE_S = 2.0
#: The check reads at most the first this many seconds: the noise is a property of the
#: sensors, and 120 s give the ratio to +-10% (a 600 s record's check costs 5 times as much,
#: 5% of an observer estimate, for nothing the limit needs).
MAX_S = 120.0


@dataclass(frozen=True)
class BalanceCheck:
    """The torque balance of one record against its noise model.

    Attributes
    ----------
    ratio : float
        Measured slow power of the balance over what explains it (module docstring) [-].
    measured, predicted, floor : float
        The balance's mean square below ``GATE_HZ``, what the noise models predict there, and
        the clean-record floor [N^2*m^2].
    """

    ratio: float
    measured: float
    predicted: float
    floor: float

    @property
    def consistent(self) -> bool:
        return self.ratio <= RATIO_LIMIT


def torque_balance(tau_m: np.ndarray, tau_surface: np.ndarray, omega_td: np.ndarray,
                   J_TD: float, fs: float,
                   levels: Mapping[str, NoiseLevel] | None = None) -> BalanceCheck | None:
    """The balance check of a record's three channels over their first ``MAX_S`` seconds
    (module docstring); None when the record
    is too short for it (under ``4 * EDGE_S`` + 10 s), sampled below ``4 * GATE_HZ`` (its band
    would reach the Nyquist frequency) or a channel has a non-finite sample (the estimator that
    reads it says so).

    Parameters
    ----------
    tau_m, tau_surface : array
        Motor and surface torque [N*m].
    omega_td : array
        Top-drive speed [rad/s].
    J_TD : float
        Top-drive inertia [kg*m^2].
    fs : float
        Sample rate [Hz].
    levels : mapping, optional
        The channels' noise estimates by name; estimated here when absent.
    """
    m = int(round(MAX_S * fs)) + 1
    channels = {"tau_m": np.asarray(tau_m, float)[:m],
                "tau_surface": np.asarray(tau_surface, float)[:m],
                "omega_td": np.asarray(omega_td, float)[:m]}
    if not all(np.isfinite(x).all() for x in channels.values()):
        return None
    n = channels["tau_m"].size
    edge = int(round(EDGE_S * fs))
    if n < 4 * edge + int(10.0 * fs) or fs < 4.0 * GATE_HZ:
        return None
    lv = {c: (levels or {}).get(c) or noise_level(x, fs) for c, x in channels.items()}

    def slow(x: np.ndarray) -> np.ndarray:
        return lowpass(x, GATE_HZ, fs)[edge:-edge]

    residual = slow(channels["tau_m"] - channels["tau_surface"]
                    - J_TD * np.gradient(channels["omega_td"], 1.0 / fs))
    residual = residual - float(np.mean(residual))

    def gate(f: np.ndarray) -> np.ndarray:
        return band_shape(f, GATE_HZ, fs)

    def gate_derivative(f: np.ndarray) -> np.ndarray:
        return gate(f) * (fs * np.sin(2 * np.pi * f / fs)) ** 2  # np.gradient's power gain

    predicted = (lv["tau_m"].sigma ** 2 * band_share(lv["tau_m"].bandwidth, gate, fs)
                 + lv["tau_surface"].sigma ** 2 * band_share(lv["tau_surface"].bandwidth, gate,
                                                             fs)
                 + J_TD ** 2 * lv["omega_td"].sigma ** 2
                 * band_share(lv["omega_td"].bandwidth, gate_derivative, fs))
    floor = (RESOLUTION * float(np.std(slow(channels["tau_m"])))) ** 2
    measured = float(np.mean(residual ** 2))
    return BalanceCheck(measured / max(predicted, floor, 1e-300), measured, predicted, floor)


def check_noise_model(record: Record, method: str,
                      levels: Mapping[str, NoiseLevel] | None = None) -> BalanceCheck | None:
    """Refuse a record whose channels' noise estimates do not explain its torque balance.

    Parameters
    ----------
    record : Record
        Needs tau_m, tau_surface, omega_td and the parameter J_TD for the check; without any
        of them (or too short, or with a non-finite sample) the check does not run.
    method : str
        Who asks, for the message (e.g. "the RDF").
    levels : mapping, optional
        Noise estimates the caller already has, by channel.

    Returns
    -------
    BalanceCheck or None
        The check, or None when it did not run.

    Raises
    ------
    EstimationError
        When the ratio exceeds ``RATIO_LIMIT``, naming the likely causes.
    """
    if record.tau_surface is None:
        return None
    try:
        J_TD = float(record.parameter("J_TD"))
    except KeyError:
        return None
    check = torque_balance(record.tau_m, record.tau_surface, record.omega_td, J_TD,
                           float(record.sample_rate), levels)
    if check is not None and not check.consistent:
        raise EstimationError(
            f"the noise the channels show does not explain the top drive's torque balance, so "
            f"{method} cannot use the record: tau_m - tau_surface - J_TD*d(omega_td)/dt keeps "
            f"{check.ratio:.3g} times the power below {GATE_HZ:g} Hz that their noise estimates "
            f"and the model's resolution explain (at most {RATIO_LIMIT:g}). Either the noise is "
            f"band-limited below about {RESOLVED_BANDWIDTH:.1g} Hz (a sensor's bandwidth or "
            "data filtered before logging), which second differences cannot see, so filters, "
            "weights and intervals made for the noise they show would be wrong; or the balance "
            "does not hold for this record (measured to pass: the torques on scales 10% apart, "
            "J_TD 20% off, the torques 200 ms behind the speed, 5 Hz logging). Check the "
            "sensors' bandwidth and calibration (docs/rdf.md, \"Noise the second differences "
            "cannot see\")")
    return check
