"""The well an estimator was trained or calibrated on, and the check that a record's well is
that well.

A network maps spectral features of the motor torque to friction for the one string, survey,
normal-force model and top drive it was trained on; the bit depth and the drill pipe's mean
inclination are its only well inputs. On another string it extrapolates without knowing it
(measured: a network trained on Well B returns mu_s +60% on another BHA, from the same features
within their training ranges). So a model records its **training domain**: the record
parameters that describe the well (:func:`harness.well.well_parameter_names`, plus omega_c,
damping and the top drive), those the training records share as values (``fixed``) and those
they vary as ``ranges``, and the survey's stations. :meth:`TrainingDomain.differences` lists
how a record's well departs from it; the estimator refuses such a record.

Models from ``ml-study`` carry the domain in ``info["dataset"]["domain"]``
(:mod:`estimators.ml.domain`); the observer's calibration file carries the domain of its
calibration set (``provenance["domain"]``), and the observer withholds its stick-slip
estimates on a well outside it (:mod:`estimators.observer`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from harness.fmu import StartValue
from harness.model_variables import PLANT_XML, plant_variables
from harness.well import Survey, well_parameter_names

#: Besides the string and survey: what shapes the motor-torque spectrum of a well. The top
#: drive's control mode among them: a stick-slip mitigation mode (softTorque, zTorque,
#: switching) changes the spectrum of tau_m or removes the stick-slip (docs/ml.md).
DYNAMIC_PARAMETERS = ("omega_c", "k_t", "J_TD", "kp", "ki", "setpointTimeConstant",
                      "controlMode")
#: Checked only when the record gives them: rig data says nothing of the rig's controller.
CHECKED_WHEN_GIVEN = ("controlMode",)
#: Relative tolerance on a fixed parameter; absolute on a survey direction [deg].
REL_TOL = 1e-6
SURVEY_TOL_DEG = 0.1
#: Step of the survey comparison along MD [m].
SURVEY_STEP = 10.0


def domain_names(get: Callable[[str], Any] | Mapping[str, Any]) -> list[str]:
    """The parameters of a parameter set that belong to its training domain (the survey file
    excepted: surveys are compared by their stations)."""
    return [n for n in well_parameter_names(get) if n != "surveyFile"] + list(DYNAMIC_PARAMETERS)


@dataclass
class TrainingDomain:
    """What the training records had in common, and what they varied.

    Attributes
    ----------
    fixed : dict
        Parameter -> the value every training record had (SI; enumerations by name).
    ranges : dict
        Parameter -> [low, high] over the training records (the bit depth, when varied).
    survey : list
        The training survey's stations, rows of MD [m], inclination [deg], azimuth [deg].
    source : str
        How the domain was obtained ("training records" or "campaign spec and FMU defaults").
    """

    fixed: dict[str, StartValue]
    ranges: dict[str, list[float]]
    survey: list[list[float]]
    source: str = "training records"

    def to_dict(self) -> dict[str, Any]:
        return {"fixed": self.fixed, "ranges": self.ranges, "survey": self.survey,
                "source": self.source}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "TrainingDomain":
        return cls(dict(d["fixed"]), {k: list(v) for k, v in d["ranges"].items()},
                   [list(r) for r in d["survey"]], str(d.get("source", "training records")))

    @classmethod
    def from_parameter_sets(cls, sets: Sequence[Mapping[str, StartValue]],
                            source: str = "training records") -> "TrainingDomain":
        """The domain of training records' parameters (``Record.parameters``)."""
        if not sets:
            raise ValueError("no training records to take a domain from")
        names = domain_names(sets[0])
        fixed: dict[str, StartValue] = {}
        ranges: dict[str, list[float]] = {}
        for n in names:
            values = [s[n] for s in sets if n in s]
            if len(values) < len(sets):
                continue  # a parameter not every record gives cannot be checked
            if all(_same(v, values[0]) for v in values):
                fixed[n] = values[0]
            elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
                ranges[n] = [float(min(values)), float(max(values))]
        surveys = {str(s.get("surveyFile", "")) for s in sets}
        if len(surveys) != 1:
            raise ValueError(f"the training records use {len(surveys)} surveys; a domain has one")
        st = Survey.from_name(surveys.pop())
        stations = np.column_stack([st.md, np.degrees(st.inc), np.degrees(st.azi)]).tolist()
        return cls(fixed, ranges, stations, source)

    @classmethod
    def from_campaign(cls, spec: Mapping[str, Any]) -> "TrainingDomain":
        """The domain of a campaign spec's records: the FMU's defaults, its fixed values, its
        ranges (``f_rat``, ``mu_s``, ``mu_k`` left out: they are what the network learns)."""
        defaults = plant_defaults()
        base = {**defaults, **dict(spec.get("fixed") or {})}
        ranges: dict[str, list[float]] = {}
        for k, v in dict((spec.get("random") or {}).get("ranges", {})).items():
            ranges[k] = [float(v[0]), float(v[1])]
        for k, v in dict(spec.get("grid") or {}).items():
            ranges[k] = [float(min(v)), float(max(v))]
        lo = {**base, **{k: r[0] for k, r in ranges.items()}}
        hi = {**base, **{k: r[1] for k, r in ranges.items()}}
        dom = cls.from_parameter_sets([lo, hi], source="campaign spec and FMU defaults")
        dom.ranges = {k: r for k, r in ranges.items() if k in domain_names(base)}
        for k in dom.ranges:
            dom.fixed.pop(k, None)
        return dom

    # ------------------------------------------------------------------ the check
    def differences(self, get: Callable[[str], Any] | Mapping[str, Any],
                    basis: str = "trained on") -> list[str]:
        """How a record's well departs from this domain, one phrase each (empty: inside);
        ``basis`` says what the domain is ("trained on", "calibrated on")."""
        fetch: Callable[[str], Any] = get.__getitem__ if isinstance(get, Mapping) else get
        units = plant_variables()
        out: list[str] = []

        def unit(n: str) -> str:
            u = units[n].unit if n in units else None
            return f" {u}" if u else ""

        for n, v in self.fixed.items():
            try:
                have = fetch(n)
            except KeyError:
                if n not in CHECKED_WHEN_GIVEN:
                    out.append(f"the record does not give {n} ({basis} {_fmt(v)}{unit(n)})")
                continue
            if not _same(have, v):
                out.append(f"{n} = {_fmt(have)}{unit(n)} ({basis} {_fmt(v)}{unit(n)})")
        for n, (lo, hi) in self.ranges.items():
            try:
                have = float(fetch(n))
            except KeyError:
                out.append(f"the record does not give {n} ({basis} {lo:g}-{hi:g}{unit(n)})")
                continue
            tol = 1e-9 * max(1.0, abs(hi))
            if not lo - tol <= have <= hi + tol:
                out.append(f"{n} = {have:g}{unit(n)} ({basis} {lo:g}-{hi:g}{unit(n)})")
        try:
            record_survey = Survey.from_name(str(fetch("surveyFile")))
        except KeyError:
            out.append("the record does not give its survey (surveyFile)")
            return out
        except (OSError, ValueError) as exc:
            out.append(f"its survey cannot be read ({exc})")
            return out
        depth = self._depth(fetch)
        diff = _survey_difference(self.survey, record_survey, depth, basis)
        if diff is not None:
            out.append(diff)
        return out

    def _depth(self, fetch: Callable[[str], Any]) -> float:
        if "bitDepth" in self.ranges:
            d = self.ranges["bitDepth"][1]
        elif "bitDepth" in self.fixed:
            d = float(self.fixed["bitDepth"])  # type: ignore[arg-type]
        else:
            d = math.inf
        try:
            d = min(d, float(fetch("bitDepth")))
        except KeyError:
            pass
        return d


