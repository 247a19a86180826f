"""The hybrid's closed-loop replay of the start-up (``replay | mu_k``, estimators/hybrid/replay.py).

The replay's mu_s is checked against the friction the record was simulated with (known here,
never read by the estimator), at the RDF's mu_k; its refusals name what is missing or why the
replay does not describe the record.
"""

from dataclasses import replace

import numpy as np
import pytest

import harness
from estimators.hybrid import HybridConfig, estimate
from estimators.hybrid.estimator import ML_SOURCE, OBSERVER_SOURCE
from estimators.hybrid.replay import REPLAY_SOURCE, ReplayConfig, replay_fit
from estimators.rdf import estimate as rdf_estimate
from harness.model_variables import plant_variable
from workflows.cases import CASES


def _fit(rec, cfg=None):
    rdf = rdf_estimate(rec.head(min(120.0, rec.duration), measured=True))
    return replay_fit(rec, rdf.mu_k, rdf.intervals["mu_k"], cfg)


def test_a_simulated_record_carries_the_constant_set_point_it_ran_with():
    given = harness.simulate({**CASES["1"].start_values, "omega_sp": 5.5}, 1.0)
    assert given.meta["omega_sp"] == 5.5
    default = harness.simulate(CASES["1"].start_values, 1.0)
    assert default.meta["omega_sp"] == pytest.approx(float(plant_variable("omega_sp").start))
    scheduled = harness.simulate(CASES["1"].start_values, 1.0, inputs=lambda t: {"omega_sp": 3.0})
    assert "omega_sp" not in scheduled.meta


@pytest.mark.parametrize("name,depth", [("2", None), ("1", 2200.0), ("1-text", None)])
def test_noise_free_replay_finds_mu_s_within_half_a_percent(name, depth):
    case = CASES[name]
    sv = dict(case.start_values, **({"bitDepth": depth} if depth else {}))
    fit = _fit(harness.simulate(sv, 120.0))
    assert fit.mu_s == pytest.approx(case.mu_s, rel=0.005), fit.reason
    assert fit.interval[0] <= case.mu_s <= fit.interval[1]
    assert max(fit.residual_ratio.values()) < 1.0


@pytest.mark.parametrize("name", ["1", "2", "1-text"])
def test_at_10_db_the_replay_holds_mu_s_within_2_percent_and_covers_it(name):
    case = CASES[name]
    clean = harness.simulate(case.start_values, 120.0)
    for seed in (0, 1):
        fit = _fit(harness.add_noise(clean, 10.0, seed))
        assert fit.mu_s == pytest.approx(case.mu_s, rel=0.02), (seed, fit.reason)
        assert fit.interval[0] <= case.mu_s <= fit.interval[1]


def test_a_low_mu_k_within_its_interval_still_finds_the_valley():
    """Given mu_k 2% low (the truth inside its interval), a scan at that mu_k alone finds
    another valley (case 1 at 10 dB: +34%); the rows across the interval find the true one."""
    case = CASES["1"]
    rec = harness.add_noise(harness.simulate(case.start_values, 120.0), 10.0, 0)
    k = 0.98 * case.mu_k
    alone = replay_fit(rec, k, (k, k))
    assert alone.mu_s is None and alone.held_back > 1.2 * case.mu_s
    fit = replay_fit(rec, k, (0.96 * case.mu_k, 1.003 * case.mu_k))
    assert fit.mu_s == pytest.approx(case.mu_s, rel=0.015), fit.reason
    assert fit.mu_k == pytest.approx(case.mu_k, rel=0.006)


def test_the_replay_runs_the_records_own_controller():
    """Under zTorque the stick-slip is gone after the start-up, but the breakaway from rest is
    the same physics: the replay runs the mode it was told."""
    case = CASES["2"]
    fit = _fit(harness.simulate({**case.start_values, "controlMode": "zTorque"}, 120.0))
    assert fit.mu_s == pytest.approx(case.mu_s, rel=0.01), fit.reason


def test_a_flat_fit_gives_a_wide_interval_that_still_covers():
    """Under zTorque nothing after the breakaway depends on mu_s: at 10 dB case 1's cost is
    flat within the likelihood bound from 0.27 to 0.33, past the fine rows' edges, and the best
    value is 12% low. The interval must say so (it reaches the first coarse trial outside the
    bound; before that rule it stopped at 0.332 with the truth 0.34 outside)."""
    case = CASES["1"]
    clean = harness.simulate({**case.start_values, "controlMode": "zTorque"}, 120.0)
    fit = _fit(harness.add_noise(clean, 10.0, 4))
    lo, hi = fit.interval
    assert lo <= case.mu_s <= hi
    assert hi - lo > 0.2 * case.mu_s


