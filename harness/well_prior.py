"""A prior of wells: random, physically sensible wells and strings, seeded and reproducible.

:func:`sample` draws ``n`` wells (:class:`DrawnWell`) from a :class:`WellPrior` (the ranges);
:func:`write_sample` writes them as well files (docs/well-file.md: ``well_0000.toml`` and
``survey_0000.csv``, which :func:`harness.well_file.read_well_file` reads) and a JSON index of
what was drawn (``index.json``: every parameter and the well's classes). The ranges, the
shapes and the classes are documented in docs/well-prior.md; in short (SI in the code):

- bit depth uniform 1000-6000 m (measured depth, off bottom); *shallow* below 3000 m, *deep*
  from 3000 m;
- the survey's shape: vertical, J (build and hold), S (build, hold, drop, hold) or horizontal
  (build to a lateral at 85-92 deg), a quarter each; *vertical*, *deviated* (J, S) or
  *horizontal*. Builds at 1-4 deg/30 m, drops at 1-3 deg/30 m, the kick-off at 100 m or
  deeper, the bit in the last straight part, the survey 10% longer than the bit depth (a
  station every 30 m); below the kick-off the well is planar (one azimuth); a vertical well
  drifts 0.5-3 deg with a wandering azimuth;
- the string from the bit up: a BHA of 6.5-8 in collars (60-250 m), optionally a second collar
  section (50-150 m), optionally HWDP (50-250 m), optionally a lower drill pipe of a smaller
  size (20-60% of the drill pipe), the drill pipe to the surface: 2 to 5 sections; drill pipe
  3.5-6 5/8 in with the API body IDs of two weights (tool joints ignored), at most 1 in below
  the BHA's OD; steel G 79-81 GPa, rho 7800-7900 kg/m3 per section;
- normal force gravity or softString (half each) in mud of 1000-2000 kg/m3;
- top drive J_TD 1500-5000 kg.m2, kp = J_TD * (8-16 1/s), ki = kp * (1.5-4 1/s), set-point
  filter 0.5-3 s, set-point 40-150 rpm;
- omega_c 5-20 rpm, k_t 0.05-0.15 1/s; mu_s 0.2-0.83 and f_rat = mu_k/mu_s 0.2-0.65 (the ML
  dataset DS1's ranges).

Reproducible: well ``i`` of seed ``s`` is drawn from its own generators
``numpy.random.default_rng([s, i, group])`` (one per group of parameters: geometry, string,
mud, top drive, friction), so it is the same whatever ``n`` is and whatever the other groups'
ranges are. Values are rounded to what a well file would say (lengths to 0.1 m, speeds to
0.1 rpm, ...) before anything uses them, so the written files hold exactly the drawn values.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .record import atomic_write_bytes, to_json
from .units import RPM
from .well import Section

#: One inch [m].
INCH = 0.0254
#: Survey shapes and the trajectory class of each.
SHAPES = {"vertical": "vertical", "J": "deviated", "S": "deviated", "horizontal": "horizontal"}
TRAJECTORY_CLASSES = ("vertical", "deviated", "horizontal")
DEPTH_CLASSES = ("shallow", "deep")
NORMAL_FORCE_MODELS = ("gravity", "softString")
#: Drill pipe (API RP 7G, plain pipe body; tool joints ignored): OD [in] -> body IDs [in] of
#: two nominal weights (3.5: 13.3/15.5 lb/ft, 4: 14.0/15.7, 4.5: 16.6/20.0, 5: 19.5/25.6,
#: 5.5: 21.9/24.7, 5 7/8: 23.4/26.3, 6 5/8: 25.2/27.7).
DRILL_PIPE: dict[float, tuple[float, float]] = {
    3.5: (2.764, 2.602), 4.0: (3.340, 3.240), 4.5: (3.826, 3.640), 5.0: (4.276, 4.000),
    5.5: (4.778, 4.670), 5.875: (5.153, 5.045), 6.625: (5.965, 5.901)}
#: Heavy-weight drill pipe of each drill-pipe size: OD [in] -> ID [in] (the tube's).
HWDP: dict[float, float] = {3.5: 2.0625, 4.0: 2.5625, 4.5: 2.75, 5.0: 3.0, 5.5: 3.375,
                            5.875: 4.0, 6.625: 4.5}
#: Drill collars: the ODs and bores [in] the BHA and the second collar section are drawn from.
COLLAR_OD = (6.5, 6.75, 7.0, 7.25, 7.5, 7.75, 8.0)
COLLAR_ID = (2.25, 2.5, 2.8125, 3.0)
#: Groups of parameters, each drawn from its own generator (see the module docstring).
GROUPS = ("geometry", "string", "mud", "top_drive", "friction")
#: Shortest kick-off, shortest last straight part above the bit (hold, lateral) [m].
MIN_KICK_OFF = 100.0
MIN_LAST_LEG = 100.0
#: The S well's drop is at least this many degrees.
S_LEAST_DROP = 10.0

Range = tuple[float, float]


class WellPriorError(ValueError):
    """A prior whose ranges cannot give sensible wells; the message names the range."""


@dataclass(frozen=True)
class WellPrior:
    """The ranges wells are drawn from (uniform unless said otherwise; SI units).

    Attributes
    ----------
    bit_depth : (float, float)
        Measured depth of the bit [m].
    deep_from : float
        Bit depths from this one up are *deep*, those above it *shallow* [m].
    shape_shares : dict
        Share of each survey shape (``vertical``, ``J``, ``S``, ``horizontal``); sums to 1.
    build_rate, drop_rate : (float, float)
        Build and drop rates [deg/30 m] (drawn within what lets the curve fit above the bit).
    j_inclination : (float, float)
        The J well's hold inclination [deg].
    s_inclination : (float, float)
        The S well's first hold inclination [deg]; it drops to 0 .. (that - 10 deg).
    lateral_inclination : (float, float)
        The horizontal well's lateral [deg].
    vertical_drift : (float, float)
        The vertical well's largest inclination [deg] (its drift).
    survey_extension : float
        The survey runs this fraction of the bit depth below the bit [-].
    station_spacing : float
        MD between survey stations [m].
    bha_length, collar_length, hwdp_length : (float, float)
        Lengths [m] of the BHA, the second collar section and the HWDP.
    collar_share, hwdp_share, taper_share : float
        Share of strings with a second collar section, with HWDP, with two drill-pipe sizes
        (a string whose BHA allows one size only has one).
    lower_pipe_fraction : (float, float)
        The lower (smaller) drill pipe's share of the drill pipe's length [-].
    pipe_od : (float, float)
        Drill-pipe ODs [in] (the sizes of :data:`DRILL_PIPE` within it).
    pipe_below_bha : float
        The drill pipe's OD is at least this much below the BHA's [in].
    shear_modulus, density : (float, float)
        Steel of each section: G [Pa], rho [kg/m^3].
    mud_density : (float, float)
        [kg/m^3]; used by the softString model (gravity has no buoyancy).
    soft_string_share : float
        Share of wells with the softString normal-force model.
    J_TD : (float, float)
        Top-drive inertia [kg*m^2].
    kp_per_J : (float, float)
        The PI's kp / J_TD [1/s] (the speed loop's bandwidth).
    ki_per_kp : (float, float)
        The PI's ki / kp [1/s] (its zero).
    setpoint_time_constant : (float, float)
        [s].
    set_point : (float, float)
        Rotary speed set-point [rad/s].
    omega_c : (float, float)
        Stick-band half width [rad/s].
    k_t : (float, float)
        Distributed damping [1/s].
    mu_s, f_rat : (float, float)
        Static friction factor and mu_k / mu_s [-].
    """

    bit_depth: Range = (1000.0, 6000.0)
    deep_from: float = 3000.0
    shape_shares: Mapping[str, float] = field(default_factory=lambda: {
        "vertical": 0.25, "J": 0.25, "S": 0.25, "horizontal": 0.25})
    build_rate: Range = (1.0, 4.0)
    drop_rate: Range = (1.0, 3.0)
    j_inclination: Range = (15.0, 60.0)
    s_inclination: Range = (20.0, 60.0)
    lateral_inclination: Range = (85.0, 92.0)
    vertical_drift: Range = (0.5, 3.0)
    survey_extension: float = 0.10
    station_spacing: float = 30.0
    bha_length: Range = (60.0, 250.0)
    collar_length: Range = (50.0, 150.0)
    hwdp_length: Range = (50.0, 250.0)
    collar_share: float = 0.5
    hwdp_share: float = 0.5
    taper_share: float = 0.5
    lower_pipe_fraction: Range = (0.2, 0.6)
    pipe_od: Range = (3.5, 6.625)
    pipe_below_bha: float = 1.0
    shear_modulus: Range = (79e9, 81e9)
    density: Range = (7800.0, 7900.0)
    mud_density: Range = (1000.0, 2000.0)
    soft_string_share: float = 0.5
    J_TD: Range = (1500.0, 5000.0)
    kp_per_J: Range = (8.0, 16.0)
    ki_per_kp: Range = (1.5, 4.0)
    setpoint_time_constant: Range = (0.5, 3.0)
    set_point: Range = (40.0 * RPM, 150.0 * RPM)
    omega_c: Range = (5.0 * RPM, 20.0 * RPM)
    k_t: Range = (0.05, 0.15)
    mu_s: Range = (0.2, 0.83)
    f_rat: Range = (0.2, 0.65)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple):
                _check_range(f.name, value)
        shares = dict(self.shape_shares)
        if set(shares) != set(SHAPES) or any(not 0 <= v <= 1 for v in shares.values()) \
                or not math.isclose(sum(shares.values()), 1.0, abs_tol=1e-9):
            raise WellPriorError(f"shape_shares = {shares}: give {', '.join(SHAPES)} each in "
                                 "[0, 1], summing to 1")
        for name in ("collar_share", "hwdp_share", "taper_share", "soft_string_share"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise WellPriorError(f"{name} = {getattr(self, name)!r}: must lie in [0, 1]")
        if not (self.station_spacing > 0 and self.survey_extension >= 0 and self.deep_from > 0):
            raise WellPriorError(f"station_spacing = {self.station_spacing!r} m and deep_from = "
                                 f"{self.deep_from!r} m must be > 0, survey_extension = "
                                 f"{self.survey_extension!r} >= 0")
        if self.mud_density[1] >= self.density[0]:
            raise WellPriorError(f"mud_density up to {self.mud_density[1]:g} kg/m3 must stay "
                                 f"below the steel's density from {self.density[0]:g} kg/m3")
        if self.mu_s[1] > 1.0 or self.f_rat[1] > 1.0:
            raise WellPriorError(f"mu_s {self.mu_s} and f_rat {self.f_rat} must not exceed 1")
        if self.set_point[0] <= self.omega_c[1]:
            raise WellPriorError(f"set_point from {self.set_point[0] / RPM:g} rpm must exceed "
                                 f"omega_c up to {self.omega_c[1] / RPM:g} rpm")
        if not self.pipe_sizes(COLLAR_OD[0]):
            raise WellPriorError(f"pipe_od {self.pipe_od} in holds no drill-pipe size "
                                 f"{sorted(DRILL_PIPE)} at least {self.pipe_below_bha:g} in below "
                                 f"the smallest collar ({COLLAR_OD[0]:g} in)")
        bottom = self.bha_length[1] + self.collar_length[1] + self.hwdp_length[1]
        if bottom + MIN_LAST_LEG > self.bit_depth[0]:
            raise WellPriorError(f"bit_depth from {self.bit_depth[0]:g} m leaves less than "
                                 f"{MIN_LAST_LEG:g} m of drill pipe above the longest BHA, "
                                 f"collars and HWDP ({bottom:g} m)")
        self._check_geometry_fits()

    def _check_geometry_fits(self) -> None:
        """Every shape's curves fit above the shallowest bit at the steepest rates."""
        shallowest = self.bit_depth[0]
        need = {"J": 30.0 * self.j_inclination[1] / self.build_rate[1] + MIN_LAST_LEG,
                "horizontal": 30.0 * self.lateral_inclination[1] / self.build_rate[1]
                + MIN_LAST_LEG,
                "S": 30.0 * self.s_inclination[1] / self.build_rate[1]
                + 30.0 * S_LEAST_DROP / self.drop_rate[1] + 2 * MIN_LAST_LEG}
        for shape, length in need.items():
            if self.shape_shares[shape] > 0 and MIN_KICK_OFF + length > shallowest:
                raise WellPriorError(
                    f"bit_depth from {shallowest:g} m: a {shape} well needs {length:.0f} m below "
                    f"the kick-off at {MIN_KICK_OFF:g} m at the steepest rates (build_rate "
                    f"{list(self.build_rate)}, drop_rate {list(self.drop_rate)} deg/30 m)")
        if self.s_inclination[0] < S_LEAST_DROP:
            raise WellPriorError(f"s_inclination from {self.s_inclination[0]:g} deg: the S "
                                 f"well drops by at least {S_LEAST_DROP:g} deg, so start there")

    def pipe_sizes(self, bha_od: float) -> list[float]:
        """Drill-pipe ODs [in] within ``pipe_od`` and at least ``pipe_below_bha`` below
        ``bha_od`` [in]."""
        lo, hi = self.pipe_od
        return [od for od in DRILL_PIPE if lo <= od <= hi and od <= bha_od - self.pipe_below_bha]

    def depth_class(self, bit_depth: float) -> str:
        """``"shallow"`` or ``"deep"`` for a bit depth [m]."""
        return "deep" if bit_depth >= self.deep_from else "shallow"

    # ---- (de)serialisation ----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Every range, JSON-able (lists for the ranges)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else (dict(v) if isinstance(v, Mapping)
                                                                 else v)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "prior") -> "WellPrior":
        """A prior from :meth:`to_dict`'s form; keys not given keep their defaults.

        Raises
        ------
        WellPriorError
            An unknown key (with the known ones), a range that is not [low, high].
        """
        known = {f.name: f for f in dataclasses.fields(cls)}
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            if key not in known:
                raise WellPriorError(f"{where}: unknown key {key!r}; known: {', '.join(known)}")
            default = getattr(cls(), key)
            if isinstance(default, tuple):
                if not isinstance(value, (list, tuple)) or len(value) != 2:
                    raise WellPriorError(f"{where}.{key} = {value!r}: expected [low, high]")
                kwargs[key] = (float(value[0]), float(value[1]))
            elif isinstance(default, Mapping):
                kwargs[key] = {str(k): float(v) for k, v in dict(value).items()}
            elif isinstance(value, bool) or not isinstance(value, (int, float)):
                raise WellPriorError(f"{where}.{key} = {value!r}: expected a number")
            else:
                kwargs[key] = float(value)
        return cls(**kwargs)


