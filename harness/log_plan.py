"""The plan of a synthetic drilling log: which stands, at which depths, speeds and friction.

A :class:`LogPlan` says what :func:`harness.log_simulation.simulate_log` simulates: a well file,
the sample rate, the stands drilled (:class:`StandPlan`: the hole depth at each connection,
the set-points, the bit torque and the durations of each phase) and the true friction, a
:class:`FrictionLaw` of depth, with the true damping ``k_t``. Everything is SI: m, s, rad/s,
N*m; k_t in 1/s.

Each stand is, in this order (the connection sequence of a rig; the phase names are the
:data:`SEGMENT_KINDS`):

==============  ==========================================================================
``connection``  rotation stopped (speed and torque 0), the bit ``pickup_height`` above bottom
``startup``     start-up from rest off bottom at the stand's ``omega_startup``
``tag``         still rotating, the bit lowered to bottom (no bit torque yet)
``drilling``    on bottom: the bit torque ramps up, holds and ramps down; bit = hole depth,
                rising by ``stand_length`` at a constant rate of penetration
``pickup``      the bit lifted ``pickup_height`` off the new bottom, the set-point changed to
                ``omega_pickup``
``offbottom``   rotation off bottom at ``omega_pickup`` (the "off-bottom rotating torque")
``stop``        set-point 0: the top drive stops before the next connection
==============  ==========================================================================

:func:`benchmark_plan` draws a plan from the ranges the tests and benchmarks use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any, Mapping, Sequence

import numpy as np

from .fmu import StartValue
from .simulation import whole_samples
from .units import RPM
from .well_file import WellFile

#: The phases of a stand, in order (module docstring); each is also the name of the
#: :class:`StandPlan` field that holds its duration.
SEGMENT_KINDS = ("connection", "startup", "tag", "drilling", "pickup", "offbottom", "stop")
#: Sample rates a plan may have [Hz] (an EDR's 1 Hz to a high-frequency sub's 100 Hz).
SAMPLE_RATE_LIMITS = (1.0, 100.0)
#: Highest set-point a plan accepts [rad/s] (300 rpm).
MAX_SET_POINT = 300.0 * RPM
#: Where a log starts by default (the CSV's first timestamp).
DEFAULT_START = datetime(2026, 3, 14, 6, 0, 0)


@dataclass(frozen=True)
class FrictionLaw:
    """The true friction against measured depth: linear in depth, mu_s a fixed multiple.

    mu_k(d) = mu_k_ref + slope * (d - depth_ref),   mu_s(d) = ratio * mu_k(d).

    Attributes
    ----------
    mu_k_ref : float
        Kinetic friction factor at ``depth_ref`` [-].
    depth_ref : float
        Reference measured depth [m].
    slope : float
        d(mu_k)/d(depth) [1/m] (0.014 per 100 m is 1.4e-4).
    ratio : float
        mu_s / mu_k [-], at least 1.
    """

    mu_k_ref: float
    depth_ref: float
    slope: float
    ratio: float

    def __post_init__(self) -> None:
        for name in ("mu_k_ref", "depth_ref", "slope", "ratio"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"FrictionLaw.{name} = {getattr(self, name)!r}: must be finite")
        if not self.ratio >= 1.0:
            raise ValueError(f"FrictionLaw.ratio = {self.ratio:g}: mu_s/mu_k must be >= 1")

    def mu_k(self, depth: float) -> float:
        """Kinetic friction factor at measured depth ``depth`` [m]."""
        return self.mu_k_ref + self.slope * (depth - self.depth_ref)

    def mu_s(self, depth: float) -> float:
        """Static friction factor at measured depth ``depth`` [m]."""
        return self.ratio * self.mu_k(depth)

    def check(self, depth: float) -> None:
        """Refuse a depth where the law leaves the FMU's range: 0 < mu_k <= mu_s <= 1."""
        mu_k, mu_s = self.mu_k(depth), self.mu_s(depth)
        if not (mu_k > 0.0 and mu_s <= 1.0):
            raise ValueError(f"the friction law gives mu_k = {mu_k:.4g}, mu_s = {mu_s:.4g} at "
                             f"{depth:.1f} m: it must stay in 0 < mu_k <= mu_s <= 1 at every "
                             f"depth of the plan")

    def to_dict(self) -> dict[str, float]:
        return {"mu_k_ref": self.mu_k_ref, "depth_ref": self.depth_ref, "slope": self.slope,
                "ratio": self.ratio}