@pytest.mark.parametrize("name,factor,snr", [("bitDepth", 1.04, 10.0), ("omega_c", 1.1, 10.0),
                                              ("kp", 1.5, None)])
def test_a_record_the_model_does_not_describe_is_refused_by_its_residual(name, factor, snr):
    """A string 100 m deeper, a stick band 10% wider or a controller 50% stiffer than the record
    says: the best replay leaves a slow residual the noise does not explain (unchecked, such
    records read mu_s up to 16% off: benchmarks/replay_check.py)."""
    case = CASES["2"]
    claimed = float(plant_variable(name).start)
    clean = harness.simulate({**case.start_values, name: factor * claimed}, 120.0)
    rec = harness.add_noise(clean, snr, 0) if snr else clean
    rec = replace(rec, parameters={**rec.parameters, name: claimed})
    fit = _fit(rec)
    assert fit.mu_s is None and fit.interval is None
    assert "does not reproduce the record's start-up" in fit.reason
    assert max(fit.residual_ratio.values()) > ReplayConfig().residual_rejected


@pytest.fixture(scope="module")
def case1_30():
    return harness.simulate(CASES["1"].start_values, 30.0)


def _without(params, name):
    return {k: v for k, v in params.items() if k != name}


@pytest.mark.parametrize("change,words", [
    (lambda r: replace(r, meta=_without(r.meta, "omega_sp")), "speed set-point (meta omega_sp"),
    (lambda r: replace(r, parameters=_without(r.parameters, "kp")), "the record has no kp"),
    (lambda r: replace(r, parameters={**r.parameters, "controlMode": "torqueInput"}),
     "torque-input record has no controller"),
    (lambda r: replace(r, parameters={**r.parameters, "controlMode": "speedInput"}),
     "speed-input record has no controller"),
    (lambda r: replace(r, time=r.time + 100.0), "needs it from the set-point's start"),
    (lambda r: replace(r, omega_td=r.omega_td + 10.0), "does not start at rest"),
    (lambda r: r.head(10.0), "lasts 10 s; the replay fits the first 20 s"),
])
def test_a_record_it_cannot_replay_gives_none_with_the_reason(case1_30, change, words):
    fit = replay_fit(change(case1_30), 0.187, (0.186, 0.188))
    assert fit.mu_s is None and words in fit.reason


def test_the_hybrid_takes_the_replay_where_it_applies_and_reports_it():
    """A 120 s record at 10 dB: too short for the observer; the replay is decisive and the
    network's candidate is reported beside it."""
    case = CASES["2"]
    rec = harness.add_noise(harness.simulate(case.start_values, 120.0), 10.0, 3)
    est = estimate(rec)
    assert est.diagnostics["sources"]["mu_s"] == REPLAY_SOURCE
    cands = {c["source"]: c for c in est.diagnostics["candidates"]}
    assert cands[REPLAY_SOURCE]["decisive"] and cands[ML_SOURCE]["value"] is not None
    assert cands[OBSERVER_SOURCE]["value"] is None
    assert est.mu_s == cands[REPLAY_SOURCE]["value"]
    assert est.mu_s == pytest.approx(case.mu_s, rel=0.02)
    assert est.diagnostics["replay"]["channels"] == ("omega_td", "tau_m", "tau_surface")
    without = estimate(rec, HybridConfig(sources=(ML_SOURCE,)))
    assert without.diagnostics["sources"]["mu_s"] == ML_SOURCE
    assert np.isfinite(est.diagnostics["replay"]["runtime"])


def test_high_friction_stays_inside_the_plants_range_of_mu_s():
    """mu_k 0.45: the coarse row up to 2.5 mu_k would ask the plant for mu_s up to 1.13, above
    its maximum of 1, and every replay failed; the row stops at the maximum and the replay
    finds mu_s (noise-free, within half a percent as on the paper's cases)."""
    from estimators.scan import MU_S_MAX

    rec = harness.simulate(dict(CASES["1"].start_values, mu_s=0.75, mu_k=0.45), 120.0)
    fit = _fit(rec)
    assert fit.mu_s == pytest.approx(0.75, rel=0.005), fit.reason
    assert fit.interval[0] <= 0.75 <= fit.interval[1]
    assert max(float(np.max(r.grid)) for r in fit.coarse.values()) <= MU_S_MAX
