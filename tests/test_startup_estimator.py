"""The start-up estimator (estimators/startup) on windows the drilling-log tests do not make:
high friction near the plant's limits, and a first motion on the window's first sample.

The truth is the simulation's own friction; the accuracy targets are the estimator's stated
ones (docs/drilling-log.md: mu_k within 3%, mu_s within 5% at 10 Hz).
"""

from __future__ import annotations

import pytest

import harness
from estimators.startup import estimate
from estimators.scan import MU_S_MAX
from estimators.startup.fit import onset_grid
from harness.noise import NoiseSpec
from harness.units import RPM


def _start(mu_s: float, mu_k: float, rate: float, rest: float, snr: float = 30.0,
           **params: object):
    rec = harness.simulate({"mu_s": mu_s, "mu_k": mu_k, "normalForceModel": "softString",
                            "bitDepth": 2000.0, **params}, 60.0, sample_rate=rate,
                           inputs=lambda t: {"omega_sp": 120 * RPM if t >= rest else 0.0})
    return NoiseSpec(snr_db=snr).apply(rec, 7)


def test_high_friction_is_fitted_within_the_plants_limit_of_mu_s():
    """mu_k 0.45: the ratios the fit tries (up to 2.5) would ask the plant for mu_s up to 1.13,
    above its maximum of 1; the fit stays inside it and finds the pair."""
    est = estimate(_start(0.75, 0.45, 10.0, 5.0))
    assert est.mu_k is not None and est.mu_s is not None, est.reasons
    assert est.mu_k == pytest.approx(0.45, rel=0.03)
    assert est.mu_s == pytest.approx(0.75, rel=0.05)
    for name, true in (("mu_s", 0.75), ("mu_k", 0.45)):
        lo, hi = est.intervals[name]
        assert lo <= true <= hi and hi <= MU_S_MAX
    rows = est.diagnostics["rows"]
    assert max(max(r["grid"]) for r in rows) <= MU_S_MAX


def test_the_switch_on_instants_tried_never_precede_the_window():
    """A stick-slip window whose first motion shows on its first sample (t_on = 0) once left
    the controller drive no instant to try (every trial before the window's start): the
    trials are clipped to the start and keep it."""
    dt = 0.01
    grid = onset_grid(0.0 - 0.5 * dt, 0.75 * dt, 0.1 * dt)
    assert grid.size >= 1 and grid.min() == 0.0 and grid.max() <= 0.25 * dt + 1e-12
    assert list(onset_grid(1.0, 0.02, 0.01)) == pytest.approx([0.98, 0.99, 1.0, 1.01, 1.02])


def test_a_window_noisier_than_the_calibration_gives_no_number_and_says_so():
    """At 10 dB (the intervals are calibrated at 20-30 dB; across wells at 10 dB the fit was
    off by up to 41% in mu_s) both are withheld, naming the channel and its SNR; the SNR
    estimate itself is close to the noise that was added."""
    est = estimate(_start(0.4, 0.25, 10.0, 5.0, snr=10.0))
    assert est.mu_s is None and est.mu_k is None and est.intervals == {}
    why = est.reasons["mu_k"]
    assert "noisier than the intervals are calibrated for" in why and "20-30 dB" in why, why
    snr = est.diagnostics["snr_db"]
    assert all(7.0 <= v <= 13.0 for v in snr.values()), snr
    assert est.diagnostics["mu_k_unidentified"] is not None