def _check_range(name: str, value: Range) -> None:
    lo, hi = value
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
        raise WellPriorError(f"{name} = {list(value)}: need finite 0 <= low <= high")


@dataclass(frozen=True)
class DrawnWell:
    """One well drawn from a :class:`WellPrior` (SI units; the well file's values exactly).

    Attributes
    ----------
    name : str
        ``well_<index>`` (also the stem of its files' names).
    index, seed : int
        Its position in the sample and the sample's seed.
    shape : str
        ``vertical``, ``J``, ``S`` or ``horizontal``.
    trajectory, depth_class : str
        Its classes: ``vertical`` / ``deviated`` / ``horizontal``; ``shallow`` / ``deep``.
    bit_depth : float
        Measured depth of the bit [m].
    stations : tuple of (float, float, float)
        Survey stations: MD [m], inclination [deg], azimuth [deg].
    geometry : dict
        The survey's plan: kick-off [m], rates [deg/30 m], inclinations and azimuth [deg].
    sections : tuple of Section
        From the bit up (named as in the well file); the last runs to the surface.
    normal_force_model : str
        ``gravity`` or ``softString``.
    mud_density : float
        [kg/m^3]; written to the well file with softString only.
    omega_c, k_t, mu_s, f_rat : float
        [rad/s], [1/s], [-], [-]; mu_k = f_rat * mu_s.
    J_TD, kp, ki, setpoint_time_constant, set_point : float
        [kg*m^2], [N*m*s/rad], [N*m/rad], [s], [rad/s].
    """

    name: str
    index: int
    seed: int
    shape: str
    trajectory: str
    depth_class: str
    bit_depth: float
    stations: tuple[tuple[float, float, float], ...]
    geometry: dict[str, float]
    sections: tuple[Section, ...]
    normal_force_model: str
    mud_density: float
    omega_c: float
    k_t: float
    mu_s: float
    f_rat: float
    J_TD: float
    kp: float
    ki: float
    setpoint_time_constant: float
    set_point: float

    @property
    def mu_k(self) -> float:
        """Kinetic friction factor mu_k = f_rat * mu_s [-]."""
        return self.f_rat * self.mu_s

    @property
    def classes(self) -> dict[str, str]:
        """Its class labels: trajectory, depth, normal force."""
        return {"trajectory": self.trajectory, "depth": self.depth_class,
                "normal_force": self.normal_force_model}

    @property
    def survey_end(self) -> float:
        """MD of the survey's last station [m]."""
        return self.stations[-1][0]

    def to_dict(self) -> dict[str, Any]:
        """Every drawn value (JSON-able; the stations are in the survey file, not here)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
             if f.name not in ("stations", "sections")}
        d["sections"] = [dataclasses.asdict(s) for s in self.sections]
        d.update(mu_k=self.mu_k, classes=self.classes, survey_stations=len(self.stations),
                 survey_end=self.survey_end)
        return d


# ---- drawing ------------------------------------------------------------------------------
def sample(n: int, seed: int = 0, prior: WellPrior | None = None) -> list[DrawnWell]:
    """``n`` wells drawn from ``prior`` (default :class:`WellPrior`) with ``seed``.

    Well ``i`` depends only on (seed, i) and the prior: ``sample(10, s)[:5] == sample(5, s)``.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise WellPriorError(f"n = {n!r}: draw at least 1 well")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise WellPriorError(f"seed = {seed!r}: must be a non-negative integer")
    prior = prior or WellPrior()
    width = max(4, len(str(n - 1)))
    return [draw_well(prior, seed, i, f"well_{i:0{width}d}") for i in range(n)]


