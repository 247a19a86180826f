"""No silently wrong number: each situation of issue 13 ends in an estimate within the method's
accuracy (with an interval holding the truth), in None with a reason, or in an
EstimationError that names the real problem.

Situations: the RDF's omega_c on 60 rpm stick-slip records; the observer's and the ML
estimator's mu_s on steady rotation; band-limited noise at 10 dB for the RDF; a single NaN; a
time gap; a record without bitDepth; a record too short for the method. The record checks are
one module (estimators/checks.py) shared by the estimators; tests/test_contract.py shows each
check on every listed method.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import harness
from estimators import EstimationError, get_estimator
from estimators.checks import Requirements, check_record
from estimators.rdf import estimate as rdf_estimate
from harness.simulation import simulate_with_truth
from harness.units import RPM
from workflows.cases import case as paper_case

CASE1 = paper_case("1").start_values
#: A point of the coverage prior where the string rotates steadily at 60 rpm (found in the
#: prior's draws: the whole string above omega_c after the start-up).
STEADY = {"mu_s": 0.381, "mu_k": 0.267, "bitDepth": 2341.0}


@pytest.fixture(scope="module")
def case1():
    return simulate_with_truth(CASE1, 120.0)[0]


# ---- the record checks ----------------------------------------------------------------------
# A NaN, a gap, time going back, a missing bitDepth and a record too short are checked on every
# listed method by tests/test_contract.py; here, what is particular to a method.


def test_every_missing_parameter_is_named(case1):
    keep = {k: v for k, v in case1.parameters.items()
            if k not in ("bha.od", "k_t", "omega_c", "J_TD")}
    rec = replace(case1, parameters=keep, start_values={})
    with pytest.raises(EstimationError, match=r"has no bha\.od, omega_c, k_t, J_TD:"):
        get_estimator("observer")(rec)
    with pytest.raises(EstimationError, match=r"has no bha\.od, k_t:"):
        get_estimator("rdf")(rec)
    # a known k_t given to the RDF is not needed from the record
    from estimators.rdf import RdfConfig
    with pytest.raises(EstimationError, match=r"has no bha\.od: "):
        rdf_estimate(rec, RdfConfig(k_t=0.1))
    with pytest.raises(EstimationError, match=r"has no bha\.od: "):
        get_estimator("ml")(rec)


def test_rdf_too_short_names_what_the_march_consumes(case1):
    short = replace(case1, time=case1.time[:250], tau_m=case1.tau_m[:250],
                    omega_td=case1.omega_td[:250], tau_surface=case1.tau_surface[:250])
    with pytest.raises(EstimationError, match="the march of this 2500 m string consumes"):
        get_estimator("rdf")(short)


def test_missing_channel_and_another_rate():
    t = np.arange(0.0, 10.0, 0.02)
    rec = harness.Record(time=t, tau_m=np.ones(t.size), omega_td=np.ones(t.size),
                         sample_rate=100.0)
    req = Requirements("the test method", ("tau_m", "omega_td"), well=False)
    with pytest.raises(EstimationError, match=r"samples come every|jumps by 0\.02 s"):
        check_record(rec, req)
    with pytest.raises(EstimationError, match="has no tau_surface, which the test method reads"):
        check_record(rec, Requirements("the test method", ("tau_surface",), well=False))


# ---- identification ----------------------------------------------------------------------
STICK_SLIP = {"case1": CASE1, "case2": paper_case("2").start_values}


@pytest.mark.parametrize("name", sorted(STICK_SLIP))
def test_rdf_omega_c_on_60_rpm_stick_slip_is_not_identified(name):
    """Noise-free 60 rpm stick-slip: the dichotomy's jump lies at 8.6-9 rpm for a true 14 rpm
    (where the string stops, not omega_c); the record does not bound omega_c from above, so it
    is None, with a reason naming the interval it does allow (which holds the truth)."""
    rec = simulate_with_truth(STICK_SLIP[name], 120.0)[0]
    est = rdf_estimate(rec)
    assert est.omega_c is None and "omega_c" not in est.intervals
    why = est.reasons["omega_c"]
    assert "omega_c lies between" in why and "omega_c_excitation" in why, why
    lo, hi = est.diagnostics["omega_c_interval"]
    assert lo <= rec.true_friction["omega_c"] <= hi
    assert est.diagnostics["omega_c_hat"] < 10 * RPM  # the old silently returned value
    # mu_k stands, with an interval holding the truth
    lo, hi = est.intervals["mu_k"]
    assert lo <= rec.true_friction["mu_k"] <= hi and hi - lo < 0.01 * est.mu_k


def test_rdf_band_limited_noise_at_10_db():
    """White noise low-passed at 5 Hz, 10 dB: the second differences of lag 1 read about 100
    N.m for 4.2 kN.m (the old refusal 'never rotates freely'); the noise estimate now finds it
    band-limited at its sigma. The noise averages less than white noise does, so one record's
    mu_k spreads by about 3% (20 seeds: std 3.1%, against 1% for white noise) and what holds
    each number is its interval, 10-19% wide here: over seeds 0-9 the 90% interval holds the
    truth in at least 8 (fewer has a probability under 7% for a calibrated interval), every
    estimate lies within one interval width of the truth, and the mean shows no bias beyond
    three standard errors."""
    rec = simulate_with_truth(CASE1, 120.0)[0]
    errors, covered = [], 0
    for seed in range(10):
        noisy = harness.add_noise(rec, 10.0, seed, bandwidth=5.0)
        est = rdf_estimate(noisy)
        noise = est.diagnostics["noise"]["tau0"]
        assert not noise.white and noise.bandwidth == pytest.approx(5.0, rel=0.5), seed
        assert noise.sigma == pytest.approx(noisy.noise["sigma"]["tau_surface"], rel=0.2), seed
        lo, hi = est.intervals["mu_k"]
        covered += lo <= 0.187 <= hi
        assert abs(est.mu_k - 0.187) < hi - lo, (seed, est.mu_k, lo, hi)
        errors.append(est.mu_k / 0.187 - 1.0)
    err = np.array(errors)
    assert covered >= 8, covered
    assert abs(err.mean()) < 3.0 * err.std(ddof=1) / np.sqrt(err.size), err


def test_rdf_noise_below_what_second_differences_see_is_named():
    """Noise band-limited at 2 Hz is not resolved by the lags: the refusal says that it may be
    the cause rather than blaming the string alone."""
    rec = simulate_with_truth(CASE1, 120.0)[0]
    with pytest.raises(EstimationError, match="band-limited below about"):
        rdf_estimate(harness.add_noise(rec, 10.0, 0, bandwidth=2.0))


@pytest.fixture(scope="module")
def steady():
    rec, truth = simulate_with_truth(STEADY, 600.0)
    late = truth.time > 60.0
    assert truth.min_omega[late].min() > 14 * RPM  # the whole string rotates: steady
    return rec


def test_observer_mu_s_on_steady_rotation_is_not_identified(steady):
    est = get_estimator("observer")(steady)
    assert est.mu_s is None and "mu_s" not in est.intervals
    assert "rotates steadily" in est.reasons["mu_s"]
    # what used to be returned: the limit of a law that had nothing to adapt to
    assert est.diagnostics["mu_s_unidentified"] is not None
    # mu_k stands, within its interval (measured -4.8%: the observer's own string still
    # enters the stick band now and then, docs/observer.md "Intervals")
    lo, hi = est.intervals["mu_k"]
    assert lo <= STEADY["mu_k"] <= hi and abs(est.mu_k / STEADY["mu_k"] - 1) < 0.1


def test_ml_on_steady_rotation_is_not_identified(steady):
    """The network used to return a mu_s anywhere from 0.01 to 0.7 on steady rotation; its
    mu_k there is an extrapolation too (+6.6% noise-free, +9% at 10 dB on this record, outside
    the interval calibrated on stick-slip records): both None, with the reasons."""
    for noisy in (steady.head(120.0), harness.add_noise(steady.head(120.0), 10.0, 3)):
        est = get_estimator("ml")(noisy)
        assert est.mu_s is None and "rotates steadily" in est.reasons["mu_s"]
        assert est.mu_k is None and "extrapolates" in est.reasons["mu_k"]
        assert est.intervals == {}
        assert abs(est.diagnostics["mu_k_unidentified"] / STEADY["mu_k"] - 1) > 0.05


def test_observer_on_a_record_shorter_than_its_calibration(case1):
    """120 s: the adaptation has not settled (measured at 10 dB, seed 1: mu_s 0.2985, mu_k
    0.1923 for 0.34, 0.187, the calibrated interval of mu_k [0.1877, 0.2453] missing the truth):
    nothing identified, the reason names the length, the values stay in the diagnostics."""
    est = get_estimator("observer")(harness.add_noise(case1, 10.0, 1, ["tau_m", "omega_td"]))
    assert est.mu_s is None and est.mu_k is None and est.intervals == {}
    assert "the record lasts 120 s" in est.reasons["mu_k"] and "540 s" in est.reasons["mu_s"]
    assert est.diagnostics["mu_k_unidentified"] > 0
