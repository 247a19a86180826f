"""The (mu_s, mu_k) scan of estimators/scan.py on analytic costs whose minimum, plateau and
likelihood-ratio sets are known by hand (no FMU): the cost cache, the grids, the best plateau,
a row's extension past its edge, and the likelihood hull (a bowl, a second valley the coarse
rows see, a flat cost past the fine rows' edges)."""

from __future__ import annotations

import numpy as np
import pytest

from estimators.scan import (CostCache, Scan, best_plateau, coarse_grid, extended_row, fine_grid,
                             likelihood_hull)

#: The bowls' centre and widths: J = ((mu_s - S)/SIGMA_S)^2 + ((mu_k - K)/SIGMA_K)^2, so with a
#: likelihood-ratio bound B a row's set is S +- SIGMA_S sqrt(B) and the rows' minima are within
#: B of the best for mu_k in K +- SIGMA_K sqrt(B).
S, K, SIGMA_S, SIGMA_K = 0.30, 0.17, 0.0104, 0.0025
BOUND = 1.0
STEP = 0.001


def bowl(mu_s: float, mu_k: float) -> float:
    return ((mu_s - S) / SIGMA_S) ** 2 + ((mu_k - K) / SIGMA_K) ** 2


def two_valleys(mu_s: float, mu_k: float) -> float:
    """The bowl, and a wider valley at mu_s 0.40 that fits 0.5 worse at its bottom: within the
    bound B = 1 of the best fit for |mu_s - 0.40| <= 0.02 sqrt(0.5) = 0.0141 on the row K."""
    second = ((mu_s - 0.40) / 0.02) ** 2 + ((mu_k - K) / SIGMA_K) ** 2 + 0.5
    return min(bowl(mu_s, mu_k), second)


def joint_scan(cost, fine_half: float = 0.03):
    """The joint scan of the module docstring: coarse rows 0.16, 0.17, 0.18, fine rows every
    0.001 of mu_k from 0.16 to 0.18."""
    scan = Scan(CostCache(cost))
    anchor = scan.coarse_rows([0.16, 0.17, 0.18], lambda k: coarse_grid(k, 0.01, 2.5))
    best = scan.fine_rows(list(np.linspace(0.16, 0.18, 21)), anchor, fine_half, fine_half,
                          STEP, 10)
    return anchor, scan.result(best.fixed, 0.02, BOUND)


def test_the_cache_runs_each_pair_once_and_names_the_one_that_failed():
    calls = []

    def cost(mu_s, mu_k):
        calls.append((mu_s, mu_k))
        if mu_s > 0.5:
            raise RuntimeError("diverged")
        return mu_s + mu_k

    costs = CostCache(cost)
    a = costs.row(0.2, [0.3, 0.4])
    b = costs.row(0.2, [0.4, 0.3, 0.35])
    assert calls == [(0.3, 0.2), (0.4, 0.2), (0.35, 0.2)] and costs.evaluations == 3
    assert list(b.cost) == [0.4 + 0.2, 0.3 + 0.2, 0.35 + 0.2] and a.fixed == 0.2
    column = costs.column(0.3, [0.2, 0.1])
    assert column.along == "mu_k" and list(column.cost) == [0.3 + 0.2, 0.3 + 0.1]
    assert len(calls) == 4  # (0.3, 0.2) came from the cache
    with pytest.raises(RuntimeError):
        costs.row(0.2, [0.45, 0.6])
    assert costs.trying == (0.6, 0.2)


def test_the_grids_are_exact_multiples_inside_their_bounds():
    g = fine_grid(0.30, 0.005, 0.001, lower=0.2975, upper=0.3035)
    assert g == pytest.approx([0.298, 0.299, 0.300, 0.301, 0.302, 0.303], abs=1e-12)
    c = coarse_grid(0.2, 0.01, 2.5)  # mu_k + 0.01 ... 2.5 mu_k = 0.5
    assert c.size == 30 and c[0] == 0.2 + 0.01 and c[-1] == pytest.approx(0.5, abs=1e-12)
    assert np.array_equal(c, 0.2 + 0.01 * np.arange(1, 31))


def test_the_plateau_midpoint_of_a_piecewise_constant_cost():
    """Cost 0.3 on mu_s 0.446-0.451, 30 elsewhere: the plateau's midpoint 0.4485, not the first
    grid point of the minimum; a lone lower point elsewhere is the minimum and wins."""
    def cost(mu_s, mu_k):
        return 0.3 if 0.4455 < mu_s < 0.4515 else 30.0

    row = CostCache(cost).row(0.28, fine_grid(0.45, 0.05, STEP, 0.28))
    assert row.best == pytest.approx(0.446, abs=1e-12)
    assert row.plateau(0.02) == pytest.approx(0.4485, abs=1e-12)
    grid = np.round(np.arange(0.40, 0.50001, 0.001), 3)
    lone = np.where((grid >= 0.446) & (grid <= 0.451), 0.3, 30.0)
    lone[grid == 0.420] = 0.29
    assert best_plateau(grid, lone, 0.02) == pytest.approx(0.420)