def draw_well(prior: WellPrior, seed: int, index: int, name: str) -> DrawnWell:
    """Well ``index`` of seed ``seed`` (see :func:`sample`)."""
    rng = {g: np.random.default_rng([seed, index, k]) for k, g in enumerate(GROUPS)}
    geo = rng["geometry"]
    bit_depth = _uniform(geo, prior.bit_depth, 0.1)
    shape = str(geo.choice(list(SHAPES), p=[prior.shape_shares[s] for s in SHAPES]))
    legs, geometry = _plan(shape, bit_depth, prior, geo)
    stations = _stations(legs, bit_depth * (1.0 + prior.survey_extension), prior.station_spacing)
    mud, friction = rng["mud"], rng["friction"]
    model = "softString" if mud.random() < prior.soft_string_share else "gravity"
    mu_s = _uniform(friction, prior.mu_s, 1e-4)
    return DrawnWell(
        name=name, index=index, seed=seed, shape=shape, trajectory=SHAPES[shape],
        depth_class=prior.depth_class(bit_depth), bit_depth=bit_depth, stations=stations,
        geometry=geometry, sections=_string(prior, bit_depth, rng["string"]),
        normal_force_model=model, mud_density=_uniform(mud, prior.mud_density, 1.0),
        omega_c=_uniform(friction, _in(prior.omega_c, RPM), 0.1) * RPM,
        k_t=_uniform(friction, prior.k_t, 1e-3), mu_s=mu_s,
        f_rat=_uniform(friction, prior.f_rat, 1e-4), **_top_drive(prior, rng["top_drive"]))


