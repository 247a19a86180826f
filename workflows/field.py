"""The field user's two commands: what a well file says (``well show``) and an estimate from
rig data (``estimate DATA --well WELL.toml``).

:func:`describe_well` is the text of ``well show``. :func:`estimate_rig_data` runs one
estimator on the continuous pieces of a rig file (:class:`harness.rig_data.RigData`), each
method on what it can use:

- a method that pools pieces (its descriptor's ``pool``, :mod:`estimators.methods`: the RDF,
  :mod:`estimators.rdf.pool`): every piece it can estimate from, pooled;
- the others: the longest piece (a dynamic observer and a spectrum both need one unbroken
  record).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from harness.rig_data import RigData
from harness.units import KNM, RPM
from harness.well_file import WellFile

from estimators import EstimationError, FrictionEstimate
from estimators.methods import Method, method


def describe_well(wf: WellFile) -> list[str]:
    """What follows from a well file: sections, wave travel time, impedances, the Coulomb
    integral, the top drive and the FMU start values it maps to (the text of ``well show``)."""
    well = wf.well()
    bit = well.survey.position(wf.bit_depth)
    L = [f"{wf.name} ({wf.path})" + (f": {wf.description}" if wf.description else ""),
         f"bit at MD {wf.bit_depth:g} m: TVD {bit[2]:.0f} m, {bit[0]:.0f} m north, {bit[1]:.0f} m "
         f"east; survey {wf.survey.name}: {well.survey.md.size} stations to MD "
         f"{well.survey.md[-1]:g} m",
         f"normal force: {wf.normal_force_model}"
         + (f", mud {wf.mud_density:g} kg/m3" if wf.normal_force_model == "softString" else ""),
         "", "sections from the surface down:",
         f"  {'name':<14}{'FMU':<15}{'MD [m]':>13}{'length':>9}{'OD x ID [mm]':>15}{'G [GPa]':>9}"
         f"{'rho':>7}{'c [m/s]':>9}{'Z [N.m.s]':>11}{'L/c [s]':>9}"]
    edges = well.edges
    names = [s.name for s in reversed(wf.sections)]
    for k, (sec, name) in enumerate(zip(well.sections, names)):
        L.append(f"  {name:<14}{sec.name:<15}{f'{edges[k]:.0f}-{edges[k + 1]:.0f}':>13}"
                 f"{sec.length:>9.1f}{f'{sec.od * 1e3:.1f} x {sec.id * 1e3:.1f}':>15}"
                 f"{sec.G / 1e9:>9.1f}{sec.rho:>7.0f}{sec.c:>9.0f}{sec.Z:>11.1f}"
                 f"{sec.travel_time:>9.4f}")
    L.append(f"wave travel time, surface to bit: T = sum L/c = {well.travel_time:.4f} s")
    for k in range(len(well.sections) - 1):
        up, down = well.sections[k], well.sections[k + 1]
        L.append(f"interface {names[k]} / {names[k + 1]} at MD {edges[k + 1]:.0f} m: impedance "
                 f"ratio Z_below/Z_above = {down.Z / up.Z:.3f}")
    C = well.coulomb_integral()
    L.append(f"Coulomb integral C = int r_o F_N ds = {C / KNM:.3f} kN.m (the Coulomb torque of the "
             f"rotating string is mu_k*C)")
    L.append(f"damping integral int rho J ds = {well.damping_integral():.1f} kg.m2 (damping torque "
             f"k_t*omega*this: {wf.k_t * 2 * math.pi * well.damping_integral():.0f} N.m at 60 rpm)")
    td = [f"J {wf.J_TD:g} kg.m2"]
    for value, text in ((wf.kp, "PI kp {:g} N.m.s/rad"), (wf.ki, "ki {:g} N.m/rad"),
                        (wf.setpoint_time_constant, "set-point filter {:g} s")):
        if value is not None:
            td.append(text.format(value))
    if wf.set_point is not None:
        td.append(f"set-point {wf.set_point / RPM:g} rpm")
    L.append("top drive: " + ", ".join(td))
    fr = f"friction: omega_c {wf.omega_c / RPM:.3g} rpm ({wf.omega_c:.4g} rad/s), k_t {wf.k_t:g} 1/s"
    if wf.mu_s is not None or wf.mu_k is not None:
        fr += f"; assumed mu_s {wf.mu_s}, mu_k {wf.mu_k}"
        if wf.mu_k is not None:
            fr += f" (Coulomb torque {wf.mu_k * C / KNM:.2f} kN.m)"
    L.append(fr)
    L += ["", "DrillString.fmu start values:"]
    L += [f"  {k} = {v}" for k, v in wf.simulation_start_values().items()]
    return L


@dataclass
class FieldEstimate:
    """An estimate from rig data and how the data's pieces were used.

    Attributes
    ----------
    estimate : FrictionEstimate
        As the method returns it (for the rdf from several pieces: the combined mu_k, the
        diagnostics of the piece with the most kinematic samples).
    used : list of int
        The pieces (``rig.report.segments`` indices) the estimate rests on.
    how : str
        One sentence: which pieces and how they were combined.
    skipped : dict
        Piece -> why the method could not use it.
    replay_segment : int
        The piece a fit replay should use (the longest of those used).
    """

    estimate: FrictionEstimate
    used: list[int]
    how: str
    skipped: dict[int, str] = field(default_factory=dict)
    replay_segment: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {"pieces_used": self.used, "how": self.how,
                "pieces_skipped": {str(k): v for k, v in self.skipped.items()}}


def _span(rig: RigData, k: int) -> str:
    d = rig.report.segments[k]
    return f"piece {k + 1} ({d.start_s:.1f}-{d.end_s:.1f} s)"


def _longest_piece(rig: RigData, m: Method, config: Any) -> FieldEstimate:
    """A method that needs one unbroken record on the longest piece."""
    longest = max(range(len(rig.segments)), key=lambda k: rig.segments[k].time.size)
    n = len(rig.segments)
    try:
        est = m.run(rig.segments[longest], config)
    except EstimationError as exc:
        where = f"{_span(rig, longest)}, the longest of {n}: " if n > 1 else ""
        raise EstimationError(f"{where}{exc}") from None
    how = (f"the longest continuous piece, {_span(rig, longest)}, of {n}" if n > 1
           else "the whole record (one continuous piece)")
    skipped = {k: "the method needs one unbroken record: it uses the longest piece"
               for k in range(n) if k != longest}
    return FieldEstimate(est, [longest], how, skipped, longest)


def _pooled_pieces(rig: RigData, m: Method, config: Any) -> FieldEstimate:
    """A method that pools pieces (:attr:`estimators.methods.Method.pool`) on every piece it
    can estimate from."""
    n = len(rig.segments)
    results: dict[int, FrictionEstimate] = {}
    skipped = {}
    for k, rec in enumerate(rig.segments):
        try:
            results[k] = m.run(rec, config)
        except EstimationError as exc:
            skipped[k] = str(exc)
    if not results:
        longest = max(range(n), key=lambda k: rig.segments[k].time.size)
        raise EstimationError(f"{_span(rig, longest)}" + (f", the longest of {n}" if n > 1 else "")
                              + f": {skipped[longest]}")
    est, weights = m.pooled(results)
    best = max(weights, key=lambda k: weights[k])
    motor = ("; no tau_surface (no torque sub): tau(t,0) rebuilt from tau_m - J_TD*d(omega_td)/dt"
             if est.diagnostics.get("torque") == "motor" else "")
    if len(results) == 1:
        how = (f"{_span(rig, best)}" + (f" of {n}" if n > 1 else " (the whole record)"))
    else:
        how = (f"{len(results)} pieces of {n}: mu_k weighted by their kinematic samples ("
               + ", ".join(f"{_span(rig, k)}: {results[k].mu_k:.4f} from {weights[k]}"
                           for k in results)
               + f"); omega_c from {_span(rig, best)}")
    how += motor
    replay = max(results, key=lambda k: rig.segments[k].time.size)
    return FieldEstimate(est, sorted(results), how, skipped, replay)


def estimate_rig_data(rig: RigData, name: str, *, ml_model: Any = None,
                      config: Any = None) -> FieldEstimate:
    """Estimate friction from the pieces of a rig file with method ``name`` (module
    docstring): ``config`` (default: the method's, with ``ml_model`` as its network when it
    takes one).

    Raises
    ------
    EstimationError
        When no piece allows an estimate; the message names the piece and the cause.
    """
    m = method(name)
    cfg = config if config is not None else m.setup(network=ml_model, rig_data=True)
    return (_pooled_pieces if m.pool is not None else _longest_piece)(rig, m, cfg)


def estimate_document(est: FrictionEstimate, *, network: Any = None, fit: Any = None,
                      **context: Any) -> dict[str, Any]:
    """The JSON object of ``estimate --json``: the estimate's scalar part, then ``context``
    (for rig data: the well, the data's report, the pieces used), the fit's report (None
    without ``--plot``) and the network used."""
    row: dict[str, Any] = {**est.as_dict(), **context,
                           "fit": None if fit is None else fit.as_dict()}
    if network is not None:
        row["ml_model"] = str(network)
    return row


__all__ = ["FieldEstimate", "describe_well", "estimate_document", "estimate_rig_data"]