def test_a_minimum_on_a_rows_edge_extends_the_row_until_it_is_inside():
    """J = (mu_s - 0.35)^2 on a row 0.29-0.31: extended by 10 steps at a time, to 0.36, where
    the minimum 0.35 is inside; with two extensions allowed it stops at 0.33."""
    costs = CostCache(lambda s, k: (s - 0.35) ** 2)
    row = extended_row(costs, 0.2, 0.30, 0.01, STEP, 10)
    assert row.best == pytest.approx(0.35, abs=1e-12)
    assert row.grid.size == 71 and row.grid[-1] == pytest.approx(0.36, abs=1e-12)
    assert np.allclose(np.diff(row.grid), STEP)
    short = extended_row(costs, 0.2, 0.30, 0.01, STEP, 2)
    assert short.grid[-1] == pytest.approx(0.33, abs=1e-12) and short.i_min == short.grid.size - 1
    # downwards it stops at mu_k: mu_s > mu_k always
    low = extended_row(CostCache(lambda s, k: s), 0.2855, 0.29, 0.01, STEP, 10)
    assert low.grid[0] == pytest.approx(0.286, abs=1e-12) and low.grid.min() > 0.2855


def test_a_quadratic_bowl_gives_its_minimum_and_its_likelihood_ratio_intervals():
    """Coarse at 0.01, fine at 0.001 around the coarse minimum (the rows centred on its mu_s
    scaled with mu_k, 0.282-0.318): mu_s 0.30, mu_k 0.17, mu_s's set 0.30 +- 0.0104 (to a
    step), mu_k's rows within the bound 0.168-0.172 (|mu_k - 0.17| <= 0.0025)."""
    anchor, fit = joint_scan(bowl)
    assert anchor == pytest.approx((S, K), abs=1e-12)
    assert fit.mu_s == pytest.approx(S, abs=STEP / 2) and fit.mu_k == pytest.approx(K, abs=1e-12)
    lo, hi = fit.interval
    half = SIGMA_S * np.sqrt(BOUND)
    assert S - half - 1e-12 <= lo <= S - half + STEP and S + half - STEP <= hi <= S + half + 1e-12
    assert fit.mu_k_interval == pytest.approx((0.168, 0.172), abs=1e-12)
    assert len(fit.fine) == 21 and len(fit.coarse) == 3


def test_a_second_valley_that_fits_within_the_bound_widens_the_interval():
    """The fine rows stay in the bowl; the coarse row 0.17 finds the valley at 0.40 within the
    bound up to 0.41 (0.42 costs 1.5 > 1): the interval reaches it, the estimate does not move."""
    _, fit = joint_scan(two_valleys)
    assert fit.mu_s == pytest.approx(S, abs=STEP / 2)
    lo, hi = fit.interval
    assert S - SIGMA_S - 1e-12 <= lo <= S - SIGMA_S + STEP
    assert hi == pytest.approx(0.41, abs=1e-12)


def test_a_cost_flat_past_the_fine_rows_edges_reaches_the_first_coarse_trial_outside():
    """Within the bound on mu_s 0.255-0.345 (a nearly flat bottom), the fine row 0.28-0.32 is
    inside the bound end to end: it does not bound the interval, which reaches the first coarse
    trials outside the set, 0.25 and 0.35."""
    def flat(mu_s, mu_k):
        return (mu_s - S) ** 2 if abs(mu_s - S) < 0.045 else 100.0

    scan = Scan(CostCache(flat))
    anchor = scan.coarse_rows([K], lambda k: coarse_grid(k, 0.01, 2.5))
    scan.fine_rows([K], anchor, 0.02, 0.02, STEP, 10)
    fit = scan.result(K, 0.02, BOUND)
    assert fit.interval == pytest.approx((0.25, 0.35), abs=1e-12)
    fine = scan.fine[K]
    assert fine.grid[0] == pytest.approx(0.28, abs=1e-12)  # not extended: its minimum is inside
    # the same rows without the coarse ones: the fine row's own ends
    assert likelihood_hull([fine], [], fit.mu_s, fit.cost, BOUND) == pytest.approx(
        (0.28, 0.32), abs=1e-12)


def test_ties_go_to_the_first_row_scanned():
    scan = Scan(CostCache(lambda s, k: 1.0))
    assert scan.coarse_rows([0.2, 0.25], lambda k: k + np.array([0.1, 0.2])) == (0.2 + 0.1, 0.2)
    assert scan.fine_rows([0.25, 0.2], (0.4, 0.2), 0.005, 0.005, STEP, 0).fixed == 0.25