@dataclass(frozen=True)
class StandPlan:
    """One stand: its connection, start-up, drilling and the rotation before the next one.

    Attributes
    ----------
    hole_depth : float
        Hole depth (measured) at the connection [m]; the stand drills it to
        ``hole_depth + stand_length``.
    omega_startup : float
        Set-point of the start-up after the connection, kept while drilling [rad/s].
    omega_pickup : float
        Set-point of the off-bottom rotation before the next connection [rad/s].
    bit_torque : float
        Torque at the bit while drilling (the FMU input ``tau_bit``) [N*m].
    connection, startup, tag, drilling, pickup, offbottom, stop : float
        Durations of the phases (module docstring) [s]; each a whole number of samples.
    stand_length : float
        Length drilled [m].
    pickup_height : float
        Bit above bottom off bottom and during the connection [m].
    """

    hole_depth: float
    omega_startup: float
    omega_pickup: float
    bit_torque: float
    connection: float = 180.0
    startup: float = 120.0
    tag: float = 10.0
    drilling: float = 440.0
    pickup: float = 10.0
    offbottom: float = 60.0
    stop: float = 20.0
    stand_length: float = 28.0
    pickup_height: float = 3.0

    @property
    def duration(self) -> float:
        """The stand's length in time [s]."""
        return sum(self.phase_duration(k) for k in SEGMENT_KINDS)

    def phase_duration(self, kind: str) -> float:
        """Duration of the phase ``kind`` (one of :data:`SEGMENT_KINDS`) [s]."""
        if kind not in SEGMENT_KINDS:
            raise ValueError(f"{kind!r} is not a phase; choose from {SEGMENT_KINDS}")
        return float(getattr(self, kind))

    @property
    def startup_depth(self) -> float:
        """Bit depth of the connection and the start-up [m]."""
        return self.hole_depth - self.pickup_height

    @property
    def offbottom_depth(self) -> float:
        """Bit depth of the off-bottom rotation before the next connection [m]."""
        return self.hole_depth + self.stand_length - self.pickup_height

    def check(self, where: str) -> None:
        """Refuse values no rig would log (the message names ``where`` and the field)."""
        for name in ("omega_startup", "omega_pickup"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 < value <= MAX_SET_POINT):
                raise ValueError(f"{where}.{name} = {value!r} rad/s: must be in (0, "
                                 f"{MAX_SET_POINT:.4g}] rad/s (300 rpm)")
        for name in ("hole_depth", "stand_length", "pickup_height", *SEGMENT_KINDS):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{where}.{name} = {value!r}: must be finite and > 0")
        if not (math.isfinite(self.bit_torque) and self.bit_torque >= 0.0):
            raise ValueError(f"{where}.bit_torque = {self.bit_torque!r} N*m: must be >= 0")

    def to_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class LogPlan:
    """What a synthetic drilling log holds (module docstring).

    Attributes
    ----------
    well : WellFile
        The well and its string; each phase is simulated with ``well.at_depth(bit depth)``
        under the file's PI top drive (``[top_drive]`` kp, ki, setpoint_time_constant).
    sample_rate : float
        Samples per second [Hz] (1-100); the FMU's communication step is 1/sample_rate.
    stands : tuple of StandPlan
        Consecutive stands: each starts where the one before ended.
    friction : FrictionLaw
        The true mu_s, mu_k at each depth.
    k_t : float, optional
        True distributed damping [1/s]; None: the well file's.
    n_cells : int, optional
        The FMU's ``nCells`` (grid steps along the string); None: the FMU's default (1000).
    bit_torque_ramp : float
        Time the bit torque takes to rise from 0 on bottom, and to fall before the pick-up [s].
    spin_up : float
        Rotation from rest at ``omega_pickup`` simulated, not logged, before each off-bottom
        phase [s] (so that phase is steady rotation at its own depth).
    start_time : datetime
        Time of the first sample (the CSV's first timestamp).
    """

    well: WellFile
    sample_rate: float
    stands: tuple[StandPlan, ...]
    friction: FrictionLaw
    k_t: float | None = None
    n_cells: int | None = None
    bit_torque_ramp: float = 10.0
    spin_up: float = 120.0
    start_time: datetime = field(default=DEFAULT_START)

    def __post_init__(self) -> None:
        object.__setattr__(self, "stands", tuple(self.stands))
        lo, hi = SAMPLE_RATE_LIMITS
        if not (math.isfinite(self.sample_rate) and lo <= self.sample_rate <= hi):
            raise ValueError(f"sample_rate = {self.sample_rate!r} Hz: must be in [{lo:g}, "
                             f"{hi:g}] Hz")
        if not self.stands:
            raise ValueError("stands: a log needs at least one stand")
        if self.k_t is not None and not (math.isfinite(self.k_t) and self.k_t >= 0.0):
            raise ValueError(f"k_t = {self.k_t!r} 1/s: must be finite and >= 0")
        if self.n_cells is not None and not 16 <= self.n_cells <= 400000:
            raise ValueError(f"n_cells = {self.n_cells!r}: must be in [16, 400000] (the FMU's "
                             f"nCells)")
        missing = [k for k, v in (("kp", self.well.kp), ("ki", self.well.ki),
                                  ("setpoint_time_constant", self.well.setpoint_time_constant))
                   if v is None]
        if missing:
            raise ValueError(f"{self.well.path}: the well file gives no top_drive."
                             f"{', top_drive.'.join(missing)}: needed to simulate its top drive")
        if not (math.isfinite(self.bit_torque_ramp) and self.bit_torque_ramp >= 0.0):
            raise ValueError(f"bit_torque_ramp = {self.bit_torque_ramp!r} s: must be >= 0")
        whole_samples(self.spin_up, self.sample_rate, "spin_up")
        for k, stand in enumerate(self.stands):
            self._check_stand(k, stand)

    def _check_stand(self, k: int, stand: StandPlan) -> None:
        where = f"stands[{k}]"
        stand.check(where)
        for kind in SEGMENT_KINDS:
            whole_samples(stand.phase_duration(kind), self.sample_rate, f"{where}.{kind}")
        if not 2.0 * self.bit_torque_ramp <= stand.drilling:
            raise ValueError(f"{where}.drilling = {stand.drilling:g} s: must hold the bit "
                             f"torque's ramps up and down (2 x bit_torque_ramp = "
                             f"{2 * self.bit_torque_ramp:g} s)")
        if k > 0:
            before = self.stands[k - 1]
            expected = before.hole_depth + before.stand_length
            if abs(stand.hole_depth - expected) > 1e-6:
                raise ValueError(f"{where}.hole_depth = {stand.hole_depth:g} m: the stand before "
                                 f"ends at {expected:g} m (stands are consecutive)")
        for depth in (stand.startup_depth, stand.offbottom_depth):
            self.friction.check(depth)
            self.well.at_depth(depth)  # the string must fit the survey there

    @property
    def true_k_t(self) -> float:
        """The damping the log is simulated with [1/s]."""
        return self.well.k_t if self.k_t is None else float(self.k_t)

    @property
    def duration(self) -> float:
        """The log's length [s]."""
        return sum(s.duration for s in self.stands)

    def start_values(self, bit_depth: float, set_point: float) -> dict[str, StartValue]:
        """DrillString.fmu start values of a run from rest at ``bit_depth`` [m] with the
        set-point ``set_point`` [rad/s]: the well file's string at that depth, its PI top
        drive, the law's friction there and the true damping."""
        sv = self.well.at_depth(bit_depth).start_values()
        sv.update({"controlMode": "pi", "mu_s": self.friction.mu_s(bit_depth),
                   "mu_k": self.friction.mu_k(bit_depth), "k_t": self.true_k_t,
                   "omega_sp": float(set_point)})
        if self.n_cells is not None:
            sv["nCells"] = int(self.n_cells)
        return sv

    def describe(self) -> dict[str, Any]:
        """The plan as JSON-able values (the truth file's ``plan``)."""
        return {"well_file": str(self.well.path), "well_name": self.well.name,
                "sample_rate": self.sample_rate, "friction": self.friction.to_dict(),
                "k_t": self.true_k_t, "k_t_well_file": self.well.k_t, "n_cells": self.n_cells,
                "bit_torque_ramp": self.bit_torque_ramp, "spin_up": self.spin_up,
                "start_time": self.start_time.isoformat(),
                "stands": [s.to_dict() for s in self.stands]}