def _uniform(rng: np.random.Generator, bounds: Range, step: float) -> float:
    """A uniform draw in ``bounds`` rounded to a multiple of ``step`` (kept within bounds)."""
    lo, hi = bounds
    x = round(float(rng.uniform(lo, hi)) / step) * step
    return float(min(max(round(x, 10), lo), hi))


def _in(bounds: Range, unit: float) -> Range:
    return bounds[0] / unit, bounds[1] / unit


def _top_drive(prior: WellPrior, rng: np.random.Generator) -> dict[str, float]:
    J = _uniform(rng, prior.J_TD, 10.0)
    kp = round(J * float(rng.uniform(*prior.kp_per_J)), -2)
    ki = round(kp * float(rng.uniform(*prior.ki_per_kp)), -2)
    return {"J_TD": J, "kp": float(kp), "ki": float(ki),
            "setpoint_time_constant": _uniform(rng, prior.setpoint_time_constant, 0.1),
            "set_point": _uniform(rng, _in(prior.set_point, RPM), 0.1) * RPM}


# ---- the survey ---------------------------------------------------------------------------
#: One leg of a survey plan: (length [m], inclination at its end [deg], azimuth at its end
#: [deg]); inclination and azimuth change linearly along it.
Leg = tuple[float, float, float]


