"""The speed-dependent drag of a log: the damping fitted with the friction where the log holds
steady off-bottom rotation at two or more speeds near one depth.

Off bottom in steady rotation the top-drive torque is the Coulomb torque plus the damping
torque: tau = mu_k * C(d) + k_t * omega * D(d), C the Coulomb integral and D the damping
integral int rho J ds of the string at the window's depth (:mod:`harness.well`). One speed
cannot tell the two apart (the well file's k_t is then assumed); two speeds at one depth can:
a least-squares fit of (mu_k, k_t) over the group's windows, each at its own C and D
(:func:`fit_group`). A group is the windows within :data:`GROUP_M` of each other whose
rotation is steady in their second half, and it needs speeds spread by at least
:data:`MIN_SPEED_SPREAD` (a share of the mean). A fit whose damping or friction comes out
negative or whose damping's relative standard error exceeds :data:`MAX_K_T_ERROR` is not
used: the data do not follow the model (an offset of the torque reading, a speed-dependent
loss of the top drive): the damping stays assumed, and the result says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from estimators.regime import torque_oscillation
from harness.units import RPM
from harness.well_file import WellFile

from .windows import LogWindow

#: Windows within this distance of one another form a group [m]: one depth (the windows before
#: and after a connection share the bit depth; friction changes with depth between stands).
GROUP_M = 3.0
#: The speeds must spread by at least this share of their mean [-].
MIN_SPEED_SPREAD = 0.2
#: A window's rotation is settled when its torque's means over the third and the last quarter
#: agree within this share [-] (the noise moves them by about 0.3% at 30 dB over 60 s).
SETTLED = 0.01
#: The fitted damping is used only with a relative standard error up to this [-].
MAX_K_T_ERROR = 0.3


@dataclass
class SteadyPart:
    """A window's steady rotation: its second half, when the torque there does not oscillate."""

    index: int
    depth: float
    omega: float
    tau: float
    coulomb: float
    damping: float


@dataclass
class DragFit:
    """One group's fit.

    Attributes
    ----------
    windows : list of int
        The windows of the group.
    depth : float
        Their mean bit depth [m].
    speeds : list of float
        Their mean speeds [rad/s].
    k_t, k_t_se : float
        The fitted damping and its standard error [1/s].
    mu_k : float
        The fitted friction [-].
    drag_share : float
        The damping torque's share of the mean torque at the group's mean speed [-].
    used : bool
        Whether the fit is used for the group's windows.
    note : str
        One sentence: what was fitted, or why it is not used.
    """

    windows: list[int]
    depth: float
    speeds: list[float]
    k_t: float
    k_t_se: float
    mu_k: float
    drag_share: float
    used: bool
    note: str = ""
    assumed_k_t: float = math.nan
    extra: dict = field(default_factory=dict)


def steady_parts(windows: Sequence[LogWindow], wf: WellFile) -> list[SteadyPart]:
    """The steady second halves of the usable windows."""
    out = []
    for i, w in enumerate(windows):
        rec = w.record
        if rec is None:
            continue
        half = rec.time >= 0.5 * rec.time[-1]
        if not torque_oscillation(rec.time, rec.tau_m, float(rec.time[half][0])).steady:
            continue
        # settled: the torque's mean over the third and the last quarter agree (a stick-slip
        # dying out after a start or a set-point change has a mean of its own)
        q3 = (rec.time >= 0.5 * rec.time[-1]) & (rec.time < 0.75 * rec.time[-1])
        q4 = rec.time >= 0.75 * rec.time[-1]
        m3, m4 = float(np.mean(rec.tau_m[q3])), float(np.mean(rec.tau_m[q4]))
        if abs(m3 - m4) > SETTLED * abs(m4):
            continue
        well = wf.at_depth(w.bit_depth).well()
        out.append(SteadyPart(i, w.bit_depth, float(np.mean(rec.omega_td[half])),
                              float(np.mean(rec.tau_m[half])), well.coulomb_integral(),
                              well.damping_integral()))
    return out


