"""String geometry, well survey and side-force profile, computed in Python from FMU parameters.

This mirrors what ``DrillString.fmu`` does when it builds its string (docs/model.md,
docs/design.md section 2), so an estimator can use the same well/string metadata the record carries:

- :class:`Section`: one section of the string (length, diameters, shear modulus, density) and
  its derived properties (polar moment J, area A, wave speed c, impedance Z, contact radius r_o).
- :class:`Survey`: stations (MD, inclination, azimuth) interpolated by minimum curvature.
- :class:`Well`: the sections top to bottom (pipe, ``midSection[k]`` for k <= nMidSections,
  BHA; pipe length = bitDepth minus the sections below it), the survey and the normal-force
  model. It gives the normal force per metre F_N(md), the side-force torque density
  r_o*F_N(md), its cumulative integral from the surface, steady-rotation torques and the mean
  inclination of the drill pipe.

Units are SI throughout: m, rad, Pa, kg/m^3, N/m, N*m. The survey file is read as the FMU reads
it: ``MD [m], inclination [deg], azimuth [deg]`` per line, ``#`` comments, one header line; a
relative path is looked up in the FMU's resources (``fmu_src/resources``, package data
``harness/resources``) first, then from the working directory; an empty name means the
built-in Well B survey, the stations of ``fmu_src/resources/WellB.csv``.

Normal-force models (``normalForceModel``):

- ``gravity``: F_N = g*rho*A*sin(inc) (no buoyancy, no tension; the authors' choice).
- ``softString`` (Johancsik): F_N = sqrt((T*dazi/ds*sin(inc))^2 + (T*dinc/ds - w*sin(inc))^2)
  with buoyed weight per metre w = g*A*(rho - mudDensity) and the tension T integrated from
  T = 0 at the bit (off bottom) up the string, dT/ds = -w*cos(inc).
"""

from __future__ import annotations

import importlib.resources
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .survey_file import INC_MAX, INC_MIN, MD_MIN, read_survey
from .units import GRAVITY

#: DrillString.fmu's resources folder as package data (harness/resources links to the
#: fmu_src/resources files the FMU ships): the survey files, Well B's among them.
RESOURCES = Path(str(importlib.resources.files("harness") / "resources"))
#: The file of the built-in survey "Well B" (the stations the FMU's built-in table is made from).
WELLB_FILE = "WellB.csv"
NORMAL_FORCE_MODELS = ("gravity", "softString")
MAX_MID_SECTIONS = 6
#: The FMU parameters of one string section: ``<section>.<field>`` (m, m, m, Pa, kg/m^3).
SECTION_FIELDS = ("length", "od", "id", "G", "rho")
#: DrillString.fmu's synchronisation step [s], which its solver step divides evenly
#: (MODEL_SYNC_STEP, fmu_src/models/model_common.h).
FMU_SYNC_STEP = 0.01
#: The node counts DrillString.fmu's grid may have (DS_MIN_NODES, DS_MAX_NODES of
#: fmu_src/core/drillstring.h) and the most solver steps per synchronisation step.
FMU_MIN_NODES, FMU_MAX_NODES, FMU_MAX_STEPS_PER_SYNC = 16, 400_000, 1_000_000