def _plan(shape: str, bit_depth: float, prior: WellPrior,
          rng: np.random.Generator) -> tuple[list[Leg], dict[str, float]]:
    """The legs from the surface (the last one open-ended) and the plan's numbers."""
    azimuth = round(float(rng.uniform(0.0, 360.0)), 1)
    if shape == "vertical":
        return _vertical(bit_depth, prior, rng, azimuth)
    if shape == "S":
        return _s_shaped(bit_depth, prior, rng, azimuth)
    inclination_range = prior.j_inclination if shape == "J" else prior.lateral_inclination
    inc = _uniform(rng, inclination_range, 0.1)
    room = bit_depth - MIN_KICK_OFF - MIN_LAST_LEG
    build = _rate_that_fits(rng, prior.build_rate, inc, room)
    curve = 30.0 * inc / build
    kick_extra, last_extra = rng.dirichlet([1.0, 1.0]) * (room - curve)
    kick_off = round(MIN_KICK_OFF + float(kick_extra), 1)
    legs = [(kick_off, 0.0, azimuth), (curve, inc, azimuth), (math.inf, inc, azimuth)]
    key = "hold_inclination" if shape == "J" else "lateral_inclination"
    return legs, {"azimuth": azimuth, "kick_off": kick_off, "build_rate": build, key: inc,
                  "end_of_build": kick_off + curve}


