"""mu_s and mu_k fitted together to one start-up window (:class:`~.replay.WindowReplay`).

The search, a direct use of :mod:`estimators.scan` in the (mu_s, mu_k) plane:

1. (controller drive) the instant the rotation was switched on, on a grid of the replay's
   step around the first motion seen in the data, at a first guess of the friction;
2. mu_k from the tail: the mean motor torque of the replay against the window's, solved by a
   secant along mu_s/mu_k = 1.5 from the torque-and-drag guess (mean torque less the damping
   torque, over the Coulomb integral); the tail's mean holds mu_k, its stick-slip hardly mu_s;
3. mu_s from the head: a coarse row of mu_s/mu_k from 1.04 to ``ratio_max`` at that mu_k
   (never above the plant's maximum of mu_s), its best plateau, and (controller drive) the
   instant refitted there; the row is costed again while the instant moves (a row costed at
   a wrong instant is nearly flat in mu_s); then mu_k again by the secant at that ratio;
4. fine rows of mu_s around the coarse ratio at mu_k and at the ends of mu_k's interval; the
   estimate of mu_s is the midpoint of the central row's likelihood set, its interval the
   hull of the rows' sets (:func:`estimators.scan.likelihood_hull`'s rule: mu_k's
   uncertainty carried into mu_s whole); a set that reaches the largest mu_s tried does not
   bound mu_s (:attr:`WindowFit.mu_s_edge`).

mu_k's interval: the tail mean's standard error (block means; both the window and the replay
carry it, hence sqrt 2) over the secant's slope, times z_90. Both intervals are then scaled by
the calibrated factors (``estimators/calibration/startup.json``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
import numpy as np

from harness.fmu import FmuError

from ..scan import CHI2_90, MU_S_MAX, CostCache, ScannedRow, best_plateau, fine_grid
from .replay import CONTROLLER_STEP, WindowReplay

#: z of a two-sided 90% interval.
Z90 = 1.6448536269514722
#: Steps of mu_s/mu_k: the coarse row and the fine rows [-].
COARSE_RATIO_STEP = 0.02
FINE_RATIO_STEP = 0.01
FINE_RATIO_HALF = 0.12
#: The lowest ratio tried (the FMU refuses mu_k > mu_s).
RATIO_MIN = 1.04
#: Share of the row's contrast a plateau may rise above its minimum.
PLATEAU = 0.02
#: Rounds of (coarse row, switch-on instant) at most.
ONSET_ROUNDS = 3


@dataclass
class WindowFit:
    """One drive's fit of a window.

    Attributes
    ----------
    drive : str
        ``"controller"`` or ``"speed"``.
    mu_s, mu_k : float
        The fitted pair [-].
    mu_s_interval, mu_k_interval : (float, float)
        Uncalibrated 90% intervals [-].
    head_cost : float
        The best head cost per channel [-] (1: the replay leaves only the noise).
    misfit : float
        The best replay's RMS torque residual over the head's torque swing [-].
    t_on : float
        When the rotation was switched on [s from the window's start].
    rows : list of ScannedRow
        The head's rows (coarse first).
    evaluations : int
        Replays run.
    guess : float
        The torque-and-drag guess of mu_k [-].
    bound : float
        The likelihood-ratio bound of the 90% sets, in cost units (all channels) [-].
    mu_s_edge : str
        Why mu_s is not bounded: its likelihood set reaches the largest mu_s tried (the ratio
        ``ratio_max``, or the plant's maximum of mu_s); "" when it is bounded.
    """

    drive: str
    mu_s: float
    mu_k: float
    mu_s_interval: tuple[float, float]
    mu_k_interval: tuple[float, float]
    head_cost: float
    misfit: float
    t_on: float
    rows: list[ScannedRow] = field(default_factory=list)
    evaluations: int = 0
    guess: float = 0.0
    bound: float = 0.0
    mu_s_edge: str = ""


def torque_and_drag_guess(rep: WindowReplay, coulomb: float, damping: float, k_t: float) -> float:
    """mu_k that makes the soft-string torque (Coulomb plus damping) the tail's mean torque."""
    t = rep.record.time - rep.record.time[0]
    tail = t > rep.head_end
    w = float(np.mean(rep.record.omega_td[tail]))
    return max(1e-3, (float(np.mean(rep.record.tau_m[tail])) - k_t * w * damping) / coulomb)


def onset_grid(centre: float, half: float, step: float) -> np.ndarray:
    """Trial switch-on instants ``centre +- half`` in ``step`` [s], never before the window's
    start (a window whose motion shows from its first sample has its first motion at 0)."""
    return np.unique(np.clip(np.arange(centre - half, centre + half + 1e-9, step), 0.0, None))


def _onset(rep: WindowReplay, mu_s: float, mu_k: float, centre: float, half: float,
           step: float) -> float:
    """The switch-on instant that fits the head best on ``centre +- half`` in ``step`` [s]
    (the controller drive; the speed drive imposes the measured start)."""
    if rep.drive != "controller":
        return rep.t_on
    grid = onset_grid(centre, half, step)
    costs = [rep.head_cost(mu_s, mu_k, float(t)) for t in grid]
    return float(grid[int(np.argmin(costs))])


def _secant(rep: WindowReplay, ratio: float, mu_k: float, rel: float,
            iterations: int = 6) -> tuple[float, float]:
    """mu_k where the tail's mean torque gap vanishes along mu_s = ratio*mu_k, and the gap's
    slope d(gap)/d(mu_k) there [N*m].

    Secant steps from ``mu_k*(1 -+ rel)``, each at most 10% of mu_k, then bisection once the
    root is bracketed: the gap is monotone in mu_k but not smooth (a stick-slip regime
    starting or ending moves the mean torque by a step)."""
    tol = 0.25 * rep.tail_sigma()
    pts = [(k, rep.tail_gap(ratio * k, k)) for k in mu_k * np.array([1.0 - rel, 1.0 + rel])]
    for _ in range(iterations):
        pts.sort()
        lo = [p for p in pts if p[1] > 0.0]
        hi = [p for p in pts if p[1] <= 0.0]
        if lo and hi:  # bracketed (the gap falls with mu_k): the closest pair
            (k0, g0), (k1, g1) = max(lo), min(hi)
            k = k0 - g0 * (k1 - k0) / (g1 - g0) if g1 != g0 else 0.5 * (k0 + k1)
            k = min(max(k, k0 + 0.1 * (k1 - k0)), k1 - 0.1 * (k1 - k0))
        else:
            (k0, g0), (k1, g1) = pts[0], pts[-1]
            slope = (g1 - g0) / (k1 - k0) if k1 != k0 else -1.0
            slope = slope if slope < 0.0 else -abs(g0 / max(k0, 1e-6))
            k_near, g_near = min(pts, key=lambda p: abs(p[1]))
            step = -g_near / slope
            k = k_near + float(np.clip(step, -0.1 * k_near, 0.1 * k_near))
        g = rep.tail_gap(ratio * k, k)
        pts.append((k, g))
        if abs(g) <= tol:
            break
    pts.sort()
    k_best, _ = min(pts, key=lambda p: abs(p[1]))
    near = sorted(pts, key=lambda p: abs(p[0] - k_best))[:3]
    ks, gs = np.array([p[0] for p in near]), np.array([p[1] for p in near])
    slope = float(np.polyfit(ks, gs, 1)[0]) if np.ptp(ks) > 0 else float("nan")
    return float(k_best), slope if slope < 0.0 else float("nan")


def _row(costs: CostCache, mu_k: float, ratios: np.ndarray) -> ScannedRow:
    """The head's costs along mu_s = ratios*mu_k, the ratios from :data:`RATIO_MIN` and mu_s
    up to :data:`MU_S_MAX`."""
    mu_s = mu_k * ratios[ratios >= RATIO_MIN]
    mu_s = mu_s[mu_s <= MU_S_MAX]
    if mu_s.size == 0:
        raise ValueError(f"mu_k = {mu_k:.3g} leaves no mu_s between {RATIO_MIN:g} mu_k and "
                         f"the plant's maximum {MU_S_MAX:g}")
    return costs.row(mu_k, mu_s)


def edge_of(row: ScannedRow, hull_top: float, ratio_max: float) -> str:
    """Why mu_s is not bounded above when the likelihood set of ``row`` reaches ``hull_top``
    [-], or "" (:attr:`WindowFit.mu_s_edge`): the set holds the row's last trial, and that
    trial is the last of the range (within one fine step)."""
    top = min(ratio_max * row.fixed, MU_S_MAX)
    last = float(row.grid.max())
    if hull_top < last or last < top - FINE_RATIO_STEP * row.fixed:
        return ""
    limit = (f"the plant's maximum {MU_S_MAX:g}" if top == MU_S_MAX else
             f"ratio_max = {ratio_max:g} times mu_k; StartupConfig(ratio_max=...) tries "
             "further")
    return (f"the fit does not bound mu_s: it fits as well up to the largest value tried, "
            f"{top:.3f} ({limit})")


def _likelihood_set(row: ScannedRow, bound: float) -> tuple[float, float]:
    inside = row.grid[row.cost <= row.min_cost + bound]
    return float(inside.min()), float(inside.max())


def fit_window(rep: WindowReplay, coulomb: float, damping: float, k_t: float,
               ratio_max: float = 2.5) -> WindowFit:
    """The joint fit of mu_s and mu_k to a window (module docstring).

    Raises
    ------
    FmuError, ValueError
        When a replay fails (the caller turns it into a reason).
    """
    guess = torque_and_drag_guess(rep, coulomb, damping, k_t)
    # the first motion seen lies up to one sample after the switch-on; coarse, then fine
    # once the friction is roughly known (the head's fit trades the instant for friction)
    dt = 1.0 / rep.fs
    rep.t_on = _onset(rep, 1.5 * guess, guess, rep.t_on - 0.5 * dt, 0.75 * dt,
                      max(CONTROLLER_STEP, 0.1 * dt))
    mu_k1, _ = _secant(rep, 1.5, guess, 0.04)
    # the coarse row again when the instant moved: a row costed at a wrong instant is the
    # instant's error, nearly flat in mu_s, and its plateau says nothing of mu_s
    for _ in range(ONSET_ROUNDS):
        coarse = _row(CostCache(lambda ms, mk: rep.head_cost(ms, mk)), mu_k1,
                      np.arange(RATIO_MIN, ratio_max + 1e-9, COARSE_RATIO_STEP))
        ratio = coarse.plateau(PLATEAU) / mu_k1
        t_on = rep.t_on
        rep.t_on = _onset(rep, ratio * mu_k1, mu_k1, rep.t_on, max(0.15, 0.1 * dt),
                          CONTROLLER_STEP)
        if abs(rep.t_on - t_on) < 0.5 * CONTROLLER_STEP:
            break
    costs = CostCache(lambda ms, mk: rep.head_cost(ms, mk))
    mu_k2, slope = _secant(rep, ratio, mu_k1, 0.02)
    half_k = (Z90 * math.sqrt(2.0) * rep.tail_sigma() / abs(slope) if math.isfinite(slope)
              else 0.05 * mu_k2)
    ratios = fine_grid(ratio, FINE_RATIO_HALF, FINE_RATIO_STEP, RATIO_MIN - 1e-9, ratio_max)
    rows = [_row(costs, k, ratios) for k in (mu_k2, mu_k2 - half_k, mu_k2 + half_k)]
    best = rows[0].min_cost
    n_ch = len(rep.channels)
    # the likelihood-ratio bound in cost units: chi2/N_eff per channel of noise, scaled up
    # where the best replay leaves more than the noise (the misfit is then the error's scale)
    bound = CHI2_90 / rep.n_eff * max(1.0, best / n_ch) * n_ch
    lo_c, hi_c = _likelihood_set(rows[0], bound)
    mu_s = 0.5 * (lo_c + hi_c) if hi_c > lo_c else best_plateau(rows[0].grid, rows[0].cost,
                                                                PLATEAU)
    hull = [_likelihood_set(r, bound) for r in rows]
    edge = max((edge_of(r, h[1], ratio_max) for h, r in zip(hull, rows)), key=len)
    return WindowFit(rep.drive, float(mu_s), float(mu_k2),
                     (min(h[0] for h in hull), max(h[1] for h in hull)),
                     (mu_k2 - half_k, mu_k2 + half_k), best / n_ch,
                     rep.relative_misfit(float(mu_s), float(mu_k2)), rep.t_on,
                     [coarse, *rows], rep.evaluations, guess, bound, edge)


def safe_fit(rep: WindowReplay, coulomb: float, damping: float, k_t: float,
             ratio_max: float) -> tuple[WindowFit | None, str]:
    """:func:`fit_window`, or None and why a replay failed."""
    try:
        return fit_window(rep, coulomb, damping, k_t, ratio_max), ""
    except (FmuError, ValueError) as exc:
        return None, f"a replay failed: {' '.join(str(exc).split())}"


__all__ = ["WindowFit", "Z90", "fit_window", "onset_grid", "safe_fit",
           "torque_and_drag_guess"]
