"""The well file: one TOML file that says "my well" everywhere (docs/well-file.md).

A well file describes one well and its drill string: the bit depth, the survey (a CSV beside
it), the normal-force model, the known friction and damping values, the top drive and the
string's sections listed from the bit up (the last one runs to the surface and has no length).
:func:`read_well_file` reads it with the standard library's ``tomllib``, validates every key and
returns a :class:`WellFile`, whose :meth:`WellFile.start_values` are the DrillString.fmu
parameters it maps to: the one way the simulator, the campaigns, the estimators and the ML
training learn about a well.

Values: a number is SI; a string with a unit (``"5 in"``, ``"14 rpm"``, ``"2900 kg*m^2"``) is
converted by pint to the SI unit the FMU's model description declares for the parameter
(:mod:`harness.model_variables`), and the XML's limits apply. Every problem raises
:class:`WellFileError` with one line naming the file, the key, the value and the limit.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .fmu import StartValue
from .model_variables import plant_variable
from .units import kind_of, to_si
from .well import MAX_MID_SECTIONS, Section, Survey, Well

#: Top-level keys -> the FMU parameter each sets (None: not a parameter).
TOP_LEVEL: dict[str, str | None] = {"name": None, "description": None, "bit_depth": "bitDepth",
                                    "survey": "surveyFile"}
#: Tables and their keys -> FMU parameters (``top_drive.set_point`` is the omega_sp input).
TABLES: dict[str, dict[str, str]] = {
    "normal_force": {"model": "normalForceModel", "mud_density": "mudDensity"},
    "friction": {"omega_c": "omega_c", "k_t": "k_t", "mu_s": "mu_s", "mu_k": "mu_k"},
    "top_drive": {"J": "J_TD", "kp": "kp", "ki": "ki",
                  "setpoint_time_constant": "setpointTimeConstant", "set_point": "omega_sp"},
}
#: Keys of one ``[[section]]`` -> the suffix of the FMU parameters (``bha.od`` ...).
SECTION_KEYS: dict[str, str | None] = {"name": None, "length": "length", "od": "od", "id": "id",
                                       "G": "G", "rho": "rho"}
#: Keys a well file must give: what the estimators need and nothing can stand in for.
REQUIRED = ("name", "bit_depth", "survey", "friction.omega_c", "friction.k_t", "top_drive.J")
#: Values that must be > 0 (the others must be >= 0).
POSITIVE = {"bit_depth", "friction.omega_c", "top_drive.J", "length", "od", "G", "rho",
            "normal_force.mud_density"}
#: At most this many sections: the bottom one (bha), six in between, the drill pipe on top.
MAX_SECTIONS = MAX_MID_SECTIONS + 2
#: What a drill string's material can be, per section key: (low, high, SI unit, examples).
#: The model takes any positive value; a well file describes a real string, and a value
#: outside these is a unit mistake (a bare number is SI: G = 67 is 67 Pa, not 67 GPa).
MATERIAL = {"G": (1e9, 5e11, "Pa", "steel 8e10 Pa, aluminium 2.7e10 Pa, titanium 4.4e10 Pa",
                  "67 GPa"),
            "rho": (1000.0, 25000.0, "kg/m3", "steel 7850, aluminium 2700, titanium 4500",
                    "7.85 g/cm^3")}


class WellFileError(ValueError):
    """A well file that cannot be used; the message is one line naming the problem."""


@dataclass(frozen=True)
class WellFile:
    """A validated well file.

    Attributes
    ----------
    path : Path
        The file (absolute).
    name, description : str
        What the file calls the well.
    bit_depth : float
        Measured depth of the bit [m].
    survey : Path
        The survey CSV (absolute): MD [m], inclination [deg], azimuth [deg].
    normal_force_model : str
        ``"gravity"`` or ``"softString"``.
    mud_density : float or None
        Mud density [kg/m^3] (softString only).
    omega_c : float
        Stick-band half width [rad/s].
    k_t : float
        Distributed damping [1/s].
    mu_s, mu_k : float or None
        Assumed friction factors (used to simulate; the estimators find them).
    J_TD : float
        Top-drive inertia [kg*m^2].
    kp, ki, setpoint_time_constant : float or None
        The top drive's PI speed controller [N*m*s/rad, N*m/rad, s] (needed to simulate).
    set_point : float or None
        Rotary speed set-point [rad/s] (the omega_sp input, to simulate).
    sections : tuple of Section
        From the bit up, as in the file, with the file's names; the last one is the drill pipe
        up to the surface, its length bit_depth minus the sections below.
    """

    path: Path
    name: str
    bit_depth: float
    survey: Path
    normal_force_model: str
    omega_c: float
    k_t: float
    J_TD: float
    sections: tuple[Section, ...]
    mud_density: float | None = None
    mu_s: float | None = None
    mu_k: float | None = None
    kp: float | None = None
    ki: float | None = None
    setpoint_time_constant: float | None = None
    set_point: float | None = None
    description: str = ""
    _well: list = field(default_factory=list, init=False, repr=False, compare=False)

    # ------------------------------------------------------------------ FMU parameters
    def section_parameters(self) -> list[tuple[str, Section]]:
        """(FMU prefix, section) from the surface down: pipe, midSection[1..n], bha."""
        top_down = list(reversed(self.sections))
        mids = [(f"midSection[{k}]", s) for k, s in enumerate(top_down[1:-1], start=1)]
        return [("pipe", top_down[0]), *mids, ("bha", top_down[-1])]

    def start_values(self) -> dict[str, StartValue]:
        """The DrillString.fmu parameters this well sets (SI; never mu_s, mu_k, omega_sp).

        What a record of this well carries as its metadata (``Record.parameters``); the FMU
        parameters the file does not set are absent, never filled in.
        """
        sv: dict[str, StartValue] = {"bitDepth": self.bit_depth,
                                     "nMidSections": len(self.sections) - 2}
        for prefix, s in self.section_parameters():
            if prefix != "pipe":
                sv[f"{prefix}.length"] = s.length
            sv.update({f"{prefix}.od": s.od, f"{prefix}.id": s.id, f"{prefix}.G": s.G,
                       f"{prefix}.rho": s.rho})
        sv.update({"normalForceModel": self.normal_force_model, "surveyFile": str(self.survey),
                   "omega_c": self.omega_c, "k_t": self.k_t, "J_TD": self.J_TD})
        optional = {"mudDensity": self.mud_density, "kp": self.kp, "ki": self.ki,
                    "setpointTimeConstant": self.setpoint_time_constant}
        sv.update({k: v for k, v in optional.items() if v is not None})
        return sv

    def simulation_start_values(self) -> dict[str, StartValue]:
        """:meth:`start_values` plus the assumed friction and the set-point the file gives."""
        sv = self.start_values()
        extra = {"mu_s": self.mu_s, "mu_k": self.mu_k, "omega_sp": self.set_point}
        sv.update({k: v for k, v in extra.items() if v is not None})
        return sv

    def well(self) -> Well:
        """The :class:`harness.well.Well` (sections, survey, normal force), built once."""
        if not self._well:
            self._well.append(Well.from_parameters(self.start_values()))
        return self._well[0]

    def at_depth(self, bit_depth: float) -> "WellFile":
        """The same well and string with the bit at ``bit_depth`` [m] (measured depth).

        The drill pipe (the last section, which runs to the surface) is lengthened or
        shortened to reach the bit; every other section, the survey and the rest of the file
        stay. Used where a log holds the bit at many depths: each window is simulated or fitted
        at its own depth.

        Raises
        ------
        WellFileError
            ``bit_depth`` not finite, not above the sections below the drill pipe, or below
            the end of the survey.
        """
        below = sum(s.length for s in self.sections[:-1])
        if not (math.isfinite(bit_depth) and bit_depth > below):
            names = ", ".join(s.name for s in self.sections[:-1])
            raise WellFileError(f"{self.path}: bit_depth = {bit_depth!r} m must exceed the "
                                f"sections below the drill pipe ({names}: {below:g} m)")
        end = float(self.well().survey.md[-1])
        if bit_depth > end:
            raise WellFileError(f"{self.path}: bit_depth = {bit_depth:g} m is below the end of "
                                f"the survey (MD {end:g} m, {self.survey.name})")
        pipe = dataclasses.replace(self.sections[-1], length=float(bit_depth) - below)
        return dataclasses.replace(self, bit_depth=float(bit_depth),
                                   sections=(*self.sections[:-1], pipe))

    def describe(self) -> dict[str, Any]:
        """The file's identity for a record's metadata: path, name, sections, survey."""
        return {"file": str(self.path), "name": self.name, "survey": str(self.survey),
                "sections": [s.name for s in self.sections]}


def read_well_file(path: str | os.PathLike) -> WellFile:
    """Read and validate a well file (see the module docstring and docs/well-file.md).

    Raises
    ------
    WellFileError
        One line naming the file, the key, the value and the limit: a TOML syntax error, an
        unknown key (with a "did you mean"), a missing key, a value out of the model's limits,
        a unit that is not of the key's kind, ID >= OD, sections longer than the bit depth, a
        survey that is missing, malformed or does not reach the bit.
    """
    p = Path(path).resolve()
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8-sig"))  # a byte-order mark is fine
    except OSError as exc:
        raise WellFileError(f"{path}: cannot read the well file ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise WellFileError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise WellFileError(f"{path}: not a text file") from None
    return _Reader(p, doc).read()


class _Reader:
    """Validation of one parsed well file (keeps the path for the messages)."""

    def __init__(self, path: Path, doc: dict[str, Any]):
        self.path = path
        self.doc = doc

    def fail(self, message: str) -> WellFileError:
        return WellFileError(f"{self.path}: {message}")

    def check_keys(self, table: Mapping[str, Any], allowed: Mapping[str, Any], where: str) -> None:
        for key in table:
            if key not in allowed:
                near = difflib.get_close_matches(key, list(allowed), n=1, cutoff=0.6)
                hint = f"; did you mean '{where}{near[0]}'?" if near else ""
                raise self.fail(f"unknown key '{where}{key}'{hint} (known here: "
                                f"{', '.join(allowed)})")

    def number(self, raw: Any, where: str, fmu_name: str, rule: str) -> float:
        """A value in the SI unit of ``fmu_name``, within the XML's limits and ``rule``."""
        var = plant_variable(fmu_name)
        unit = var.unit or "1"
        try:
            value = to_si(raw, unit, where) if var.unit else _plain_number(raw, where)
        except ValueError as exc:
            raise self.fail(str(exc)) from None
        shown = f"{where} = {raw!r}" + (f" ({value:g} {unit})" if isinstance(raw, str) else "")
        unit = "" if unit == "1" else f" {unit}"  # a friction factor has none
        if not math.isfinite(value):
            raise self.fail(f"{shown}: must be finite")
        if rule == "positive" and not value > 0:
            raise self.fail(f"{shown}: must be > 0")
        if rule == "non-negative" and value < 0:
            raise self.fail(f"{shown}: must be >= 0")
        if var.max is not None and value > var.max:
            raise self.fail(f"{shown}: must be <= {var.max:g}{unit} (the model's limit for "
                            f"{fmu_name})")
        if var.min is not None and value < var.min:
            raise self.fail(f"{shown}: must be >= {var.min:g}{unit} (the model's limit for "
                            f"{fmu_name})")
        return value

    def material(self, key: str, value: float, raw: Any, where: str) -> None:
        """Refuse a material property no drill string has (:data:`MATERIAL`)."""
        if key not in MATERIAL:
            return
        low, high, unit, examples, written = MATERIAL[key]
        if not low <= value <= high:
            raise self.fail(f"{where} = {raw!r} ({value:g} {unit}): no drill-string material has "
                            f"a {key} outside [{low:g}, {high:g}] {unit} ({examples}); a bare "
                            f"number is {unit}, a string may give the unit (\"{written}\")")

    def text(self, raw: Any, where: str) -> str:
        if not isinstance(raw, str) or not raw.strip():
            raise self.fail(f"{where} = {raw!r}: expected a non-empty string")
        return raw.strip()

    def table(self, name: str) -> dict[str, Any]:
        t = self.doc.get(name, {})
        if not isinstance(t, dict):
            raise self.fail(f"'{name}' must be a table ([{name}]), got {t!r}")
        self.check_keys(t, TABLES[name], f"{name}.")
        return t

    def value(self, table: Mapping[str, Any], key: str, where: str, fmu_name: str,
              required: bool) -> float | None:
        if key not in table:
            if required:
                raise self.fail(f"missing key '{where}' ({kind_of(plant_variable(fmu_name).unit or '')}"
                                f", the FMU's {fmu_name})")
            return None
        rule = "positive" if where in POSITIVE or where.rsplit(".", 1)[-1] in POSITIVE \
            else "non-negative"
        return self.number(table[key], where, fmu_name, rule)

    def read(self) -> WellFile:
        doc = self.doc
        allowed = {**TOP_LEVEL, **{t: None for t in TABLES}, "section": None}
        self.check_keys(doc, allowed, "")
        for key in ("name", "bit_depth", "survey"):
            if key not in doc:
                raise self.fail(f"missing key '{key}'")
        name = self.text(doc["name"], "name")
        description = str(doc.get("description", ""))
        bit_depth = self.number(doc["bit_depth"], "bit_depth", "bitDepth", "positive")
        nf, fr, td = self.table("normal_force"), self.table("friction"), self.table("top_drive")
        model = nf.get("model", "gravity")
        items = plant_variable("normalForceModel").items
        if model not in items:
            near = difflib.get_close_matches(str(model), items, n=1, cutoff=0.5)
            hint = f"; did you mean '{near[0]}'?" if near else ""
            raise self.fail(f"normal_force.model = {model!r}: must be one of "
                            f"{', '.join(repr(i) for i in items)}{hint}")
        mud = self.value(nf, "mud_density", "normal_force.mud_density", "mudDensity",
                         required=model == "softString")
        friction = {k: self.value(fr, k, f"friction.{k}", TABLES["friction"][k],
                                  required=f"friction.{k}" in REQUIRED) for k in TABLES["friction"]}
        if friction["mu_s"] is not None and friction["mu_k"] is not None \
                and friction["mu_k"] > friction["mu_s"]:
            raise self.fail(f"friction.mu_k = {friction['mu_k']:g} must not exceed friction.mu_s "
                            f"= {friction['mu_s']:g}")
        top = {k: self.value(td, k, f"top_drive.{k}", TABLES["top_drive"][k],
                             required=f"top_drive.{k}" in REQUIRED) for k in TABLES["top_drive"]}
        sections = self.sections(bit_depth)
        if mud is not None and model == "softString":
            for s in sections:
                if mud >= s.rho:
                    raise self.fail(f"normal_force.mud_density = {mud:g} kg/m3 must be below the "
                                    f"density of section '{s.name}' ({s.rho:g} kg/m3)")
        survey = self.survey(doc["survey"], bit_depth)
        wf = WellFile(
            path=self.path, name=name, description=description, bit_depth=bit_depth,
            survey=survey, normal_force_model=str(model), mud_density=mud,
            omega_c=float(friction["omega_c"]), k_t=float(friction["k_t"]),
            mu_s=friction["mu_s"], mu_k=friction["mu_k"], J_TD=float(top["J"]), kp=top["kp"],
            ki=top["ki"], setpoint_time_constant=top["setpoint_time_constant"],
            set_point=top["set_point"], sections=tuple(sections))
        try:
            # what the string model refuses, and the grid DrillString.fmu would refuse to make
            wf.well().fmu_grid(int(plant_variable("nCells").start or 0))
        except (ValueError, OSError) as exc:
            raise self.fail(str(exc)) from None
        return wf

    def sections(self, bit_depth: float) -> list[Section]:
        raw = self.doc.get("section")
        if raw is None:
            raise self.fail("missing the string: give its sections as [[section]] tables, from "
                            "the bit up")
        if not isinstance(raw, list) or not all(isinstance(s, dict) for s in raw):
            raise self.fail("'section' must be an array of tables: write each one as [[section]]")
        if not 2 <= len(raw) <= MAX_SECTIONS:
            raise self.fail(f"the string has {len(raw)} section(s); give 2 to {MAX_SECTIONS} "
                            f"(the bottom one, up to {MAX_MID_SECTIONS} in between, the drill "
                            f"pipe to the surface)")
        out: list[Section] = []
        below = 0.0
        for i, s in enumerate(raw, start=1):
            where = f"section[{i}]."
            fmu = "bha" if i == 1 else ("pipe" if i == len(raw) else f"midSection[{len(raw) - i}]")
            self.check_keys(s, SECTION_KEYS, where)
            label = self.text(s["name"], f"{where}name") if "name" in s else f"section {i}"
            top = i == len(raw)
            if top and "length" in s:
                raise self.fail(f"{where}length: the last section ('{label}') runs to the surface;"
                                f" its length is bit_depth minus the sections below, remove it")
            values: dict[str, float] = {}
            for key in ("length", "od", "id", "G", "rho"):
                if key == "length" and top:
                    continue
                if key not in s:
                    raise self.fail(f"missing key '{where}{key}' (section '{label}')")
                values[key] = self.number(s[key], f"{where}{key}", f"{fmu}.{key}",
                                          "positive" if key in POSITIVE else "non-negative")
                self.material(key, values[key], s[key], f"{where}{key}")
            if values["id"] >= values["od"]:
                raise self.fail(f"{where}id = {values['id']:g} m must be below {where}od = "
                                f"{values['od']:g} m (section '{label}')")
            if top:
                values["length"] = bit_depth - below
                if not values["length"] > 0:
                    names = ", ".join(x.name for x in out)
                    raise self.fail(f"the sections below the last one ({names}) add up to "
                                    f"{below:g} m, not less than bit_depth = {bit_depth:g} m")
            else:
                below += values["length"]
            out.append(Section(name=label, **values))
        return out

    def survey(self, raw: Any, bit_depth: float) -> Path:
        rel = self.text(raw, "survey")
        p = (self.path.parent / rel).resolve()
        if not p.is_file():
            raise self.fail(f"survey = {rel!r}: no such file ({p})")
        try:
            stations = Survey.from_csv(p)
        except (ValueError, OSError) as exc:
            raise self.fail(f"survey = {rel!r}: {exc}") from None
        if stations.md[-1] < bit_depth:
            raise self.fail(f"survey = {rel!r} ends at MD {stations.md[-1]:g} m, above the bit at "
                            f"bit_depth = {bit_depth:g} m: it must reach the bit")
        return p


def _plain_number(raw: Any, where: str) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise ValueError(f"{where} = {raw!r}: expected a number")
    return float(raw)


__all__ = ["REQUIRED", "WellFile", "WellFileError", "read_well_file"]