def _rate_that_fits(rng: np.random.Generator, bounds: Range, angle: float, room: float) -> float:
    """A rate [deg/30 m] uniform within ``bounds`` and steep enough for ``angle`` [deg] to
    turn within ``room`` [m] (the prior's check makes that possible)."""
    lo = max(bounds[0], 30.0 * angle / room)
    return float(rng.uniform(lo, max(lo, bounds[1])))


def _s_shaped(bit_depth: float, prior: WellPrior, rng: np.random.Generator,
              azimuth: float) -> tuple[list[Leg], dict[str, float]]:
    """Build to inc_1, hold, drop to inc_2 <= inc_1 - 10 deg, hold (the bit in the last)."""
    inc1 = _uniform(rng, prior.s_inclination, 0.1)
    room = bit_depth - MIN_KICK_OFF - 2 * MIN_LAST_LEG
    # the drop must fit beside the steepest build: at most this many degrees
    most_drop = (room - 30.0 * inc1 / prior.build_rate[1]) * prior.drop_rate[1] / 30.0
    inc2 = _uniform(rng, (max(0.0, inc1 - most_drop), inc1 - S_LEAST_DROP), 0.1)
    drop_angle = inc1 - inc2
    build = _rate_that_fits(rng, prior.build_rate, inc1,
                            room - 30.0 * drop_angle / prior.drop_rate[1])
    drop = _rate_that_fits(rng, prior.drop_rate, drop_angle, room - 30.0 * inc1 / build)
    curves = 30.0 * inc1 / build + 30.0 * drop_angle / drop
    kick_extra, hold_extra, _ = rng.dirichlet([1.0, 1.0, 1.0]) * max(0.0, room - curves)
    kick_off = round(MIN_KICK_OFF + float(kick_extra), 1)
    hold = MIN_LAST_LEG + float(hold_extra)
    legs = [(kick_off, 0.0, azimuth), (30.0 * inc1 / build, inc1, azimuth), (hold, inc1, azimuth),
            (30.0 * drop_angle / drop, inc2, azimuth), (math.inf, inc2, azimuth)]
    return legs, {"azimuth": azimuth, "kick_off": kick_off, "build_rate": build,
                  "hold_inclination": inc1, "drop_rate": drop, "final_inclination": inc2,
                  "start_of_drop": kick_off + 30.0 * inc1 / build + hold,
                  "end_of_drop": kick_off + curves + hold}


def _vertical(bit_depth: float, prior: WellPrior, rng: np.random.Generator,
              azimuth: float) -> tuple[list[Leg], dict[str, float]]:
    """Drift: every 300 m an inclination within the drift, the azimuth wandering by N(0, 40
    deg); the last leg holds the last direction."""
    drift = _uniform(rng, prior.vertical_drift, 0.1)
    legs: list[Leg] = []
    azi = azimuth
    for _ in range(math.ceil(bit_depth * (1 + prior.survey_extension) / 300.0)):
        legs.append((300.0, round(float(rng.uniform(0.0, drift)), 2), round(azi, 1)))
        azi = (azi + float(rng.normal(0.0, 40.0))) % 360.0
    legs.append((math.inf, legs[-1][1], legs[-1][2]))
    return legs, {"azimuth": azimuth, "max_drift": drift}


def _stations(legs: Sequence[Leg], end: float, spacing: float) -> tuple[tuple[float, float,
                                                                             float], ...]:
    """Stations every ``spacing`` m and at every leg's end, from MD 0 to ``end`` (at least)."""
    last = math.ceil(end / spacing - 1e-9) * spacing
    ends = np.cumsum([length for length, _, _ in legs])
    mds = sorted({*(round(float(x), 2) for x in np.arange(0.0, last + spacing / 2, spacing)),
                  *(round(float(x), 2) for x in ends if x < last)})
    return tuple((md, *_direction(legs, md)) for md in mds)


def _direction(legs: Sequence[Leg], md: float) -> tuple[float, float]:
    """(inclination, azimuth) [deg] at ``md`` [m]: each changes linearly along its leg (the
    azimuth the short way round); rounded to 1e-4 deg."""
    top, inc, azi = 0.0, 0.0, legs[0][2]
    for length, inc_end, azi_end in legs:
        if not math.isfinite(length):  # the open-ended last leg holds its direction
            return round(inc_end, 4), round(azi_end % 360.0, 4)
        if md <= top + length:
            f = (md - top) / length
            turn = (azi_end - azi + 180.0) % 360.0 - 180.0
            return round(inc + f * (inc_end - inc), 4), round((azi + f * turn) % 360.0, 4)
        top, inc, azi = top + length, inc_end, azi_end
    raise AssertionError("the last leg is open-ended")


