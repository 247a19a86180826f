"""A start-up window replayed from rest through DrillString.fmu at trial frictions.

Two ways to drive the replayed top drive (:class:`WindowReplay`):

- ``"controller"``: the rig's own speed controller, the record's ``controlMode`` (``pi``;
  the mitigation modes too) with its ``kp``, ``ki``, ``setpointTimeConstant`` and ``J_TD``;
  the set-point is the window's steady speed (the median top-drive speed over its second
  half), switched on at the instant ``t_on`` the driller started the rotation, which the fit
  finds (the record starts at rest, some time before it). The replay makes its own speed and
  torque: the measurement noise stays in the data. Both channels are compared.
- ``"speed"``: the measured top-drive speed imposed at the top of the string
  (``controlMode = speedInput``), low-passed first (:data:`SPEED_INPUT_HZ`): the motor torque
  the FMU returns holds ``J_TD * d(omega_td)/dt``, and the derivative of a noisy speed would
  swamp the string's torque. The torque alone is compared, from the end of the acceleration
  on (the filtered ramp is not the real one).

What is compared (:meth:`WindowReplay.head_cost`, :meth:`WindowReplay.tail_gap`): the first
stick-slip cycles after the start, the *head* (the breakaway, where mu_s shows), sample by
sample after a zero-phase low-pass at :data:`COMPARE_HZ` (or 0.4 times the sample rate),
each channel in units of its own noise in that band; and, over the rest of the window, the
*tail*, the mean motor torque alone: a stick-slip cycle is a self-sustained oscillation whose
phase the surface does not hold, so after a few cycles only statistics compare.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from harness.filters import lowpass, lowpass_power_gain
from harness.fmu import FmuRunner, StartValue, default_fmu, get_runner
from harness.record import Record

from ..base import EstimationError
from ..noise_level import noise_level

#: Cut-off of the low-pass applied to the measured speed before it is imposed [Hz].
SPEED_INPUT_HZ = 0.25
#: Cut-off of the comparison band [Hz] (at most 0.4 times the sample rate).
COMPARE_HZ = 2.5
#: The head: from the start of the rotation, the acceleration plus this many periods of the
#: string's first torsional mode; below :data:`LOW_RATE_HZ` more of them (a 1 Hz log samples a
#: period a few times: 1.5 periods hold about 10 samples; measured on 24 calibration windows
#: at 1 Hz and 20 dB, mu_s within 10% in 20 of 24 with 5 periods against 17 with 1.5).
HEAD_PERIODS = 1.5
HEAD_PERIODS_LOW_RATE = 5.0
LOW_RATE_HZ = 4.0
#: The controller replay's communication step [s] (the set-point switches on between samples).
CONTROLLER_STEP = 0.01
#: Parameters the controller drive needs.
CONTROLLER_PARAMETERS = ("kp", "ki", "setpointTimeConstant")
#: Record parameters a replay never takes from the record: the unknowns and the drive's own.
_NOT_PASSED = ("mu_s", "mu_k", "controlMode", "omega_sp", "tau_m_in", "omega_td_in", "tau_bit")


@dataclass(frozen=True)
class Channel:
    """A measured channel in the comparison band.

    Attributes
    ----------
    name : str
        ``"tau_m"`` [N*m] or ``"omega_td"`` [rad/s].
    filtered : ndarray
        The channel low-passed at the comparison cut-off.
    sigma : float
        Its noise's standard deviation in that band (the white noise's sigma times the
        square root of the filter's power gain averaged over the band), floored at 0.5% of the
        channel's swing so that a clean record weighs its channels alike.
    """

    name: str
    filtered: np.ndarray
    sigma: float


def _band_sigma(x: np.ndarray, fs: float, cutoff: float) -> float:
    f = np.linspace(0.0, fs / 2, 512)
    share = float(np.mean(lowpass_power_gain(f, cutoff, fs)))
    floor = 0.005 * float(np.ptp(x)) if x.size else 0.0
    return max(noise_level(x, fs).sigma * math.sqrt(share), floor, 1e-12)


@dataclass
class WindowReplay:
    """A window, its drive and what its replays are compared with.

    Attributes
    ----------
    record : Record
        The window (from rest; the well's metadata in its parameters).
    drive : str
        ``"controller"`` or ``"speed"`` (module docstring).
    fmu : path or None
        DrillString.fmu (default: the built one).
    """

    record: Record
    drive: str
    fmu: Any = None
    fs: float = field(init=False)
    cutoff: float = field(init=False)
    set_point: float = field(init=False)
    t_start: float = field(init=False)
    head_end: float = field(init=False)
    channels: dict[str, Channel] = field(init=False)
    t_on: float = field(init=False)
    evaluations: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        rec = self.record
        self.fs = float(rec.sample_rate)
        self.cutoff = min(COMPARE_HZ, 0.4 * self.fs)
        t, w = rec.time - rec.time[0], rec.omega_td
        self.set_point = float(np.median(w[t >= 0.5 * t[-1]]))
        if not self.set_point > 0.0:
            raise EstimationError("the top drive does not rotate in the window's second half "
                                  f"(median omega_td {self.set_point:.3g} rad/s)")
        smooth = lowpass(w, self.cutoff, self.fs)
        # the first motion: the last sample near rest before the speed first reaches half the
        # set-point (noise at rest crosses a low threshold now and then)
        half = np.flatnonzero(smooth >= 0.5 * self.set_point)
        rest = np.flatnonzero(smooth[: half[0] if half.size else 0] <= 0.1 * self.set_point)
        self.t_on = float(t[rest[-1]]) if rest.size else 0.0
        period = 2.0 * math.pi / float(rec.calculated.get("torsionalModeFrequency") or
                                       self._mode_frequency())
        reached = np.flatnonzero(smooth >= 0.9 * self.set_point)
        ramp_end = float(t[reached[0]]) if reached.size else self.t_on
        self.t_start = ramp_end + 1.0 if self.drive == "speed" else 0.0
        periods = HEAD_PERIODS if self.fs >= LOW_RATE_HZ else HEAD_PERIODS_LOW_RATE
        self.head_end = min(ramp_end + periods * period, 0.6 * float(t[-1]))
        names = ("tau_m", "omega_td") if self.drive == "controller" else ("tau_m",)
        self.channels = {c: Channel(c, lowpass(rec.channel(c), self.cutoff, self.fs),
                                    _band_sigma(rec.channel(c), self.fs, self.cutoff))
                         for c in names}
        self._runner: FmuRunner = get_runner(self.fmu if self.fmu is not None else default_fmu())
        self._base = self._base_start_values()
        self._speed = self._speed_input() if self.drive == "speed" else None

    def _mode_frequency(self) -> float:
        """The string's first torsional mode [rad/s] from a start of the FMU (a record of rig
        data has no calculated parameters)."""
        runner = get_runner(self.fmu if self.fmu is not None else default_fmu())
        runner.start(self._base_start_values())
        return float(runner.get_real(["torsionalModeFrequency"])[0])

    def _base_start_values(self) -> dict[str, StartValue]:
        rec = self.record
        sv = {k: v for k, v in {**rec.parameters, **rec.start_values}.items()
              if k not in _NOT_PASSED}
        if self.drive == "speed":
            sv["controlMode"] = "speedInput"
        else:
            sv["controlMode"] = str(rec.parameters.get("controlMode", "pi"))
        return sv

    def _speed_input(self) -> np.ndarray:
        w = lowpass(self.record.omega_td, min(SPEED_INPUT_HZ, 0.3 * self.fs), self.fs)
        w[: int(np.searchsorted(self.record.time - self.record.time[0], self.t_on))] = 0.0
        return np.ascontiguousarray(w[1:].reshape(-1, 1))

    # ---- replays ------------------------------------------------------------------------
    def _samples(self, until: float) -> int:
        t = self.record.time - self.record.time[0]
        return int(min(t.size - 1, np.searchsorted(t, until + 1e-9)))

    def run(self, mu_s: float, mu_k: float, until: float,
            t_on: float | None = None) -> dict[str, np.ndarray]:
        """The replay at (mu_s, mu_k) up to ``until`` [s], at the window's samples: the
        compared channels (``tau_m`` [N*m], and ``omega_td`` [rad/s] for the controller)."""
        self.evaluations += 1
        n = self._samples(until)
        runner = self._runner
        runner.start({**self._base, "mu_s": float(mu_s), "mu_k": float(mu_k)})
        names = list(self.channels)
        out_vrs = [runner.vr(c) for c in names]
        if self.drive == "speed":
            assert self._speed is not None
            data = np.empty((n + 1, len(names)))
            runner.step_loop(data, 1.0 / self.fs, out_vrs, [runner.vr("omega_td_in")],
                             np.ascontiguousarray(self._speed[:n]))
            return {c: data[:, j] for j, c in enumerate(names)}
        sub = max(1, int(round(1.0 / (self.fs * CONTROLLER_STEP))))
        h = 1.0 / (self.fs * sub)
        m = n * sub
        on = self.t_on if t_on is None else t_on
        u = np.where(np.arange(m) * h >= on - 1e-9, self.set_point, 0.0).reshape(-1, 1)
        data = np.empty((m + 1, len(names)))
        runner.step_loop(data, h, out_vrs, [runner.vr("omega_sp")], np.ascontiguousarray(u))
        return {c: data[::sub, j] for j, c in enumerate(names)}

    def head_cost(self, mu_s: float, mu_k: float, t_on: float | None = None) -> float:
        """Mean squared residual over the head, each channel in units of its noise in the
        comparison band, summed over the channels [-] (about 1 per channel when the replay
        leaves only the noise)."""
        rep = self.run(mu_s, mu_k, self.head_end + 2.0 / self.cutoff, t_on)
        t = self.record.time - self.record.time[0]
        total = 0.0
        for c, ch in self.channels.items():
            model = lowpass(rep[c], self.cutoff, self.fs)
            k = model.size
            sel = (t[:k] >= self.t_start) & (t[:k] <= self.head_end)
            total += float(np.mean(((ch.filtered[:k] - model)[sel] / ch.sigma) ** 2))
        return total

    def relative_misfit(self, mu_s: float, mu_k: float) -> float:
        """RMS residual of the motor torque over the head over the head's own standard
        deviation [-]: how much of the torque's swing the replay leaves unexplained."""
        rep = self.run(mu_s, mu_k, self.head_end + 2.0 / self.cutoff)
        t = self.record.time - self.record.time[0]
        data = self.channels["tau_m"].filtered
        model = lowpass(rep["tau_m"], self.cutoff, self.fs)
        k = model.size
        sel = (t[:k] >= self.t_start) & (t[:k] <= self.head_end)
        spread = float(np.std(data[:k][sel]))
        return float(np.sqrt(np.mean((data[:k] - model)[sel] ** 2))) / max(spread, 1e-9)

    def tail_gap(self, mu_s: float, mu_k: float) -> float:
        """Mean measured motor torque over the tail minus the replay's [N*m]."""
        t = self.record.time - self.record.time[0]
        rep = self.run(mu_s, mu_k, float(t[-1]))
        tail = t > self.head_end
        return float(np.mean(self.record.tau_m[tail]) - np.mean(rep["tau_m"][tail]))

    @property
    def head_samples(self) -> int:
        t = self.record.time - self.record.time[0]
        return int(np.count_nonzero((t >= self.t_start) & (t <= self.head_end)))

    @property
    def n_eff(self) -> float:
        """Independent samples per channel in the head (the comparison band's share)."""
        return max(1.0, self.head_samples * min(1.0, 2.0 * self.cutoff / self.fs))

    def tail_sigma(self) -> float:
        """Standard error of the tail's mean motor torque [N*m]: from the spread of its block
        means (blocks of two torsional periods), which holds the noise and the stick-slip's
        cycle-to-cycle variation alike."""
        t = self.record.time - self.record.time[0]
        x = self.record.tau_m[t > self.head_end]
        block = max(2, int(round(4.0 / self.cutoff * self.fs)))
        n = x.size // block
        if n < 3:
            return float(np.std(x) / math.sqrt(max(1, x.size)))
        means = x[: n * block].reshape(n, block).mean(axis=1)
        return float(np.std(means, ddof=1) / math.sqrt(n))


def controller_missing(record: Record) -> list[str]:
    """The controller parameters the record does not give (empty: the controller drive can
    run)."""
    have = {**record.parameters, **record.start_values}
    return [k for k in CONTROLLER_PARAMETERS if k not in have]


def drive_of(record: Record) -> Mapping[str, str]:
    """Why each drive can or cannot replay this record: drive -> "" or the reason."""
    mode = str(record.parameters.get("controlMode", "pi"))
    why = {"controller": "", "speed": ""}
    missing = controller_missing(record)
    if mode in ("torqueInput", "speedInput"):
        why["controller"] = f"the record says controlMode = {mode}: no speed controller to replay"
    elif missing:
        why["controller"] = (f"the well file gives no {', '.join(missing)} of the top drive's "
                             "speed controller")
    return why


__all__ = ["COMPARE_HZ", "HEAD_PERIODS", "SPEED_INPUT_HZ", "WindowReplay", "controller_missing",
           "drive_of"]