def _survey_difference(train: Sequence[Sequence[float]], record: Survey,
                       depth: float, basis: str = "trained on") -> str | None:
    ts = Survey.from_stations(train, "training survey")
    end = min(depth, ts.md[-1], record.md[-1])
    md = np.arange(0.0, end + 1e-9, SURVEY_STEP)
    if md.size == 0:
        return None
    a, b = ts.evaluate(md), record.evaluate(md)

    def tangent(p: Any) -> np.ndarray:
        return np.stack([np.sin(p.inc) * np.cos(p.azi), np.sin(p.inc) * np.sin(p.azi),
                         np.cos(p.inc)])

    ang = np.degrees(2.0 * np.arcsin(np.clip(np.linalg.norm(tangent(a) - tangent(b), axis=0)
                                             / 2.0, 0.0, 1.0)))
    k = int(np.argmax(ang))
    if ang[k] <= SURVEY_TOL_DEG:
        return None
    return (f"the survey's direction departs from the training survey's by up to {ang[k]:.1f} "
            f"deg (at MD {md[k]:.0f} m: inclination {np.degrees(b.inc[k]):.1f}, azimuth "
            f"{np.degrees(b.azi[k]):.1f} deg; {basis} {np.degrees(a.inc[k]):.1f}, "
            f"{np.degrees(a.azi[k]):.1f} deg)")


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return str(a) == str(b)
    return math.isclose(float(a), float(b), rel_tol=REL_TOL, abs_tol=1e-12)


def _fmt(v: Any) -> str:
    return v if isinstance(v, str) else f"{float(v):g}"


def plant_defaults() -> dict[str, StartValue]:
    """The FMU's parameter start values from the model description (typed)."""
    out: dict[str, StartValue] = {}
    for v in plant_variables().values():
        if v.causality != "parameter" or v.start is None:
            continue
        if v.type == "Real":
            out[v.name] = float(v.start)
        elif v.type == "Integer":
            out[v.name] = int(v.start)
        elif v.type == "Enumeration":
            out[v.name] = v.items[int(v.start)]
        else:
            out[v.name] = v.start
    return out


__all__ = ["DYNAMIC_PARAMETERS", "TrainingDomain", "domain_names", "plant_defaults"]