# ---- the string ---------------------------------------------------------------------------
def _steel(rng: np.random.Generator, prior: WellPrior) -> dict[str, float]:
    return {"G": _uniform(rng, prior.shear_modulus, 1e8), "rho": _uniform(rng, prior.density, 1.0)}


def _string(prior: WellPrior, bit_depth: float, rng: np.random.Generator) -> tuple[Section, ...]:
    """From the bit up: BHA, [collars], [HWDP], [lower drill pipe], drill pipe."""
    bha_od = float(rng.choice(COLLAR_OD))
    out = [Section("BHA", _uniform(rng, prior.bha_length, 0.1), bha_od * INCH,
                   float(rng.choice(COLLAR_ID)) * INCH, **_steel(rng, prior))]
    if rng.random() < prior.collar_share:
        od = float(rng.choice([c for c in COLLAR_OD if c <= bha_od]))
        out.append(Section("collars", _uniform(rng, prior.collar_length, 0.1), od * INCH,
                           float(rng.choice(COLLAR_ID)) * INCH, **_steel(rng, prior)))
    sizes = prior.pipe_sizes(bha_od)
    tapered = len(sizes) > 1 and rng.random() < prior.taper_share
    top_od = float(rng.choice(sizes[1:] if tapered else sizes))
    lower_od = float(rng.choice([s for s in sizes if s < top_od])) if tapered else top_od
    if rng.random() < prior.hwdp_share:
        out.append(Section("HWDP", _uniform(rng, prior.hwdp_length, 0.1), lower_od * INCH,
                           HWDP[lower_od] * INCH, **_steel(rng, prior)))
    if tapered:
        pipe = bit_depth - sum(s.length for s in out)
        length = round(pipe * float(rng.uniform(*prior.lower_pipe_fraction)), 1)
        out.append(_pipe(f"DP {lower_od:g} in", length, lower_od, rng, prior))
    below = sum(s.length for s in out)
    out.append(_pipe(f"DP {top_od:g} in", round(bit_depth - below, 6), top_od, rng, prior))
    return tuple(out)


def _pipe(name: str, length: float, od: float, rng: np.random.Generator,
          prior: WellPrior) -> Section:
    return Section(name, length, od * INCH, float(rng.choice(DRILL_PIPE[od])) * INCH,
                   **_steel(rng, prior))


# ---- files --------------------------------------------------------------------------------
def well_toml(well: DrawnWell, survey: str) -> str:
    """The well file of ``well`` (docs/well-file.md); ``survey`` is its survey's file name."""
    c = well.classes
    lines = [f"# Drawn from the prior of wells (harness/well_prior.py, docs/well-prior.md): "
             f"seed {well.seed}, index {well.index}.",
             f"name = {json.dumps(well.name)}",
             f"description = {json.dumps(_description(well))}",
             f"bit_depth = {well.bit_depth!r}  # m ({c['depth']})",
             f"survey = {json.dumps(survey)}",
             "", "[normal_force]", f"model = {json.dumps(well.normal_force_model)}"]
    if well.normal_force_model == "softString":
        lines.append(f"mud_density = {well.mud_density!r}  # kg/m3")
    lines += ["", "[friction]",
              f"omega_c = {well.omega_c!r}  # rad/s ({well.omega_c / RPM:.1f} rpm)",
              f"k_t = {well.k_t!r}  # 1/s", f"mu_s = {well.mu_s!r}",
              f"mu_k = {well.mu_k!r}  # f_rat {well.f_rat!r}",
              "", "[top_drive]", f"J = {well.J_TD!r}  # kg m2", f"kp = {well.kp!r}  # N m s/rad",
              f"ki = {well.ki!r}  # N m/rad",
              f"setpoint_time_constant = {well.setpoint_time_constant!r}  # s",
              f"set_point = {well.set_point!r}  # rad/s ({well.set_point / RPM:.1f} rpm)"]
    for k, s in enumerate(well.sections):
        lines += ["", "[[section]]", f"name = {json.dumps(s.name)}"]
        if k < len(well.sections) - 1:
            lines.append(f"length = {s.length!r}  # m")
        lines += [f"od = {s.od!r}  # m ({s.od / INCH:g} in)",
                  f"id = {s.id!r}  # m ({s.id / INCH:g} in)",
                  f"G = {s.G!r}  # Pa", f"rho = {s.rho!r}  # kg/m3"]
    return "\n".join(lines) + "\n"