def consecutive_stands(first_hole_depth: float, omega_startup: Sequence[float],
                       omega_pickup: Sequence[float], bit_torque: float | Sequence[float],
                       **phase: float) -> tuple[StandPlan, ...]:
    """Stands drilled one after the other from ``first_hole_depth`` [m].

    One stand per entry of ``omega_startup`` and ``omega_pickup`` [rad/s] (same length);
    ``bit_torque`` [N*m] one value or one per stand; ``phase`` any other :class:`StandPlan`
    field (durations [s], ``stand_length``, ``pickup_height`` [m]), the same for every stand.
    """
    if len(omega_startup) != len(omega_pickup):
        raise ValueError(f"omega_startup has {len(omega_startup)} set-points, omega_pickup "
                         f"{len(omega_pickup)}: give one of each per stand")
    torques = ([float(bit_torque)] * len(omega_startup) if np.ndim(bit_torque) == 0
               else [float(x) for x in bit_torque])  # type: ignore[union-attr]
    if len(torques) != len(omega_startup):
        raise ValueError(f"bit_torque has {len(torques)} values for {len(omega_startup)} stands")
    length = float(phase.get("stand_length", StandPlan.stand_length))
    return tuple(StandPlan(hole_depth=first_hole_depth + k * length, omega_startup=float(su),
                           omega_pickup=float(pu), bit_torque=tq, **phase)
                 for k, (su, pu, tq) in enumerate(zip(omega_startup, omega_pickup, torques)))


