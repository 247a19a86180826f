"""The torque-balance check of a record's noise model (estimators/noise_check.py).

The independent derivation: for a record whose noise the channels' estimates describe, the
slow power of tau_m - tau_surface - J_TD*omega_td' is what the noise models put there, so the
ratio is 1 within its sampling spread (about 230 degrees of freedom below 1 Hz over 116 s:
+-10%); noise band-limited below what second differences resolve leaves orders of magnitude
more.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import harness
from estimators import EstimationError
from estimators.noise_check import RATIO_LIMIT, torque_balance
from estimators.rdf import estimate as rdf_estimate
from workflows.cases import CASES

FS = 100.0


@pytest.fixture(scope="module")
def case1():
    return harness.simulate(dict(CASES["1"].start_values), 120.0)


def _ratio(rec, J_scale=1.0):
    J = float(rec.parameter("J_TD")) * J_scale
    return torque_balance(rec.tau_m, rec.tau_surface, rec.omega_td, J, FS).ratio


@pytest.mark.parametrize("bandwidth", [None, 5.0, 3.0])
def test_noise_the_estimates_resolve_balances_to_one(case1, bandwidth):
    for seed in range(3):
        ratio = _ratio(harness.add_noise(case1, 10.0, seed, bandwidth=bandwidth))
        assert ratio == pytest.approx(1.0, abs=0.15), (bandwidth, seed, ratio)


@pytest.mark.parametrize("bandwidth, snr", [(2.0, 10.0), (1.0, 10.0), (1.0, 30.0)])
def test_noise_below_what_second_differences_resolve_is_caught(case1, bandwidth, snr):
    for seed in range(3):
        ratio = _ratio(harness.add_noise(case1, snr, seed, bandwidth=bandwidth))
        assert ratio > 3 * RATIO_LIMIT, (bandwidth, snr, seed, ratio)


@pytest.mark.parametrize("mode", ["pi", "softTorque", "zTorque", "switching"])
def test_no_false_alarm_on_clean_records_under_any_control_mode(mode):
    rec = harness.simulate({**CASES["1"].start_values, "controlMode": mode}, 120.0)
    assert _ratio(rec) < RATIO_LIMIT, mode
    assert _ratio(harness.add_noise(rec, 30.0, 0)) < RATIO_LIMIT, mode


@pytest.mark.parametrize("J_scale", [0.8, 1.2])
def test_a_top_drive_inertia_20_percent_off_is_not_taken_for_noise(case1, J_scale):
    assert _ratio(case1, J_scale) < RATIO_LIMIT
    assert _ratio(harness.add_noise(case1, 10.0, 0), J_scale) < 1.2


def _lagged(rec, k):
    def lag(x):
        return np.concatenate([np.full(k, x[0]), x[:-k]])
    return replace(rec, tau_m=lag(rec.tau_m), tau_surface=lag(rec.tau_surface))


@pytest.mark.parametrize("variant", ["torques 200 ms late", "10 Hz logging", "tau_m 10% high"])
def test_sensor_imperfections_are_not_taken_for_noise(case1, variant):
    """What the refusal message says passes: a lag, a low rate, a scale between the torques,
    clean and at 10 dB."""
    from workflows.robustness import _decimated

    change = {"torques 200 ms late": lambda r: _lagged(r, 20),
              "10 Hz logging": lambda r: _decimated(r, 10),
              "tau_m 10% high": lambda r: replace(r, tau_m=1.1 * r.tau_m)}[variant]
    for rec in (case1, harness.add_noise(case1, 10.0, 0)):
        x = change(rec)
        c = torque_balance(x.tau_m, x.tau_surface, x.omega_td, float(x.parameter("J_TD")),
                           x.sample_rate)
        assert c.ratio < RATIO_LIMIT, (variant, c.ratio)


def test_the_observer_and_the_network_refuse_it_too(case1):
    """At 1 Hz the observer's mu_k lay above its interval in 3 of 3 seeds (+3.5 to +5.8%) and
    the network's mu_s below its interval in 1 of 3: both refuse such a record now."""
    from estimators import get_estimator

    rec600 = harness.simulate(dict(CASES["1"].start_values), 600.0)
    with pytest.raises(EstimationError, match="the observer cannot use the record"):
        get_estimator("observer")(harness.add_noise(rec600, 10.0, 0, bandwidth=1.0))
    with pytest.raises(EstimationError, match="the ML estimator cannot use the record"):
        get_estimator("ml")(harness.add_noise(case1, 10.0, 0, bandwidth=1.0))


def test_a_non_finite_sample_leaves_the_check_to_the_estimator(case1):
    tau = case1.tau_m.copy()
    tau[500] = np.nan
    assert torque_balance(tau, case1.tau_surface, case1.omega_td, 2900.0, FS) is None


def test_the_rdf_refuses_noise_band_limited_at_1_hz_instead_of_a_wrong_number(case1):
    """Before this check, 18 of these 20 records gave a mu_k and 5 of those lay outside their
    interval (-23% the worst); every one is now refused, naming the cause."""
    for seed in range(20):
        with pytest.raises(EstimationError, match="torque balance.*the RDF cannot use.*"
                                                  "band-limited below about"):
            rdf_estimate(harness.add_noise(case1, 10.0, seed, bandwidth=1.0))
    est = rdf_estimate(harness.add_noise(case1, 10.0, 0))
    assert est.diagnostics["torque_balance"].consistent