def _description(well: DrawnWell) -> str:
    g = well.geometry
    path = {"vertical": f"vertical, drift up to {g.get('max_drift', 0):g} deg",
            "J": f"J: kick-off {g.get('kick_off', 0):g} m, build {g.get('build_rate', 0):.2f} "
                 f"deg/30 m to {g.get('hold_inclination', 0):g} deg",
            "S": f"S: kick-off {g.get('kick_off', 0):g} m, build to "
                 f"{g.get('hold_inclination', 0):g} deg, drop to "
                 f"{g.get('final_inclination', 0):g} deg",
            "horizontal": f"horizontal: kick-off {g.get('kick_off', 0):g} m, build "
                          f"{g.get('build_rate', 0):.2f} deg/30 m to a lateral at "
                          f"{g.get('lateral_inclination', 0):g} deg"}[well.shape]
    string = ", ".join(s.name for s in well.sections)
    return f"{path}; {string}; {well.normal_force_model}; {well.depth_class}"


def survey_csv(well: DrawnWell) -> str:
    """The survey file of ``well``: one header line, MD [m], inclination [deg], azimuth [deg]."""
    lines = [f"# {well.name}: {well.shape} survey drawn from the prior of wells (seed "
             f"{well.seed}); minimum curvature between stations.", "MD,inclination,azimuth"]
    lines += [f"{md!r},{inc!r},{azi!r}" for md, inc, azi in well.stations]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class WellSample:
    """Drawn wells written to a folder.

    Attributes
    ----------
    folder : Path
        Where the files are.
    wells : list of DrawnWell
        What was drawn, in order.
    files : list of Path
        The well files (``well_XXXX.toml``), in order; each has its ``survey_XXXX.csv``.
    index : Path
        ``index.json``: the prior, the seed and every well's parameters and classes.
    """

    folder: Path
    wells: list[DrawnWell]
    files: list[Path]
    index: Path


def write_sample(n: int, out_dir: str | os.PathLike, seed: int = 0,
                 prior: WellPrior | None = None) -> WellSample:
    """Draw ``n`` wells (:func:`sample`) and write them into ``out_dir``: ``well_XXXX.toml``,
    ``survey_XXXX.csv`` and ``index.json``. A file that already holds the same text is left
    alone (writing the same sample twice changes nothing)."""
    prior = prior or WellPrior()
    wells = sample(n, seed, prior)
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    files = []
    entries = []
    for w in wells:
        survey = "survey_" + w.name.removeprefix("well_") + ".csv"
        _write_text(folder / survey, survey_csv(w))
        files.append(_write_text(folder / f"{w.name}.toml", well_toml(w, survey)))
        entries.append({"file": files[-1].name, "survey": survey, **w.to_dict()})
    index = {"n": n, "seed": seed, "prior": prior.to_dict(),
             "shares": class_shares(wells), "wells": entries}
    path = _write_text(folder / "index.json", to_json(index, indent=1, sort_keys=True) + "\n")
    return WellSample(folder=folder, wells=wells, files=files, index=path)


def class_shares(wells: Sequence[DrawnWell]) -> dict[str, dict[str, int]]:
    """How many wells of each class: {"trajectory": {"vertical": k, ...}, "depth": ...,
    "normal_force": ..., "shape": ...}."""
    labels = {"trajectory": TRAJECTORY_CLASSES, "depth": DEPTH_CLASSES,
              "normal_force": NORMAL_FORCE_MODELS, "shape": tuple(SHAPES)}
    out: dict[str, dict[str, int]] = {k: {v: 0 for v in vs} for k, vs in labels.items()}
    for w in wells:
        for k, v in {**w.classes, "shape": w.shape}.items():
            out[k][v] += 1
    return out


def _write_text(path: Path, text: str) -> Path:
    if path.is_file() and path.read_text() == text:
        return path
    return atomic_write_bytes(path, lambda f: f.write(text.encode()))


__all__ = ["COLLAR_ID", "COLLAR_OD", "DRILL_PIPE", "DrawnWell", "HWDP", "INCH", "SHAPES",
           "WellPrior", "WellPriorError", "WellSample", "class_shares", "draw_well", "sample",
           "survey_csv", "well_toml", "write_sample"]
