"""Accuracy of the adaptive observer (estimators/observer.py) against simulation truth.

- With the true friction given (no adaptation), omega_bit_hat tracks the true bit speed.
- Noise-free, cases 1 and 2 (docs/design.md section 3), 600 s records: final estimates within 2% (mu_s
  from the start-up stage, estimators/observer_startup.py); at 30 dB too (case 1).
- 10 dB SNR on both inputs, 10 seeds, case 1: |mean bias| of mu_s <= 0.018, of mu_k <= 0.005.
- The offline estimate and the co-simulated (online) one agree on the same noisy data.

The noisy runs share one plant simulation (the noise does not feed back into the plant). The
75-run figures are measured by benchmarks/observer_accuracy.py (docs/observer.md).
"""

from __future__ import annotations

import numpy as np
import pytest

import harness
from estimators import FrictionEstimate
from estimators.observer import ObserverConfig, estimate, estimate_online, start_values
from harness.units import RPM
from workflows.cases import case as paper_case

CASE = {c: paper_case(str(c)).start_values for c in (1, 2)}
DURATION = 600.0



@pytest.fixture(scope="module")
def clean():
    """Noise-free 600 s records of both cases from rest, with their ground truth."""
    return {c: harness.simulate_with_truth(CASE[c], stop_time=DURATION, sample_rate=100.0)
            for c in CASE}


@pytest.fixture(scope="module")
def clean_estimates(clean) -> dict[int, FrictionEstimate]:
    return {c: estimate(clean[c][0]) for c in CASE}


def test_true_friction_bit_speed_tracking(clean):
    """Bound on the RMS bit-speed error over t > 20 s with the true friction and no adaptation
    (measured on 120 s: 9.0 rpm noise-free; 12-22 rpm at 10 dB on both inputs, seeds 0-4, 16.3 rpm
    for seed 0; the bit speed itself has an RMS of 86 rpm)."""
    rec, truth = clean[1]
    cfg = ObserverConfig(gains={"l_s": 0.0, "l_k": 0.0}, mu_s_0=CASE[1]["mu_s"],
                         mu_k_0=CASE[1]["mu_k"])
    short = rec.head(120.0)
    m = truth.time[: len(short.time)] > 20.0
    for noisy, bound in ((short, 12.0), (harness.add_noise(short, 10.0, 0, ["tau_m", "omega_td"]),
                                         30.0)):
        h = estimate(noisy, cfg).diagnostics["history"]
        err = (h["omega_bit_hat"] - truth.omega_bit[: len(short.time)])[m]
        rms = float(np.sqrt(np.mean(err**2))) / RPM
        assert rms < bound, (noisy.noise, rms)
        assert h["mu_s_hat"][-1] == CASE[1]["mu_s"] and h["mu_k_hat"][-1] == CASE[1]["mu_k"]


@pytest.mark.parametrize("case", [1, 2])
def test_noise_free_mu_k_within_2_percent(clean_estimates, case):
    est = clean_estimates[case]
    assert abs(est.mu_k / CASE[case]["mu_k"] - 1.0) <= 0.02, est.mu_k


@pytest.mark.parametrize("case", [1, 2])
def test_noise_free_mu_s_within_2_percent(clean_estimates, case):
    """Measured: 0.3376 (-0.7%) and 0.4497 (-0.1%), from the start-up stage (weight 1; mu_k
    0.1866 and 0.2800 from it too); the limit of law (12) alone is 0.3303 (-2.9%) and 0.4322
    (-4.0%)."""
    est = clean_estimates[case]
    assert est.diagnostics["startup"].weight == 1.0
    assert abs(est.mu_s / CASE[case]["mu_s"] - 1.0) <= 0.02, est.mu_s


def test_30_db_mu_s_within_2_percent_from_the_start_up(clean):
    """At 30 dB the start-up stage still pins mu_s (measured case 1 seed 0: 0.3395, law (12)
    alone 0.3475; case 2: 0.4501, law 0.4246); mu_k stays within 2%."""
    est = estimate(harness.add_noise(clean[1][0], 30.0, 0, ["tau_m", "omega_td"]))
    fit = est.diagnostics["startup"]
    assert fit.weight == 1.0 and 29.0 < fit.snr_db < 31.0, fit
    assert abs(est.mu_s / CASE[1]["mu_s"] - 1.0) <= 0.02, est.mu_s
    assert abs(est.mu_k / CASE[1]["mu_k"] - 1.0) <= 0.02, est.mu_k