@dataclass(frozen=True)
class Section:
    """One section of the drill string.

    Attributes
    ----------
    name : str
        ``"pipe"``, ``"midSection[k]"`` or ``"bha"``.
    length : float
        Section length [m].
    od, id : float
        Outer and inner diameter [m].
    G : float
        Shear modulus [Pa].
    rho : float
        Density [kg/m^3].
    """

    name: str
    length: float
    od: float
    id: float
    G: float
    rho: float

    def __post_init__(self) -> None:
        for attr in ("length", "od", "G", "rho"):
            v = getattr(self, attr)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{self.name}.{attr} = {v} must be finite and > 0")
        if not (math.isfinite(self.id) and 0 <= self.id < self.od):
            raise ValueError(f"{self.name}.id = {self.id} m must be in [0, od = {self.od} m)")

    @property
    def J(self) -> float:
        """Polar moment of area pi/32*(OD^4 - ID^4) [m^4]."""
        return math.pi / 32.0 * (self.od**4 - self.id**4)

    @property
    def A(self) -> float:
        """Cross-section area pi/4*(OD^2 - ID^2) [m^2]."""
        return math.pi / 4.0 * (self.od**2 - self.id**2)

    @property
    def c(self) -> float:
        """Torsional wave speed sqrt(G/rho) [m/s]."""
        return math.sqrt(self.G / self.rho)

    @property
    def Z(self) -> float:
        """Torsional impedance J*sqrt(G*rho) [N*m*s]."""
        return self.J * math.sqrt(self.G * self.rho)

    @property
    def r_o(self) -> float:
        """Contact radius OD/2 [m]."""
        return self.od / 2.0

    @property
    def inertia_per_length(self) -> float:
        """Rotational inertia per metre rho*J [kg*m]."""
        return self.rho * self.J

    @property
    def travel_time(self) -> float:
        """Time a torsional wave takes to cross the section, length/c [s]."""
        return self.length / self.c


@dataclass(frozen=True)
class SurveyPoint:
    """Direction of the well path at measured depths (arrays of one shape).

    Attributes
    ----------
    inc, azi : ndarray
        Inclination (0 = vertical) and azimuth [rad].
    dinc_ds : ndarray
        d(inc)/d(MD) [rad/m].
    dazi_ds_sin_inc : ndarray
        d(azi)/d(MD) * sin(inc) [rad/m] (finite at inc = 0).
    """

    inc: np.ndarray
    azi: np.ndarray
    dinc_ds: np.ndarray
    dazi_ds_sin_inc: np.ndarray


