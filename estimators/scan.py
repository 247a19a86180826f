"""One scan of a cost over the two friction factors (mu_s, mu_k): coarse rows, fine rows, the
best plateau and the likelihood hull.

A start-up from rest is fitted by running a model of the string at fixed frictions and
comparing it with the record: a cost J(mu_s, mu_k) >= 0 per trial pair (a mean squared
error, or minus twice a log-likelihood over N samples divided by N). Each trial is a run of an
FMU, so the scan is made of rows, costed once per pair:

- :class:`CostCache` evaluates J once per (mu_s, mu_k) pair and returns the stored value
  afterwards (a fine row runs through its coarse minimum; rows overlap when they are extended
  or scanned again);
- :class:`ScannedRow` is one line of the plane: J along mu_s at a fixed mu_k (a *row*,
  :meth:`CostCache.row`) or along mu_k at a fixed mu_s (a *column*, :meth:`CostCache.column`);
- :func:`fine_grid` is ``centre +- half_width`` in ``step`` inside (lower, upper];
  :func:`coarse_grid` mu_s from mu_k + step to ``ratio_max`` mu_k, the physical range;
- :func:`extended_row` is a fine row extended by its half-width on the side of its minimum
  while the minimum lies on its edge (mu_s moves with mu_k, not always in proportion);
- :func:`best_plateau`: J is piecewise constant in mu_s (whether a node breaks free in a given
  solver step), so the estimate is the midpoint of the run of grid points around the minimum
  whose cost is within ``plateau * (median - min)`` of it, not the minimum's grid point;
- :func:`likelihood_hull`: a 90% interval of mu_s as the hull over the fine rows of the trial
  values whose cost is within a likelihood-ratio ``bound`` of their row's minimum (rows over
  an interval of mu_k carry its uncertainty into mu_s whole), and of any coarse trial within
  the bound of the best fit (another valley that fits as well); where a fine row's set reaches
  its grid's edge, the hull reaches the first coarse trial outside the bound on that side;
- :class:`Scan` holds the cache and the rows scanned so far (keyed by mu_k): its
  :meth:`~Scan.coarse_rows` scan mu_s over a coarse grid on each mu_k row and return the best
  coarse pair, :meth:`~Scan.fine_rows` scan extended fine rows around that pair, centred on its
  mu_s scaled with mu_k (mu_s/mu_k held), and :meth:`~Scan.result` gives a
  :class:`ScanResult`: the best plateau on a chosen row and the likelihood hulls of mu_s and
  mu_k.

Users. The hybrid's replay (:mod:`estimators.hybrid.replay`) scans coarse and fine at the
RDF's mu_k, checks the best replay's residual, then scans fine rows across the RDF's mu_k
interval (or, refused at that mu_k, coarse rows at the interval's ends and fine rows across
it) and takes the hull. The observer's start-up stage (:mod:`estimators.observer_startup`)
scans coarse rows of mu_k around law (13)'s limit, then refines by single rows and a column.

A joint (mu_s, mu_k) fit, e.g. a field start-up estimator replaying a 60-180 s window from
rest through the plant FMU, is these calls and nothing else::

    scan = Scan(CostCache(cost))                     # cost(mu_s, mu_k): one replay
    mu_s_0, mu_k_0 = scan.coarse_rows(mu_k_rows, lambda k: coarse_grid(k, 0.01, 2.5))
    best = scan.fine_rows(fine_mu_k_rows, (mu_s_0, mu_k_0), 0.02, 0.01, 0.001, 10)
    fit = scan.result(best.fixed, plateau=0.02, bound=CHI2_90 / n_eff)
    fit.mu_s, fit.mu_k, fit.interval, fit.mu_k_interval

with ``n_eff`` the independent samples per channel. Units: the frictions are dimensionless;
the cost and the bound in the cost's own units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Iterable, Literal, Sequence

import numpy as np

from harness.model_variables import plant_variable

#: The largest mu_s DrillString.fmu takes (its model description's maximum) [-]: a trial above
#: it fails in the plant, so no row goes there.
MU_S_MAX = float(plant_variable("mu_s").max or math.inf)

#: chi2 with one degree of freedom at 0.90: the likelihood-ratio bound of a 90% interval,
#: times 1/N_eff for a cost that is -2 log-likelihood / N.
CHI2_90 = 2.705543454095404

#: J(mu_s, mu_k): the cost of one trial pair.
Cost = Callable[[float, float], float]


@dataclass(frozen=True, eq=False)
class ScannedRow:
    """The costs along one line of the (mu_s, mu_k) plane.

    Attributes
    ----------
    grid : ndarray
        The trial values of the scanned friction [-].
    cost : ndarray
        The cost of each trial, same length.
    fixed : float
        The other friction, held [-]: mu_k for a row, mu_s for a column.
    along : "mu_s" or "mu_k"
        Which friction ``grid`` holds.
    """

    grid: np.ndarray
    cost: np.ndarray
    fixed: float
    along: Literal["mu_s", "mu_k"] = "mu_s"

    @property
    def i_min(self) -> int:
        """Index of the lowest cost (the first, on ties)."""
        return int(np.argmin(self.cost))

    @property
    def best(self) -> float:
        """The grid value of the lowest cost [-]."""
        return float(self.grid[self.i_min])

    @property
    def min_cost(self) -> float:
        return float(np.min(self.cost))

    def plateau(self, share: float) -> float:
        """:func:`best_plateau` of this row [-]."""
        return best_plateau(self.grid, self.cost, share)

    def joined(self, other: "ScannedRow") -> "ScannedRow":
        """This row followed by ``other`` (the same line, further along it)."""
        return ScannedRow(np.r_[self.grid, other.grid], np.r_[self.cost, other.cost],
                          self.fixed, self.along)


class CostCache:
    """A cost function of (mu_s, mu_k), evaluated once per pair.

    Attributes
    ----------
    values : dict
        ``(mu_s, mu_k) -> cost`` of every pair evaluated, in order.
    trying : (float, float) or None
        The pair last sent to the cost function: the one that failed, when it raised.
    """

    def __init__(self, cost: Cost) -> None:
        self._cost = cost
        self.values: dict[tuple[float, float], float] = {}
        self.trying: tuple[float, float] | None = None

    def __call__(self, mu_s: float, mu_k: float) -> float:
        key = (float(mu_s), float(mu_k))
        if key not in self.values:
            self.trying = key
            self.values[key] = float(self._cost(*key))
        return self.values[key]

    @property
    def evaluations(self) -> int:
        """How many pairs the cost function has been run on."""
        return len(self.values)

    def row(self, mu_k: float, mu_s: np.ndarray) -> ScannedRow:
        """The costs at trial values ``mu_s`` at fixed ``mu_k``, in order."""
        grid = np.asarray(mu_s, dtype=float)
        return ScannedRow(grid, np.array([self(m, mu_k) for m in grid], dtype=float),
                          float(mu_k))

    def column(self, mu_s: float, mu_k: np.ndarray) -> ScannedRow:
        """The costs at trial values ``mu_k`` at fixed ``mu_s``, in order."""
        grid = np.asarray(mu_k, dtype=float)
        return ScannedRow(grid, np.array([self(mu_s, k) for k in grid], dtype=float),
                          float(mu_s), "mu_k")


def fine_grid(centre: float, half_width: float, step: float, lower: float,
              upper: float = math.inf) -> np.ndarray:
    """``centre +- half_width`` in steps of ``step``, kept inside (lower, upper] [-] (mu_s above
    mu_k: ``lower`` is the row's mu_k)."""
    k = int(round(half_width / step))
    g = centre + step * np.arange(-k, k + 1)
    return g[(g > lower) & (g <= upper + 1e-12)]


def coarse_grid(mu_k: float, step: float, ratio_max: float) -> np.ndarray:
    """mu_s from ``mu_k + step`` up to ``ratio_max * mu_k`` in ``step`` [-]: the physical range
    of a row (each value ``mu_k + i * step``, not accumulated)."""
    count = int(math.floor((ratio_max - 1.0) * mu_k / step + 1e-9))
    return mu_k + step * np.arange(1, count + 1)


def best_plateau(grid: np.ndarray, cost: np.ndarray, plateau: float) -> float:
    """Midpoint of the run of grid points around the minimum whose cost is within
    ``plateau * (median - min)`` of it."""
    i = int(np.argmin(cost))
    tol = cost[i] + plateau * max(float(np.median(cost)) - float(cost[i]), 0.0)
    lo = hi = i
    while lo > 0 and cost[lo - 1] <= tol:
        lo -= 1
    while hi < len(cost) - 1 and cost[hi + 1] <= tol:
        hi += 1
    return 0.5 * float(grid[lo] + grid[hi])


def extended_row(costs: CostCache, mu_k: float, centre: float, half_width: float, step: float,
                 max_extensions: int) -> ScannedRow:
    """A fine row :func:`fine_grid` ``(centre, half_width, step, mu_k)`` at ``mu_k``, extended
    by its half-width (in ``step``) on the side of its minimum while that minimum lies on its
    edge, at most ``max_extensions`` times and never to mu_s <= mu_k."""
    row = costs.row(mu_k, fine_grid(centre, half_width, step, mu_k))
    width = max(1, int(round(half_width / step)))
    for _ in range(max_extensions):
        i = row.i_min
        if 0 < i < row.grid.size - 1:
            break
        if i == 0:
            more = row.grid[0] - step * np.arange(width, 0, -1)
            more = more[more > mu_k]
            if more.size == 0:
                break
            row = costs.row(mu_k, more).joined(row)
        else:
            row = row.joined(costs.row(mu_k, row.grid[-1] + step * np.arange(1, width + 1)))
    return row


def likelihood_hull(fine: Iterable[ScannedRow], coarse: Iterable[ScannedRow], mu_s: float,
                    j_best: float, bound: float) -> tuple[float, float]:
    """The hull of ``mu_s`` and of every trial within ``bound`` of its fine row's minimum or,
    for a coarse trial, of the best fit's cost ``j_best`` (module docstring) [-]."""
    lo, hi = mu_s, mu_s
    open_below = open_above = False
    for row in fine:
        inside = row.cost <= row.min_cost + bound
        lo, hi = min(lo, float(row.grid[inside].min())), max(hi, float(row.grid[inside].max()))
        open_below, open_above = open_below or bool(inside[0]), open_above or bool(inside[-1])
    for row in coarse:
        within = np.flatnonzero(row.cost <= j_best + bound)
        if within.size == 0:
            continue
        first, last = int(within[0]), int(within[-1])
        # a fine row whose set reaches its edge does not bound the interval there (a flat
        # cost): it reaches the first coarse trial outside the set, where the bound is crossed
        if open_below:
            first = max(first - 1, 0)
        if open_above:
            last = min(last + 1, row.grid.size - 1)
        lo, hi = min(lo, float(row.grid[first])), max(hi, float(row.grid[last]))
    return lo, hi


@dataclass(frozen=True, eq=False)
class ScanResult:
    """What a scan found, on a chosen fine row.

    Attributes
    ----------
    mu_s : float
        The best plateau's midpoint on the row [-].
    mu_k : float
        The row's mu_k [-].
    cost : float
        The row's lowest cost.
    interval : (float, float)
        :func:`likelihood_hull` of mu_s over every fine and coarse row [-].
    mu_k_interval : (float, float)
        The fine rows' mu_k whose lowest cost is within the bound of ``cost`` [-] (the profile
        likelihood of mu_k, as far as the rows reach).
    coarse, fine : dict
        ``mu_k -> ScannedRow`` of every row scanned.
    evaluations : int
        Cost evaluations (pairs) of the whole scan.
    """

    mu_s: float
    mu_k: float
    cost: float
    interval: tuple[float, float]
    mu_k_interval: tuple[float, float]
    coarse: dict[float, ScannedRow]
    fine: dict[float, ScannedRow]
    evaluations: int


@dataclass
class Scan:
    """A scan in progress: the cost cache and the rows scanned so far (module docstring).

    Attributes
    ----------
    costs : CostCache
    coarse, fine : dict
        ``mu_k -> ScannedRow`` in the order scanned (a row scanned again replaces the first
        in its place).
    """

    costs: CostCache
    coarse: dict[float, ScannedRow] = field(default_factory=dict)
    fine: dict[float, ScannedRow] = field(default_factory=dict)

    def coarse_rows(self, mu_ks: Iterable[float],
                    grid: Callable[[float], np.ndarray]) -> tuple[float, float]:
        """Scan ``grid(mu_k)`` on each row ``mu_k``; the best coarse pair so far, (mu_s, mu_k)."""
        for k in mu_ks:
            self.coarse[float(k)] = self.costs.row(float(k), grid(float(k)))
        return self.best_coarse()

    def best_coarse(self) -> tuple[float, float]:
        """(mu_s, mu_k) of the lowest coarse cost (the first row's, on ties)."""
        rows = list(self.coarse.values())
        i = int(np.argmin(np.concatenate([r.cost for r in rows])))
        for r in rows:
            if i < r.grid.size:
                return float(r.grid[i]), r.fixed
            i -= r.grid.size
        raise AssertionError("unreachable: argmin lies in a row")

    def fine_rows(self, mu_ks: Sequence[float], anchor: tuple[float, float], anchor_half: float,
                  half_width: float, step: float, max_extensions: int) -> ScannedRow:
        """An :func:`extended_row` at each ``mu_k`` not scanned yet, centred on the anchor's
        mu_s scaled with mu_k (``mu_s_0 * mu_k / mu_k_0``), ``anchor_half`` wide on the anchor's
        own row and ``half_width`` on the others; the best fine row so far."""
        m_0, k_0 = anchor
        for k in map(float, mu_ks):
            if k not in self.fine:
                self.fine[k] = extended_row(self.costs, k, m_0 * k / k_0,
                                            anchor_half if k == k_0 else half_width, step,
                                            max_extensions)
        return self.best_fine()

    def best_fine(self) -> ScannedRow:
        """The fine row of the lowest cost (the first scanned, on ties)."""
        return min(self.fine.values(), key=lambda r: r.min_cost)

    def result(self, mu_k: float, plateau: float, bound: float) -> ScanResult:
        """The best plateau on the fine row ``mu_k`` and the likelihood hulls at ``bound``."""
        row = self.fine[mu_k]
        mu_s = row.plateau(plateau)
        j_best = row.min_cost
        near = [k for k, r in self.fine.items() if r.min_cost <= j_best + bound]
        return ScanResult(mu_s, row.fixed, j_best,
                          likelihood_hull(self.fine.values(), self.coarse.values(), mu_s, j_best,
                                          bound),
                          (min(near), max(near)), dict(self.coarse), dict(self.fine),
                          self.costs.evaluations)


__all__ = ["CHI2_90", "MU_S_MAX", "Cost", "CostCache", "Scan", "ScanResult", "ScannedRow", "best_plateau",
           "coarse_grid", "extended_row", "fine_grid", "likelihood_hull"]
