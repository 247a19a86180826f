"""Is a record's well inside the prior of wells the every-well network was trained on?

The every-well network (:mod:`estimators.ml.prior_features`) needs no retraining for a new
well, but it knows only the wells of its training prior (:class:`harness.well_prior.WellPrior`,
stored in the model's ``info["prior"]``). :func:`prior_differences` names each quantity of a
record's well that lies outside the prior's range, in the prior's units ("bit depth 7500 m is
outside the prior the network was trained on (1000-6000 m)"); the estimator refuses such a
record. Checked: the bit depth, the top drive's mean speed (the set-point), omega_c, k_t, the
top drive's inertia and gains (kp/J_TD, ki/kp), every section's shear modulus and density,
the drill pipe's and the BHA's ODs, the mud density (softString), the survey's largest
inclination down to the bit, and the top drive's control mode when the record gives one (the
prior's runs are all under the FMU's default, ``pi``).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping

import numpy as np

from harness.units import RPM
from harness.well import Well
from harness.well_prior import COLLAR_OD, INCH

from ..domain import CHECKED_WHEN_GIVEN, plant_defaults

#: Relative slack on a range's ends (values are rounded where a well file states them).
SLACK = 1e-6


def _outside(quantity: str, value: float, bounds: tuple[float, float], unit: str,
             factor: float = 1.0, fmt: str = "{:g}") -> str | None:
    lo, hi = bounds
    tol = SLACK * max(abs(lo), abs(hi), 1e-12)
    if lo - tol <= value <= hi + tol:
        return None
    shown = [fmt.format(v / factor) for v in (value, lo, hi)]
    return (f"{quantity} {shown[0]} {unit} is outside the prior the network was trained on "
            f"({shown[1]}-{shown[2]} {unit})")


def _sections(well: Well, prior: Mapping[str, Any]) -> list[str | None]:
    out: list[str | None] = []
    for s in well.sections:
        out.append(_outside(f"{s.name}.G", s.G, prior["shear_modulus"], "GPa", 1e9))
        out.append(_outside(f"{s.name}.rho", s.rho, prior["density"], "kg/m3"))
    top, bottom = well.sections[0], well.sections[-1]
    out.append(_outside(f"the drill pipe's OD ({top.name}.od)", top.od,
                        tuple(v * INCH for v in prior["pipe_od"]), "in", INCH))
    out.append(_outside(f"the BHA's OD ({bottom.name}.od)", bottom.od,
                        (min(COLLAR_OD) * INCH, max(COLLAR_OD) * INCH), "in", INCH))
    return out


def _controller(get: Callable[[str], Any]) -> list[str | None]:
    """The record's control mode, when it gives one, against the FMU's default that every
    training run had (a stick-slip mitigation mode changes the motion the features read)."""
    out: list[str | None] = []
    defaults = plant_defaults()
    for name in CHECKED_WHEN_GIVEN:
        try:
            value = get(name)
        except KeyError:
            continue
        if str(value) != str(defaults[name]):
            out.append(f"{name} = {value} is outside the prior the network was trained on "
                       f"({defaults[name]} only)")
    return out


def prior_differences(get: Callable[[str], Any], well: Well, omega_sp: float,
                      prior: Mapping[str, Any]) -> list[str]:
    """How a record's well lies outside ``prior`` (:meth:`WellPrior.to_dict` form), one
    sentence per quantity (empty: inside).

    Parameters
    ----------
    get : callable
        The record's ``parameter`` (name -> value, KeyError when absent).
    well : Well
        The record's well.
    omega_sp : float
        The top drive's mean speed after the start-up [rad/s].
    prior : mapping
        The prior's ranges (SI).
    """
    rig = {n: float(get(n)) for n in ("omega_c", "k_t", "J_TD", "kp", "ki")}
    checks: list[str | None] = [
        _outside("bit depth", well.length, prior["bit_depth"], "m"),
        _outside("the top drive's mean speed (set-point)", omega_sp, prior["set_point"], "rpm",
                 RPM, "{:.1f}"),
        _outside("omega_c", rig["omega_c"], prior["omega_c"], "rpm", RPM, "{:.1f}"),
        _outside("k_t", rig["k_t"], prior["k_t"], "1/s"),
        _outside("J_TD", rig["J_TD"], prior["J_TD"], "kg.m2"),
        _outside("kp/J_TD", rig["kp"] / rig["J_TD"], prior["kp_per_J"], "1/s", 1.0, "{:.3g}"),
        _outside("ki/kp", rig["ki"] / rig["kp"], prior["ki_per_kp"], "1/s", 1.0, "{:.3g}"),
        *_sections(well, prior),
    ]
    checks.extend(_controller(get))
    if well.normal_force_model == "softString":
        checks.append(_outside("mudDensity", well.mud_density, prior["mud_density"], "kg/m3"))
    md = np.linspace(0.0, well.length, 2001)
    inc_max = math.degrees(float(np.max(well.survey.inclination(md))))
    checks.append(_outside("the survey's largest inclination above the bit", inc_max,
                           (0.0, max(prior["lateral_inclination"])), "deg", 1.0, "{:.1f}"))
    return [c for c in checks if c is not None]


__all__ = ["SLACK", "prior_differences"]