def fit_group(parts: Sequence[SteadyPart], assumed_k_t: float) -> DragFit:
    """Least squares of tau = mu_k*C + k_t*omega*D over a group (module docstring)."""
    A = np.array([[p.coulomb, p.omega * p.damping] for p in parts])
    y = np.array([p.tau for p in parts])
    speeds = [p.omega for p in parts]
    depth = float(np.mean([p.depth for p in parts]))
    (mu_k, k_t), *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = len(parts) - 2
    resid = y - A @ np.array([mu_k, k_t])
    # with two windows the fit is exact: the spread of the means over their noise is unknown,
    # take 0.5% of the torque (what the windows' means agree to on the same depth)
    s2 = float(resid @ resid) / dof if dof > 0 else (0.005 * float(np.mean(y))) ** 2
    cov = s2 * np.linalg.inv(A.T @ A)
    k_t_se = math.sqrt(max(cov[1, 1], 0.0))
    w_mean = float(np.mean(speeds))
    share = k_t * w_mean * float(np.mean([p.damping for p in parts])) / float(np.mean(y))
    fit = DragFit([p.index for p in parts], depth, speeds, float(k_t), k_t_se, float(mu_k),
                  share, False, assumed_k_t=assumed_k_t)
    where = (f"near {depth:.0f} m ({', '.join(f'{s / RPM:.0f}' for s in speeds)} rpm)")
    if not (k_t > 0.0 and mu_k > 0.0):
        fit.note = (f"{where} the fit gives k_t {k_t:.3g} 1/s and mu_k {mu_k:.3g}: the torque "
                    "does not follow friction plus linear drag (an offset of the torque "
                    "reading?)")
    elif k_t_se > MAX_K_T_ERROR * k_t:
        fit.note = (f"{where} k_t {k_t:.3g} +- {k_t_se:.2g} 1/s is too uncertain (over "
                    f"{MAX_K_T_ERROR:.0%})")
    else:
        fit.used = True
        fit.note = (f"damping fitted near {depth:.0f} m from {len(parts)} windows at "
                    + ", ".join(f"{s / RPM:.0f}" for s in speeds)
                    + f" rpm: k_t {k_t:.3g} +- {k_t_se:.2g} 1/s (the well file says "
                      f"{assumed_k_t:g}); at {w_mean / RPM:.0f} rpm the drag explains "
                      f"{share:.0%} of the off-bottom torque, friction the rest")
    return fit


def _groups(parts: Sequence[SteadyPart]) -> list[list[SteadyPart]]:
    ordered = sorted(parts, key=lambda p: p.depth)
    groups: list[list[SteadyPart]] = []
    for p in ordered:
        if groups and p.depth - groups[-1][0].depth <= GROUP_M:
            groups[-1].append(p)
        else:
            groups.append([p])
    return groups


def fit_drag(windows: Sequence[LogWindow], wf: WellFile) -> tuple[list[DragFit], dict[int, float]]:
    """Every group's fit, and window index -> the fitted k_t for the windows of used fits
    (within :data:`GROUP_M` of a used group's depth)."""
    fits = []
    for g in _groups(steady_parts(windows, wf)):
        speeds = [p.omega for p in g]
        if len(g) < 2 or (max(speeds) - min(speeds)) < MIN_SPEED_SPREAD * float(np.mean(speeds)):
            continue
        fits.append(fit_group(g, wf.k_t))
    damping: dict[int, float] = {}
    for f in (f for f in fits if f.used):
        for i, w in enumerate(windows):
            if abs(w.bit_depth - f.depth) <= GROUP_M:
                damping[i] = f.k_t
    return fits, damping


__all__ = ["DragFit", "GROUP_M", "SteadyPart", "fit_drag", "fit_group", "steady_parts"]
