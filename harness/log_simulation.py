"""Synthetic drilling logs: a rig's log of stands, connections and start-ups, and its truth.

:func:`simulate_log` turns a :class:`~harness.log_plan.LogPlan` into a :class:`DrillingLog`:
the channels an EDR records (time, bit depth, hole depth, top-drive speed and torque; no
torque sub) and the truth of every off-bottom window (:class:`TruthWindow`) and of every phase
(:class:`Segment`). It is a thin composition of DrillString.fmu runs, not a second simulator;
per stand (the phases of :mod:`harness.log_plan`):

- ``connection``: rotation stopped; speed and torque are written as 0.
- ``startup`` .. ``pickup``: ONE run of DrillString.fmu from rest with the start values of
  :meth:`LogPlan.start_values` at the start-up's bit depth (``pi`` control, the well file's
  kp, ki and set-point filter, the law's friction at that depth, the true k_t). Its first
  ``startup`` seconds are, bit for bit, what :func:`harness.simulation.simulate_with_truth`
  gives for the same start values. The run goes on: the bit is lowered (``tag``), the input
  ``tau_bit`` ramps up to the stand's bit torque, holds and ramps down (``drilling``), and
  the set-point moves to ``omega_pickup`` while the bit is lifted (``pickup``). **The
  simulated string keeps the start-up's length and friction through these phases**: the
  depth channels say the bit drills ``stand_length`` deeper, the FMU's string does not grow
  (its friction is that of a string ``pickup_height`` to ``pickup_height + stand_length``
  shorter than the depth channel says, on bottom).
- ``offbottom`` .. ``stop``: a second run from rest at the new bit depth (new hole depth minus
  the pick-up height) with that depth's friction: ``spin_up`` seconds at ``omega_pickup``
  that are not logged, then the logged off-bottom rotation, then the set-point 0 (``stop``).
  So the off-bottom window is the rotation of a string of the right length and friction;
  where it joins the first run (end of ``pickup``) the channels jump by what 28 m of string
  changes (and, in stick-slip, by the cycle's phase).

Both runs go through :meth:`harness.fmu.FmuRunner.step_loop` with input arrays (``omega_sp``,
``tau_bit``), the FMU's many-steps path, not a Python callback per step.

The depth channels are quantised to 0.1 ft as EDRs write them (:data:`DEPTH_QUANTUM`); the
truth's depths are the plan's, exact. :meth:`DrillingLog.with_noise` adds white noise to the
speed and torque channels, :meth:`DrillingLog.decimated` keeps every N-th sample (snapshots);
:mod:`harness.log_file` writes the log as an EDR-like CSV and its truth as JSON.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any, Mapping

import numpy as np

from .fmu import FmuRunner, get_runner
from .log_plan import (BENCHMARK_RANGES, SEGMENT_KINDS, FrictionLaw, LogPlan, StandPlan,
                       benchmark_plan, consecutive_stands)
from .noise import noise_sigma, signal_power, white_noise
from .simulation import whole_samples

#: The channels of a log (all SI: s, m, m, rad/s, N*m).
CHANNELS = ("time", "bit_depth", "hole_depth", "omega_td", "tau_m")
#: The channels :meth:`DrillingLog.with_noise` adds noise to (the depths stay clean).
NOISY_CHANNELS = ("omega_td", "tau_m")
#: Kinds of :class:`TruthWindow`.
WINDOW_KINDS = ("startup", "steady", "stickslip")
#: Depth resolution of an EDR's depth channels: 0.1 ft [m].
DEPTH_QUANTUM = 0.1 * 0.3048
#: The FMU outputs a log run records, and the inputs it sets before each step.
RUN_OUTPUTS = ("omega_td", "tau_m", "omega_bit")
RUN_INPUTS = ("omega_sp", "tau_bit")
#: The phases simulated by a stand's first run (from rest at the start-up's depth).
FIRST_RUN = ("startup", "tag", "drilling", "pickup")
#: The phases logged from a stand's second run (after its unlogged spin-up).
SECOND_RUN = ("offbottom", "stop")


@dataclass(frozen=True)
class Segment:
    """One phase of a stand, as logged.

    Attributes
    ----------
    kind : str
        One of :data:`harness.log_plan.SEGMENT_KINDS`.
    stand : int
        Index of the stand in the plan (0 first).
    t_start, t_end : float
        First sample's time and the end (the next phase's first sample) [s from the log's
        first sample].
    bit_depth_start, bit_depth_end, hole_depth_start, hole_depth_end : float
        Measured depths at the start and the end [m]; linear in between.
    """

    kind: str
    stand: int
    t_start: float
    t_end: float
    bit_depth_start: float
    bit_depth_end: float
    hole_depth_start: float
    hole_depth_end: float


@dataclass(frozen=True)
class TruthWindow:
    """A window of rotation off bottom at one bit depth, with what the simulation knows.

    Attributes
    ----------
    kind : str
        ``"startup"`` (from rest after a connection), ``"steady"`` (the bit never in the
        stick band) or ``"stickslip"`` (the bit's speed falls below omega_c in the window).
    stand : int
        Index of the stand (0 first).
    t_start, t_end : float
        The window [s from the log's first sample]; samples with t_start <= t < t_end.
    bit_depth, hole_depth : float
        Measured depths [m] (the bit is ``hole_depth - bit_depth`` above bottom).
    mu_s, mu_k, k_t : float
        The true friction factors [-] and damping [1/s] of the window's simulation.
    set_point : float
        The top drive's set-point [rad/s].
    breakaway : float or None
        Start-ups: seconds from t_start to the first sample with the bit faster than omega_c
        (None: the bit did not break free in the window); None for the other kinds.
    stick_slip : bool
        The bit's speed is below omega_c somewhere in the window (after the breakaway for a
        start-up).
    bit_speed_min, bit_speed_max : float
        The bit's speed over the window (after the breakaway for a start-up; None if it did
        not break free) [rad/s].
    """

    kind: str
    stand: int
    t_start: float
    t_end: float
    bit_depth: float
    hole_depth: float
    mu_s: float
    mu_k: float
    k_t: float
    set_point: float
    breakaway: float | None
    stick_slip: bool
    bit_speed_min: float | None
    bit_speed_max: float | None


@dataclass(frozen=True)
class LogTruth:
    """What a log's simulation knows: its plan, windows and phases, and its noise.

    Attributes
    ----------
    plan : dict
        :meth:`harness.log_plan.LogPlan.describe` (well file, friction law, k_t, stands ...).
    sample_rate : float
        The log's samples per second [Hz] (after any decimation).
    omega_c : float
        The stick band's half width of the well file [rad/s] (the window kinds use it).
    windows : tuple of TruthWindow
        Start-up and off-bottom windows in time order.
    segments : tuple of Segment
        Every phase in time order.
    noise : dict or None
        How :meth:`DrillingLog.with_noise` added noise (None: clean).
    decimation : int
        Samples of the simulation per sample of the log (1: as simulated).
    """

    plan: dict[str, Any]
    sample_rate: float
    omega_c: float
    windows: tuple[TruthWindow, ...]
    segments: tuple[Segment, ...]
    noise: dict[str, Any] | None = None
    decimation: int = 1

    @property
    def friction(self) -> FrictionLaw:
        """The true friction law of the plan."""
        return FrictionLaw(**self.plan["friction"])

    def to_dict(self) -> dict[str, Any]:
        """JSON-able values (floats exact in ``repr``)."""
        return {"plan": self.plan, "sample_rate": self.sample_rate, "omega_c": self.omega_c,
                "noise": self.noise, "decimation": self.decimation,
                "windows": [dataclasses.asdict(w) for w in self.windows],
                "segments": [dataclasses.asdict(s) for s in self.segments]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "LogTruth":
        return cls(plan=dict(data["plan"]), sample_rate=float(data["sample_rate"]),
                   omega_c=float(data["omega_c"]),
                   windows=tuple(TruthWindow(**w) for w in data["windows"]),
                   segments=tuple(Segment(**s) for s in data["segments"]),
                   noise=data.get("noise"), decimation=int(data.get("decimation", 1)))


@dataclass(eq=False)
class DrillingLog:
    """A drilling log: the EDR's channels (SI) and, kept apart, what only a simulation knows.

    Attributes
    ----------
    time : ndarray
        Seconds from the first sample, ``k / sample_rate``.
    bit_depth, hole_depth : ndarray
        Measured depths of the bit and of the hole [m], quantised to 0.1 ft.
    omega_td : ndarray
        Top-drive speed [rad/s].
    tau_m : ndarray
        Top-drive (motor) torque [N*m].
    omega_bit : ndarray
        The simulated bit speed [rad/s] (truth: an EDR has no such channel; 0 in connections).
    truth : LogTruth
        Windows, phases, plan and noise.
    start_time : datetime
        Time of the first sample.
    clean : dict or None
        The noise-free ``omega_td`` and ``tau_m`` once noise was added.
    """

    time: np.ndarray
    bit_depth: np.ndarray
    hole_depth: np.ndarray
    omega_td: np.ndarray
    tau_m: np.ndarray
    omega_bit: np.ndarray
    truth: LogTruth
    start_time: datetime
    clean: dict[str, np.ndarray] | None = field(default=None)

    @property
    def sample_rate(self) -> float:
        """Samples per second [Hz]."""
        return self.truth.sample_rate

    @property
    def windows(self) -> tuple[TruthWindow, ...]:
        return self.truth.windows

    def channel(self, name: str) -> np.ndarray:
        """A channel by name (one of :data:`CHANNELS`)."""
        if name not in CHANNELS:
            raise KeyError(f"a drilling log has no channel {name!r}; it has {CHANNELS}")
        return getattr(self, name)

    def samples(self, t_start: float, t_end: float) -> slice:
        """The samples with t_start <= time < t_end [s] (times on this log's grid)."""
        rate = self.sample_rate
        return slice(int(math.ceil(t_start * rate - 1e-6)), int(math.ceil(t_end * rate - 1e-6)))

    def window_samples(self, window: TruthWindow | Segment) -> slice:
        """The samples of a truth window or segment."""
        return self.samples(window.t_start, window.t_end)

    def with_noise(self, snr_db: float | Mapping[str, float], seed: int) -> "DrillingLog":
        """A copy with white Gaussian noise on ``omega_td`` and ``tau_m``.

        The signal power of a channel is the mean square of its clean values over the samples
        of the truth windows (the off-bottom rotation the estimators read: start-ups and
        off-bottom windows, not connections or drilling); one sigma per channel for the whole
        log, sigma = sqrt(P / 10**(snr_db/10)), added to every sample (connections too, as a
        sensor's noise). Drawn with :func:`harness.noise.white_noise` (seed and channel name:
        the convention of :func:`harness.noise.add_noise`). ``snr_db`` [dB] one level or per
        channel (``inf`` leaves a channel clean). Adding noise twice is refused.
        """
        if self.clean is not None:
            raise ValueError("this log already carries noise; add noise to the clean log")
        levels = ({c: float(snr_db[c]) for c in snr_db} if isinstance(snr_db, Mapping)
                  else {c: float(snr_db) for c in NOISY_CHANNELS})
        unknown = set(levels) - set(NOISY_CHANNELS)
        if unknown:
            raise ValueError(f"noise on {sorted(unknown)}: only {NOISY_CHANNELS} get noise "
                             f"(the depth channels stay clean)")
        in_windows = np.concatenate([np.arange(self.time.size)[self.window_samples(w)]
                                     for w in self.windows])
        powers, sigmas, noisy = {}, {}, {}
        for c, level in levels.items():
            x = self.channel(c)
            powers[c] = signal_power(x[in_windows])
            sigmas[c] = 0.0 if level == math.inf else noise_sigma(powers[c], level)
            noisy[c] = x + white_noise(seed, c, x.size, sigmas[c])
        noise = {"model": "white Gaussian", "convention": "measured over the truth windows",
                 "snr_db": levels, "sigma": sigmas, "signal_power": powers, "seed": int(seed)}
        return dataclasses.replace(self, **noisy, clean={c: self.channel(c) for c in levels},
                                   truth=dataclasses.replace(self.truth, noise=noise))

    def decimated(self, factor: int) -> "DrillingLog":
        """Every ``factor``-th sample (0, factor, 2*factor ...): the snapshots a slower logger
        takes, not an average; the truth's windows keep their times."""
        if isinstance(factor, bool) or not isinstance(factor, (int, np.integer)) or factor < 1:
            raise ValueError(f"factor = {factor!r}: must be a whole number >= 1")
        keep = slice(None, None, int(factor))
        arrays = {c: getattr(self, c)[keep] for c in (*CHANNELS, "omega_bit")}
        clean = None if self.clean is None else {c: x[keep] for c, x in self.clean.items()}
        truth = dataclasses.replace(self.truth, sample_rate=self.sample_rate / factor,
                                    decimation=self.truth.decimation * int(factor))
        return dataclasses.replace(self, **arrays, clean=clean, truth=truth)


def _depths(stand: StandPlan, kind: str) -> tuple[float, float, float, float]:
    """(bit start, bit end, hole start, hole end) of a phase [m]."""
    d, top, p = stand.hole_depth, stand.hole_depth + stand.stand_length, stand.pickup_height
    return {"connection": (d - p, d - p, d, d), "startup": (d - p, d - p, d, d),
            "tag": (d - p, d, d, d), "drilling": (d, top, d, top),
            "pickup": (top, top - p, top, top), "offbottom": (top - p, top - p, top, top),
            "stop": (top - p, top - p, top, top)}[kind]


def schedule(plan: LogPlan) -> tuple[Segment, ...]:
    """Every phase of the plan's stands with its times and depths, in order."""
    out: list[Segment] = []
    i, rate = 0, plan.sample_rate
    for k, stand in enumerate(plan.stands):
        for kind in SEGMENT_KINDS:
            n = whole_samples(stand.phase_duration(kind), rate, f"stands[{k}].{kind}")
            out.append(Segment(kind, k, i / rate, (i + n) / rate, *_depths(stand, kind)))
            i += n
    return tuple(out)


def bit_torque_ramp(torque: float, duration: float, ramp: float, sample_rate: float) -> np.ndarray:
    """``tau_bit`` per communication step of a drilling phase [N*m]: up from 0 over ``ramp``
    [s], held at ``torque``, down to 0 over the last ``ramp``; each step's value is the ramp's
    at the step's middle (held over the step by the FMU)."""
    n = whole_samples(duration, sample_rate, "drilling")
    mid = (np.arange(n) + 0.5) / sample_rate
    if ramp <= 0.0:
        return np.full(n, float(torque))
    return float(torque) * np.clip(np.minimum(mid, duration - mid) / ramp, 0.0, 1.0)


def first_run_inputs(plan: LogPlan, stand: StandPlan) -> np.ndarray:
    """(omega_sp, tau_bit) per step of a stand's first run: start-up, tag, drilling, pick-up."""
    n = {k: whole_samples(stand.phase_duration(k), plan.sample_rate, k) for k in FIRST_RUN}
    omega = np.concatenate([np.full(n["startup"] + n["tag"] + n["drilling"], stand.omega_startup),
                            np.full(n["pickup"], stand.omega_pickup)])
    tau = np.zeros_like(omega)
    i = n["startup"] + n["tag"]
    tau[i:i + n["drilling"]] = bit_torque_ramp(stand.bit_torque, stand.drilling,
                                               plan.bit_torque_ramp, plan.sample_rate)
    return np.ascontiguousarray(np.column_stack([omega, tau]))


def second_run_inputs(plan: LogPlan, stand: StandPlan) -> np.ndarray:
    """(omega_sp, tau_bit) per step of a stand's second run: the unlogged spin-up and the
    off-bottom rotation at omega_pickup, then the set-point 0 (stop); no bit torque."""
    rate = plan.sample_rate
    turning = whole_samples(plan.spin_up, rate, "spin_up") + whole_samples(stand.offbottom,
                                                                         rate, "offbottom")
    omega = np.concatenate([np.full(turning, stand.omega_pickup),
                            np.zeros(whole_samples(stand.stop, rate, "stop"))])
    return np.ascontiguousarray(np.column_stack([omega, np.zeros_like(omega)]))


def run_from_rest(runner: FmuRunner, start_values: Mapping[str, Any], inputs: np.ndarray,
                  sample_rate: float) -> np.ndarray:
    """One DrillString.fmu run from rest: :data:`RUN_OUTPUTS` at t = 0 and after each step
    (rows), ``inputs`` (:data:`RUN_INPUTS`, one row per step) set before each step."""
    runner.start(start_values)
    data = np.empty((inputs.shape[0] + 1, len(RUN_OUTPUTS)))
    runner.step_loop(data, 1.0 / sample_rate, [runner.vr(n) for n in RUN_OUTPUTS],
                     [runner.vr(n) for n in RUN_INPUTS], inputs)
    return data


def _truth_window(plan: LogPlan, segment: Segment, omega_bit: np.ndarray,
                  omega_c: float) -> TruthWindow:
    """The truth of a start-up or off-bottom phase from its bit speed [rad/s]."""
    stand = plan.stands[segment.stand]
    depth = segment.bit_depth_start
    startup = segment.kind == "startup"
    free = np.flatnonzero(omega_bit > omega_c)
    if startup:  # the speeds after the breakaway (none if the bit never broke free)
        after = omega_bit[free[0]:] if free.size else omega_bit[:0]
    else:
        after = omega_bit
    stick_slip = bool(after.size and after.min() < omega_c)
    kind = "startup" if startup else ("stickslip" if stick_slip else "steady")
    breakaway = (float(free[0]) / plan.sample_rate if free.size else None) if startup else None
    return TruthWindow(
        kind=kind, stand=segment.stand, t_start=segment.t_start, t_end=segment.t_end,
        bit_depth=depth, hole_depth=segment.hole_depth_start,
        mu_s=plan.friction.mu_s(depth), mu_k=plan.friction.mu_k(depth), k_t=plan.true_k_t,
        set_point=stand.omega_startup if startup else stand.omega_pickup, breakaway=breakaway,
        stick_slip=stick_slip, bit_speed_min=float(after.min()) if after.size else None,
        bit_speed_max=float(after.max()) if after.size else None)


def _fill_runs(plan: LogPlan, runner: FmuRunner, stand_index: int,
               phases: Mapping[str, Segment], out: Mapping[str, np.ndarray]) -> None:
    """Simulate one stand's two runs into the log arrays ``out`` (RUN_OUTPUTS by name)."""
    stand, rate = plan.stands[stand_index], plan.sample_rate
    first = run_from_rest(runner, plan.start_values(stand.startup_depth, stand.omega_startup),
                          first_run_inputs(plan, stand), rate)
    i0 = round(phases["startup"].t_start * rate)
    n1 = first.shape[0] - 1
    spin = whole_samples(plan.spin_up, rate, "spin_up")
    second = run_from_rest(runner, plan.start_values(stand.offbottom_depth, stand.omega_pickup),
                           second_run_inputs(plan, stand), rate)
    j0 = round(phases["offbottom"].t_start * rate)
    n2 = second.shape[0] - 1 - spin
    for col, name in enumerate(RUN_OUTPUTS):
        out[name][i0:i0 + n1] = first[:n1, col]
        out[name][j0:j0 + n2] = second[spin:spin + n2, col]


def _depth_channels(segments: tuple[Segment, ...], n: int,
                    sample_rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Bit and hole depth per sample, linear in each phase, quantised to 0.1 ft [m]."""
    bit, hole = np.empty(n), np.empty(n)
    for s in segments:
        i0, i1 = round(s.t_start * sample_rate), round(s.t_end * sample_rate)
        frac = np.arange(i1 - i0) / (i1 - i0)
        bit[i0:i1] = s.bit_depth_start + (s.bit_depth_end - s.bit_depth_start) * frac
        hole[i0:i1] = s.hole_depth_start + (s.hole_depth_end - s.hole_depth_start) * frac
    return (np.round(bit / DEPTH_QUANTUM) * DEPTH_QUANTUM,
            np.round(hole / DEPTH_QUANTUM) * DEPTH_QUANTUM)


def simulate_log(plan: LogPlan, fmu: str | os.PathLike | FmuRunner | None = None) -> DrillingLog:
    """Simulate a drilling log (module docstring): the channels and the truth, noise-free.

    ``fmu``: DrillString.fmu (default ``dist/DrillString.fmu``; a path uses this process's
    cached runner, as :func:`harness.simulation.simulate_with_truth` does).
    """
    runner = fmu if isinstance(fmu, FmuRunner) else get_runner(fmu)
    segments = schedule(plan)
    rate = plan.sample_rate
    n = round(segments[-1].t_end * rate)
    out = {name: np.zeros(n) for name in RUN_OUTPUTS}  # connections stay 0
    for k in range(len(plan.stands)):
        phases = {s.kind: s for s in segments if s.stand == k}
        _fill_runs(plan, runner, k, phases, out)
    windows = tuple(_truth_window(plan, s, out["omega_bit"][round(s.t_start * rate):
                                                            round(s.t_end * rate)],
                                  plan.well.omega_c)
                    for s in segments if s.kind in ("startup", "offbottom"))
    bit, hole = _depth_channels(segments, n, rate)
    truth = LogTruth(plan=plan.describe(), sample_rate=rate, omega_c=plan.well.omega_c,
                     windows=windows, segments=segments)
    return DrillingLog(time=np.arange(n) / rate, bit_depth=bit, hole_depth=hole,
                       omega_td=out["omega_td"], tau_m=out["tau_m"], omega_bit=out["omega_bit"],
                       truth=truth, start_time=plan.start_time)


__all__ = ["BENCHMARK_RANGES", "CHANNELS", "FrictionLaw", "LogPlan", "SEGMENT_KINDS", "StandPlan",
           "benchmark_plan", "consecutive_stands", "DEPTH_QUANTUM", "DrillingLog", "FIRST_RUN", "LogTruth", "NOISY_CHANNELS",
           "RUN_INPUTS", "RUN_OUTPUTS", "SECOND_RUN", "Segment", "TruthWindow", "WINDOW_KINDS",
           "bit_torque_ramp", "first_run_inputs", "run_from_rest", "schedule",
           "second_run_inputs", "simulate_log"]