#: The ranges :func:`benchmark_plan` draws from (uniform): set-points [rpm], mu_s/mu_k, mu_k at
#: the first stand, the slope [per 100 m], the bit torque [kN*m], durations [s] (whole s).
BENCHMARK_RANGES: Mapping[str, tuple[float, float]] = {
    "set_point_rpm": (50.0, 120.0), "ratio": (1.3, 1.8), "mu_k_first": (0.15, 0.30),
    "slope_per_100m": (0.005, 0.03), "bit_torque_knm": (2.0, 8.0),
    "connection": (120.0, 240.0), "startup": (60.0, 180.0)}


def benchmark_plan(well: WellFile, seed: int, n_stands: int, *, sample_rate: float = 10.0,
                   first_hole_depth: float | None = None, k_t_factor: float = 1.0,
                   n_cells: int | None = None, **phase: float) -> LogPlan:
    """A plan drawn from :data:`BENCHMARK_RANGES` with ``numpy.random.default_rng(seed)``.

    Each stand's start-up and pick-up set-points are drawn apart, as are the connection and
    start-up durations (whole seconds); the friction law (mu_k at the first start-up, the
    slope, the ratio) once per plan. ``first_hole_depth`` defaults to the well file's bit
    depth; ``k_t_factor`` multiplies the well file's damping (10: the strong-drag scenario);
    ``phase`` fixes any other :class:`StandPlan` field for every stand.
    """
    rng = np.random.default_rng(seed)
    r = BENCHMARK_RANGES

    def draw(key: str, size: int | None = None) -> Any:
        return rng.uniform(*r[key], size=size)

    first = float(well.bit_depth if first_hole_depth is None else first_hole_depth)
    set_points = draw("set_point_rpm", (n_stands, 2)) * RPM
    torques = draw("bit_torque_knm", n_stands) * 1e3
    durations = {k: np.round(draw(k, n_stands)) for k in ("connection", "startup")
                 if k not in phase}
    law = FrictionLaw(mu_k_ref=float(draw("mu_k_first")),
                      depth_ref=first - phase.get("pickup_height", StandPlan.pickup_height),
                      slope=float(draw("slope_per_100m")) / 100.0, ratio=float(draw("ratio")))
    length = float(phase.get("stand_length", StandPlan.stand_length))
    stands = tuple(StandPlan(hole_depth=first + i * length, omega_startup=float(su),
                             omega_pickup=float(pu), bit_torque=float(tq),
                             **{k: float(v[i]) for k, v in durations.items()}, **phase)
                   for i, ((su, pu), tq) in enumerate(zip(set_points, torques)))
    return LogPlan(well=well, sample_rate=sample_rate, stands=stands, friction=law,
                   k_t=well.k_t * k_t_factor, n_cells=n_cells)


__all__ = ["BENCHMARK_RANGES", "DEFAULT_START", "FrictionLaw", "LogPlan", "SAMPLE_RATE_LIMITS",
           "SEGMENT_KINDS", "StandPlan", "benchmark_plan", "consecutive_stands"]