@dataclass(frozen=True)
class Survey:
    """Survey stations and minimum-curvature interpolation (as ``fmu_src/core/survey.c``).

    Attributes
    ----------
    md : ndarray
        Measured depth of the stations [m], strictly increasing.
    inc, azi : ndarray
        Inclination and azimuth at the stations [rad].
    source : str
        Where the stations came from (file path or ``"built-in Well B"``).
    """

    md: np.ndarray
    inc: np.ndarray
    azi: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        md, inc, azi = (np.asarray(x, dtype=float) for x in (self.md, self.inc, self.azi))
        if md.ndim != 1 or md.size < 2 or inc.shape != md.shape or azi.shape != md.shape:
            raise ValueError("a survey needs at least 2 stations with md, inc and azi each")
        if not np.all(np.isfinite(md)) or not np.all(np.isfinite(inc)) or not np.all(np.isfinite(azi)):
            raise ValueError(f"survey {self.source}: values must be finite")
        if np.any(np.diff(md) <= 0):
            raise ValueError(f"survey {self.source}: MD must increase strictly")
        if md[0] < MD_MIN:
            raise ValueError(f"survey {self.source}: MD {md[0]:g} m is below the minimum "
                             f"{MD_MIN:g}")
        low, high = np.radians(INC_MIN), np.radians(INC_MAX)
        outside = np.flatnonzero((inc < low - 1e-12) | (inc > high + 1e-12))
        if outside.size:
            raise ValueError(f"survey {self.source}: inclination {np.degrees(inc[outside[0]]):g} "
                             f"deg at MD {md[outside[0]]:g} m is outside [{INC_MIN:g}, "
                             f"{INC_MAX:g}]")
        object.__setattr__(self, "md", md)
        object.__setattr__(self, "inc", inc)
        object.__setattr__(self, "azi", azi)

    @classmethod
    def from_stations(cls, stations: Sequence[Sequence[float]], source: str = "") -> "Survey":
        """From rows ``(MD [m], inclination [deg], azimuth [deg])``."""
        a = np.asarray(stations, dtype=float)
        if a.ndim != 2 or a.shape[1] != 3:
            raise ValueError(f"survey {source}: expected rows of 3 numbers (MD, inc, azi)")
        return cls(a[:, 0], np.radians(a[:, 1]), np.radians(a[:, 2]), source)

    @classmethod
    def wellb(cls) -> "Survey":
        """The FMU's built-in reference survey Well B."""
        survey = cls.from_csv(RESOURCES / WELLB_FILE)
        return cls(survey.md, survey.inc, survey.azi, "built-in Well B")

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> "Survey":
        """Read a survey CSV by the FMU's rules and limits (:mod:`harness.survey_file`: ``#``
        comments, one header line whose units must be m and deg, 3 decimal numbers a line,
        MD >= 0 and increasing, inclination in [0, 180] deg)."""
        return cls.from_stations(read_survey(path), str(path))

    @classmethod
    def from_name(cls, survey_file: str) -> "Survey":
        """The survey a ``surveyFile`` value names ('' = built-in Well B), resolved as the FMU does."""
        if not survey_file:
            return cls.wellb()
        p = Path(survey_file)
        if not p.is_absolute() and (RESOURCES / p).is_file():
            return cls.from_csv(RESOURCES / p)
        if not p.is_file():
            raise FileNotFoundError(f"surveyFile: cannot open '{survey_file}'")
        return cls.from_csv(p)

    def evaluate(self, md: np.ndarray | float) -> SurveyPoint:
        """Direction at measured depth(s) ``md`` [m] by minimum curvature.

        Between two stations the tangent turns at a constant rate about a fixed axis; above the
        first station its direction holds. ``md`` must not exceed the last station.
        """
        md = np.asarray(md, dtype=float)
        if np.any(md > self.md[-1] * (1 + 1e-12)):
            raise ValueError(f"survey {self.source} ends at MD {self.md[-1]} m, above MD {md.max()} m")
        lo = np.clip(np.searchsorted(self.md, md, side="right") - 1, 0, self.md.size - 2)
        hi = lo + 1
        t1 = _tangent(self.inc[lo], self.azi[lo])
        t2 = _tangent(self.inc[hi], self.azi[hi])
        dmd = self.md[hi] - self.md[lo]
        f = np.clip((md - self.md[lo]) / dmd, 0.0, None)
        dot = np.clip(np.sum(t1 * t2, axis=0), -1.0, 1.0)
        beta = np.arccos(dot)
        straight = beta < 1e-12
        sb = np.where(straight, 1.0, np.sin(beta))
        bs = np.where(straight, 0.0, beta)
        w1 = np.where(straight, 1.0, np.sin((1.0 - f) * bs) / sb)
        w2 = np.where(straight, 0.0, np.sin(f * bs) / sb)
        d1 = np.where(straight, 0.0, -np.cos((1.0 - f) * bs) * bs / (sb * dmd))
        d2 = np.where(straight, 0.0, np.cos(f * bs) * bs / (sb * dmd))
        t = w1 * t1 + w2 * t2
        dt = d1 * t1 + d2 * t2
        above = md <= self.md[0]
        t0 = _tangent(self.inc[0], self.azi[0]).reshape((3,) + (1,) * md.ndim)
        t = np.where(above, t0 * np.ones_like(md), t)
        dt = np.where(above, 0.0, dt)
        h = np.hypot(t[0], t[1])
        inc = np.arctan2(h, t[2])
        vertical = h <= 1e-12
        hs = np.where(vertical, 1.0, h)
        azi = np.where(vertical, self.azi[lo], np.arctan2(t[1], t[0]))
        dsin = (t[0] * dt[0] + t[1] * dt[1]) / hs
        dinc = np.where(vertical, np.hypot(dt[0], dt[1]), np.cos(inc) * dsin - np.sin(inc) * dt[2])
        dazi = np.where(vertical, 0.0, (t[0] * dt[1] - t[1] * dt[0]) / hs)
        azi = np.where(above, self.azi[0], azi)
        return SurveyPoint(inc=inc, azi=azi, dinc_ds=dinc, dazi_ds_sin_inc=dazi)

    def inclination(self, md: np.ndarray | float) -> np.ndarray:
        """Inclination at measured depth(s) ``md`` [rad]."""
        return self.evaluate(md).inc

    def position(self, md: np.ndarray | float) -> np.ndarray:
        """Position of the well path at measured depth(s) ``md`` [m]: rows north, east and true
        vertical depth (down), from the surface at MD 0.

        Exact for the minimum-curvature path of :meth:`evaluate`: between two stations the
        tangent turns at a constant rate in one plane, so the position is the closed-form
        integral of the tangent; above the first station the path is straight.
        """
        md = np.asarray(md, dtype=float)
        if np.any(md > self.md[-1] * (1 + 1e-12)) or np.any(md < 0):
            raise ValueError(f"survey {self.source}: MD must lie in [0, {self.md[-1]}] m")
        t = _tangent(self.inc, self.azi)
        t1, t2, dmd = t[:, :-1], t[:, 1:], np.diff(self.md)
        # the turn angle between stations; 2*asin(chord/2) keeps its precision when small
        beta = 2.0 * np.arcsin(np.clip(np.linalg.norm(t2 - t1, axis=0) / 2.0, 0.0, 1.0))

        def advance(lo: np.ndarray, f: np.ndarray) -> np.ndarray:
            """Displacement from station lo to the fraction f of the way to lo + 1 [m]."""
            b, a1, a2, d = beta[lo], t1[:, lo], t2[:, lo], dmd[lo]
            small = b < 1e-6
            bs = np.where(small, 1.0, b)
            # (cos((1-f)b) - cos b)/(b sin b) and (1 - cos(f b))/(b sin b), written with sines
            # (no cancellation); their limits for b -> 0 are (2-f)f/2 and f^2/2
            c1 = np.where(small, (2.0 - f) * f / 2.0,
                          2.0 * np.sin((2.0 - f) * bs / 2.0) * np.sin(f * bs / 2.0) / (bs * np.sin(bs)))
            c2 = np.where(small, f * f / 2.0, 2.0 * np.sin(f * bs / 2.0) ** 2 / (bs * np.sin(bs)))
            return d * (c1 * a1 + c2 * a2)

        n = self.md.size - 1
        stations = np.concatenate(
            [(self.md[0] * t[:, 0])[:, None], advance(np.arange(n), np.ones(n))], axis=1)
        stations = np.cumsum(stations, axis=1)
        lo = np.clip(np.searchsorted(self.md, md, side="right") - 1, 0, n - 1)
        f = np.clip((md - self.md[lo]) / dmd[lo], 0.0, 1.0)
        out = stations[:, lo] + advance(lo, f)
        above = md < self.md[0]
        return np.where(above, md * t[:, :1].reshape((3,) + (1,) * md.ndim), out)