@pytest.mark.parametrize("twin_fraction", [1.0, 0.4])
def test_10_db_ten_seeds_case_1_bias(clean, twin_fraction):
    """Measured: mu_s 0.3316 (std 0.0121), mu_k 0.1848 (std 0.0006) over seeds 0-9; with the
    twins on the coarser grid (twinCellFraction 0.4, docs/observer.md "Twin grid") the same
    bounds hold."""
    rec = clean[1][0]
    cfg = ObserverConfig(gains={"twinCellFraction": twin_fraction})
    est = [estimate(harness.add_noise(rec, 10.0, seed, ["tau_m", "omega_td"]), cfg)
           for seed in range(10)]
    mu_s = np.array([e.mu_s for e in est])
    mu_k = np.array([e.mu_k for e in est])
    # at 10 dB the start-up stage is off: the estimate is the limit of the adaptation
    assert all(e.diagnostics["startup"].weight == 0.0 for e in est)
    assert all(e.mu_s == e.diagnostics["mu_s_law"] for e in est)
    assert abs(mu_s.mean() - CASE[1]["mu_s"]) <= 0.018, (mu_s.mean(), mu_s.std())
    assert abs(mu_k.mean() - CASE[1]["mu_k"]) <= 0.005, (mu_k.mean(), mu_k.std())


@pytest.mark.parametrize("snr, stage_on", [(10.0, False), (30.0, True)])
def test_offline_and_cosimulated_agree_on_the_same_noisy_data(snr, stage_on):
    """plant -> noise -> observer in the co-simulation master gives the offline numbers on the
    record the master's noise makes (120 s, seed 3, adaptation on from 20 s); at 30 dB with the
    start-up stage at work in both modes."""
    plant_sv = dict(CASE[1])
    rec = harness.simulate(plant_sv, stop_time=120.0, sample_rate=100.0)
    noisy = harness.add_noise(rec, snr, 3, ["tau_m", "omega_td"])
    cfg = ObserverConfig(gains={"adaptStart": 20.0})
    off = estimate(noisy, cfg)
    sv = start_values(noisy, cfg)
    on = estimate_online(plant_sv, 120.0, sigma=noisy.noise["sigma"], seed=3, config=cfg,
                         observer_start_values=sv)
    res = on.result
    assert np.array_equal(res.inputs["observer"]["tau_m_meas"], noisy.tau_m)
    assert np.array_equal(res.inputs["observer"]["omega_td_meas"], noisy.omega_td)
    for name in ("mu_s_hat", "mu_k_hat", "omega_bit_hat"):
        assert np.array_equal(off.diagnostics["history"][name],
                              on.estimate.diagnostics["history"][name]), name
    # 120 s: too short to identify (the values, unsettled, are in the diagnostics)
    assert off.mu_s is None and "the record lasts 120 s" in off.reasons["mu_k"]
    d_off, d_on = off.diagnostics, on.estimate.diagnostics
    assert (d_on["mu_s_unidentified"], d_on["mu_k_unidentified"]) == \
        (d_off["mu_s_unidentified"], d_off["mu_k_unidentified"])
    assert d_off["mu_s_unidentified"] != sv["mu_s_0"]  # the laws did act
    assert d_off["mu_k_unidentified"] != sv["mu_k_0"]
    w_off, w_on = off.diagnostics["startup"].weight, on.estimate.diagnostics["startup"].weight
    assert w_off == w_on and (w_off > 0.0) == stage_on, (w_off, w_on)


def test_stick_slip_on_another_well_is_withheld_and_well_b_is_not():
    """The intervals are calibrated on Well B; across wells its stick-slip mu_s held the truth
    in 3 of 24 draws (docs/observer.md). Case 1 at 10 dB on Well B with a shorter BHA (150 m
    instead of 230 m, still in stick-slip): both withheld, the reason naming the BHA; on Well B
    itself both returned. The start-up stage has no weight at 10 dB, so only the laws speak."""
    sv = paper_case("1").start_values
    other = harness.add_noise(harness.simulate({**sv, "bha.length": 150.0}, 600.0), 10.0, 3)
    est = estimate(other)
    assert est.mu_s is None and est.mu_k is None and est.intervals == {}
    why = est.reasons["mu_s"]
    assert "calibrated on one well" in why and "bha.length = 150 m (calibrated on 230 m)" in why
    assert est.diagnostics["mu_s_unidentified"] is not None
    well_b = estimate(harness.add_noise(harness.simulate(sv, 600.0), 10.0, 3))
    assert well_b.mu_s is not None and well_b.mu_k is not None, well_b.reasons