def well_parameter_names(get: Callable[[str], Any] | Mapping[str, Any]) -> list[str]:
    """The parameters :meth:`Well.from_parameters` reads from ``get`` (a mapping, or a function
    such as ``Record.parameter`` that raises KeyError for a name it does not hold).

    Which sections and whether the mud density count follows ``nMidSections`` and
    ``normalForceModel`` when ``get`` has them (none and gravity when it has not).
    """
    fetch: Callable[[str], Any] = get.__getitem__ if isinstance(get, Mapping) else get

    def value(name: str, default: Any) -> Any:
        try:
            return fetch(name)
        except KeyError:
            return default

    try:
        n_mid = int(value("nMidSections", 0))
    except (TypeError, ValueError):
        n_mid = 0
    model = value("normalForceModel", "gravity")
    if isinstance(model, (int, np.integer)) and 0 <= int(model) < len(NORMAL_FORCE_MODELS):
        model = NORMAL_FORCE_MODELS[int(model)]
    names = ["bitDepth", "nMidSections", "normalForceModel", "surveyFile"]
    names += [f"pipe.{k}" for k in ("od", "id", "G", "rho")]
    for prefix in [f"midSection[{k}]" for k in range(1, max(0, n_mid) + 1)] + ["bha"]:
        names += [f"{prefix}.{k}" for k in ("length", "od", "id", "G", "rho")]
    if model == "softString":
        names.append("mudDensity")
    return names


def _tangent(inc: np.ndarray | float, azi: np.ndarray | float) -> np.ndarray:
    inc = np.asarray(inc, dtype=float)
    azi = np.asarray(azi, dtype=float)
    return np.stack([np.sin(inc) * np.cos(azi), np.sin(inc) * np.sin(azi), np.cos(inc)])


@dataclass(frozen=True)
class SideForceProfile:
    """The side-force torque density on a fine grid, and its integral from the surface.

    Attributes
    ----------
    md : ndarray
        Grid of measured depths [m] from 0 to the bit (section ends and survey stations are
        grid points; each section end appears twice, once per side).
    fn : ndarray
        Normal force per metre F_N at ``md`` [N/m].
    torque_density : ndarray
        r_o*F_N at ``md`` [N*m/m] (the Coulomb torque per metre per unit friction factor).
    cumulative : ndarray
        Integral of r_o*F_N from the surface to ``md`` [N*m] (trapezoid on the grid).
    """

    md: np.ndarray
    fn: np.ndarray
    torque_density: np.ndarray
    cumulative: np.ndarray

    def integral(self, md: np.ndarray | float) -> np.ndarray:
        """Integral of r_o*F_N from the surface to ``md`` [N*m] (linear between grid points)."""
        md_u, idx = np.unique(self.md, return_index=True)
        # Section ends appear twice with the same cumulative value: keep one.
        return np.interp(md, md_u, self.cumulative[idx])

    @property
    def total(self) -> float:
        """Integral of r_o*F_N over the whole string [N*m]."""
        return float(self.cumulative[-1])


@dataclass(frozen=True)
class Well:
    """A drill string in a surveyed well: what an estimator may know about the rig.

    Attributes
    ----------
    sections : tuple of Section
        Top to bottom: drill pipe, intermediate sections, BHA.
    survey : Survey
        The well path.
    normal_force_model : str
        ``"gravity"`` or ``"softString"``.
    mud_density : float
        Mud density [kg/m^3] (buoyancy in the softString model only; NaN when built from
        parameters with the gravity model, which does not use it).
    grid_step : float
        Largest step of the fine grid used for integrals along the string [m].
    """

    sections: tuple[Section, ...]
    survey: Survey
    normal_force_model: str = "gravity"
    mud_density: float = 1200.0
    grid_step: float = 0.5
    _profile: list = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.sections:
            raise ValueError("a well needs at least one section")
        object.__setattr__(self, "sections", tuple(self.sections))
        if self.normal_force_model not in NORMAL_FORCE_MODELS:
            raise ValueError(f"normalForceModel '{self.normal_force_model}' is not one of "
                             f"{NORMAL_FORCE_MODELS}")
        if self.normal_force_model == "softString":
            for s in self.sections:
                if self.mud_density >= s.rho:
                    raise ValueError(f"mudDensity {self.mud_density} kg/m3 must be below "
                                     f"{s.name}.rho = {s.rho} kg/m3")
        if self.survey.md[-1] < self.length * (1 - 1e-12):
            raise ValueError(f"the survey ends at MD {self.survey.md[-1]} m, above the bit at "
                             f"MD {self.length} m; it must reach the bit")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_parameters(cls, get: Callable[[str], Any] | Mapping[str, Any],
                        grid_step: float = 0.5) -> "Well":
        """Build from FMU parameter values (SI units).

        ``get`` is a mapping name -> value or a function such as ``Record.parameter``. Used:
        ``bitDepth``, ``pipe.{od,id,G,rho}``, ``nMidSections``,
        ``midSection[k].{length,od,id,G,rho}`` for k <= nMidSections,
        ``bha.{length,od,id,G,rho}``, ``normalForceModel`` (name or 0/1), ``mudDensity`` (softString only),
        ``surveyFile``.
        """
        fetch: Callable[[str], Any] = get.__getitem__ if isinstance(get, Mapping) else get

        def section(prefix: str, length: float | None = None) -> Section:
            ln = float(fetch(f"{prefix}.length")) if length is None else length
            return Section(prefix, ln, *(float(fetch(f"{prefix}.{f}")) for f in SECTION_FIELDS[1:]))

        n_mid = int(fetch("nMidSections"))
        if not 0 <= n_mid <= MAX_MID_SECTIONS:
            raise ValueError(f"nMidSections = {n_mid} is outside [0, {MAX_MID_SECTIONS}]")
        mids = [section(f"midSection[{k}]") for k in range(1, n_mid + 1)]
        bha = section("bha")
        bit_depth = float(fetch("bitDepth"))
        below = bha.length + sum(s.length for s in mids)
        if not bit_depth > below:
            raise ValueError(f"bitDepth = {bit_depth} m must exceed the sections below the drill "
                             f"pipe ({below} m)")
        pipe = section("pipe", bit_depth - below)
        model = fetch("normalForceModel")
        if isinstance(model, (int, np.integer)) and not isinstance(model, bool):
            model = NORMAL_FORCE_MODELS[int(model)]
        # the mud acts only through buoyancy in the softString model
        mud = float(fetch("mudDensity")) if str(model) == "softString" else cls.mud_density
        return cls(
            sections=(pipe, *mids, bha),
            survey=Survey.from_name(str(fetch("surveyFile"))),
            normal_force_model=str(model),
            mud_density=mud,
            grid_step=grid_step,
        )

    @classmethod
    def from_record(cls, record: Any, grid_step: float = 0.5) -> "Well":
        """Build from a :class:`harness.record.Record` (its ``parameter`` method)."""
        return cls.from_parameters(record.parameter, grid_step=grid_step)

    # ------------------------------------------------------------------ geometry
    @property
    def length(self) -> float:
        """Length of the string = bit depth (MD) [m]."""
        return float(sum(s.length for s in self.sections))

    @property
    def edges(self) -> np.ndarray:
        """Measured depths of the section ends, 0 to the bit [m] (n_sections + 1 values)."""
        return np.concatenate([[0.0], np.cumsum([s.length for s in self.sections])])

    @property
    def travel_time(self) -> float:
        """Time a wave takes from the surface to the bit, sum of length/c [s]."""
        return float(sum(s.travel_time for s in self.sections))

    def fmu_grid_size(self, n_cells: int) -> tuple[int, float]:
        """(grid nodes, solver step [s]) of DrillString.fmu's grid for this string at
        ``nCells`` = ``n_cells``, computed as ``ds_string_create`` does
        (fmu_src/core/drillstring.c): an even number of solver steps per synchronisation step,
        about ``n_cells`` per travel time, each section a whole number of steps. The node
        count is not checked against the FMU's limits (:meth:`fmu_grid` does).

        Raises
        ------
        ValueError
            When the FMU would refuse the string before counting: more than 1e6 solver steps
            per synchronisation step, a section shorter than half a grid step.
        """
        travel = self.travel_time
        per_sync = max(2, 2 * math.floor(n_cells * FMU_SYNC_STEP / travel / 2.0 + 0.5))
        if per_sync > FMU_MAX_STEPS_PER_SYNC:
            raise ValueError(f"nCells = {n_cells} gives more than 1e6 solver steps per "
                             f"{FMU_SYNC_STEP:g} s for this short string (travel time "
                             f"{travel:.3g} s)")
        dt = FMU_SYNC_STEP / per_sync
        nodes = 1
        for sec in self.sections:
            steps = math.floor(sec.length / (sec.c * dt) + 0.5)
            if steps < 1:
                raise ValueError(f"{sec.name}.length = {sec.length:g} m is shorter than half a "
                                 f"grid step ({sec.c * dt / 2:g} m at nCells = {n_cells})")
            nodes += steps
        return nodes, dt

    def fmu_grid(self, n_cells: int) -> tuple[int, float]:
        """:meth:`fmu_grid_size`, refused as DrillString.fmu refuses it when the node count is
        outside the FMU's limits, naming the section whose wave speed sqrt(G/rho) makes it so.

        Raises
        ------
        ValueError
            As :meth:`fmu_grid_size`, and for a node count outside [FMU_MIN_NODES,
            FMU_MAX_NODES].
        """
        nodes, dt = self.fmu_grid_size(n_cells)
        if not FMU_MIN_NODES <= nodes <= FMU_MAX_NODES:
            slow = min(self.sections, key=lambda q: q.c)
            raise ValueError(
                f"{slow.name}.G = {slow.G:g} Pa and {slow.name}.rho = {slow.rho:g} kg/m3 give a "
                f"torsional wave speed sqrt(G/rho) of {slow.c:.3g} m/s and a surface-to-bit "
                f"travel time of {self.travel_time:.3g} s: DrillString.fmu's grid for it at "
                f"nCells = {n_cells} would have {nodes:.3g} nodes, outside [{FMU_MIN_NODES}, "
                f"{FMU_MAX_NODES}] (a shear modulus in Pa? steel's is about 8e10)")
        return nodes, dt

    def lowest_mode(self) -> float:
        """Lowest torsional natural frequency of the string with the top held and the bit free
        [rad/s] (what DrillString.fmu reports as ``torsionalModeFrequency``).

        The first root of the top twist for a unit twist at the free bit, carried up section
        by section as standing waves (phi = w*L/c, G*J*k = Z*w):
        theta_top = theta*cos(phi) - tau*sin(phi)/(Z*w), tau_top = Z*w*theta*sin(phi) +
        tau*cos(phi). It lies near the quarter-wave frequency pi/(2*T) of the travel time T:
        below it when the lower sections are heavier than the pipe (a BHA of collars), above
        when lighter; searched, as the FMU does, on steps of 1e-3 of it up to four times it.
        """

        def top_twist(w: Any) -> Any:
            theta, tau = np.ones_like(w), np.zeros_like(w)
            for s in reversed(self.sections):
                phi, zw = w * s.travel_time, s.Z * w
                theta, tau = (theta * np.cos(phi) - tau * np.sin(phi) / zw,
                              zw * theta * np.sin(phi) + tau * np.cos(phi))
            return theta

        quarter = 0.5 * math.pi / self.travel_time
        grid = np.arange(1, 4001) * 1e-3 * quarter
        values = top_twist(grid)
        change = np.flatnonzero(np.sign(values[1:]) != np.sign(values[:-1]))
        if change.size == 0:
            return quarter
        from scipy.optimize import brentq

        return float(brentq(lambda w: float(top_twist(np.float64(w))), float(grid[change[0]]),
                            float(grid[change[0] + 1]), xtol=1e-14, rtol=1e-14))

    def section_index(self, md: np.ndarray | float) -> np.ndarray:
        """Index of the section that holds each measured depth (section ends belong below)."""
        idx = np.searchsorted(self.edges, np.asarray(md, dtype=float), side="right") - 1
        return np.clip(idx, 0, len(self.sections) - 1)

    # ------------------------------------------------------------------ forces
    def profile(self) -> SideForceProfile:
        """The side-force profile on the fine grid (computed once, then cached)."""
        if not self._profile:
            self._profile.append(self._compute_profile())
        return self._profile[0]

    def _section_grids(self) -> list[np.ndarray]:
        edges = self.edges
        grids = []
        for k in range(len(self.sections)):
            a, b = edges[k], edges[k + 1]
            inner = self.survey.md[(self.survey.md > a) & (self.survey.md < b)]
            knots = np.concatenate([[a], inner, [b]])
            pieces = []
            for lo, hi in zip(knots[:-1], knots[1:]):
                n = max(1, int(math.ceil((hi - lo) / self.grid_step)))
                pieces.append(np.linspace(lo, hi, n + 1)[:-1])
            pieces.append([b])
            grids.append(np.concatenate(pieces))
        return grids

    def _compute_profile(self) -> SideForceProfile:
        grids = self._section_grids()
        mds, fns, dens = [], [], []
        tension_below = 0.0  # off bottom: no tension at the bit
        for k in range(len(self.sections) - 1, -1, -1):
            sec, s = self.sections[k], grids[k]
            p = self.survey.evaluate(s)
            if self.normal_force_model == "gravity":
                fn = GRAVITY * sec.rho * sec.A * np.sin(p.inc)
            else:
                w = GRAVITY * sec.A * (sec.rho - self.mud_density)
                wc = w * np.cos(p.inc)
                seg = 0.5 * (wc[1:] + wc[:-1]) * np.diff(s)
                tension = tension_below + np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
                tension_below = float(tension[0])
                lateral = tension * p.dazi_ds_sin_inc
                vertical = tension * p.dinc_ds - w * np.sin(p.inc)
                fn = np.hypot(lateral, vertical)
            mds.append(s)
            fns.append(fn)
            dens.append(sec.r_o * fn)
        md = np.concatenate(mds[::-1])
        fn = np.concatenate(fns[::-1])
        dens_all = np.concatenate(dens[::-1])
        steps = np.diff(md)
        seg = 0.5 * (dens_all[1:] + dens_all[:-1]) * steps  # zero across the doubled section ends
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        return SideForceProfile(md=md, fn=fn, torque_density=dens_all, cumulative=cum)

    def normal_force(self, md: np.ndarray | float) -> np.ndarray:
        """Normal force per metre F_N at measured depth(s) ``md`` [N/m] (from the fine grid;
        at a section end, the value of the section below)."""
        return self._on_grid(md, self.profile().fn)

    def torque_density(self, md: np.ndarray | float) -> np.ndarray:
        """Coulomb torque per metre per unit friction factor r_o*F_N at ``md`` [N*m/m]."""
        return self._on_grid(md, self.profile().torque_density)

    def _on_grid(self, md: np.ndarray | float, values: np.ndarray) -> np.ndarray:
        prof = self.profile()
        md = np.asarray(md, dtype=float)
        idx = self.section_index(md)
        out = np.empty(md.shape)
        bounds = np.concatenate([[0], np.cumsum([g.size for g in self._section_grids()])])
        for k in range(len(self.sections)):
            sel = idx == k
            if np.any(sel):
                lo, hi = bounds[k], bounds[k + 1]
                out[sel] = np.interp(md[sel], prof.md[lo:hi], values[lo:hi])
        return out

    def coulomb_integral(self, md_from: float = 0.0, md_to: float | None = None) -> float:
        """Integral of r_o*F_N between two measured depths [N*m] (default: the whole string)."""
        prof = self.profile()
        top = prof.integral(md_from)
        bottom = prof.total if md_to is None else prof.integral(md_to)
        return float(bottom - top)

    def damping_integral(self) -> float:
        """Integral of rho*J along the string [kg*m^2]: damping torque = k_t*omega*this."""
        return float(sum(s.inertia_per_length * s.length for s in self.sections))

    def steady_surface_torque(self, mu_k: float, omega: float, k_t: float) -> float:
        """Surface torque in steady kinematic rotation at ``omega`` [rad/s] [N*m].

        The integral of r_o*mu_k*F_N plus the damping torque k_t*rho*J*omega along the string.
        """
        return mu_k * self.coulomb_integral() + k_t * omega * self.damping_integral()

    def mean_inclination(self, section: int | str = "pipe") -> float:
        """Length-weighted mean inclination of one section [rad] (default: the drill pipe).

        (1/L) * integral of inc over the section's measured depths; a feature of the ML
        estimator (the paper's "weighted average of the inclination of the drill pipe").
        """
        k = self._index_of(section)
        a, b = self.edges[k], self.edges[k + 1]
        s = self._section_grids()[k]
        inc = self.survey.inclination(s)
        return float(np.trapezoid(inc, s) / (b - a))

    def _index_of(self, section: int | str) -> int:
        if isinstance(section, str):
            for k, s in enumerate(self.sections):
                if s.name == section:
                    return k
            raise KeyError(f"no section named '{section}'; have {[s.name for s in self.sections]}")
        if not -len(self.sections) <= section < len(self.sections):
            raise IndexError(f"section index {section} out of range")
        return section % len(self.sections)
