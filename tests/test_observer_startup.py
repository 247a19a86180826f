"""The observer's start-up stage (estimators/observer_startup.py) on its own, without the FMU:
the SNR estimate and weight, when the scan runs and what it returns (the plateau rule and the
rows are estimators/scan.py's: tests/test_scan.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimators.observer_startup import StartupConfig, fit_factor, snr_db, startup_fit, weight_of

FS = 100.0
OMEGA_C = 1.466


def _signals(seconds: float = 20.0, sigma: float = 0.0, omega0: float = 0.0, seed: int = 0):
    t = np.arange(int(seconds * FS) + 1) / FS
    omega = omega0 + 6.0 * (1.0 - np.exp(-t)) + 0.3 * np.sin(2 * np.pi * 0.17 * t)
    tau = 1.2e4 + 4e3 * np.sin(2 * np.pi * 0.17 * t)
    rng = np.random.default_rng(seed)
    return tau + 2e3 * sigma * rng.standard_normal(t.size), omega + sigma * rng.standard_normal(t.size)


def test_snr_of_a_sine_with_white_noise():
    """SNR = mean square / noise variance, the variance from second differences."""
    t = np.arange(60000) / FS
    x = 3.0 * np.sin(2 * np.pi * 0.1 * t)
    noisy = x + 0.3 * np.random.default_rng(1).standard_normal(t.size)
    expected = 10 * math.log10((4.5 + 0.09) / 0.09)
    assert snr_db(noisy) == pytest.approx(expected, abs=0.2)
    assert snr_db(x) > 60.0


def test_snr_of_band_limited_noise_is_not_taken_for_a_clean_record():
    """Noise low-passed at 5 Hz: lag-1 second differences see 2% of it (SNR +34 dB, the stage
    would run); the multi-lag estimate gives the true SNR within 1 dB."""
    from harness.noise import band_limited

    t = np.arange(60000) / FS
    x = 3.0 * np.sin(2 * np.pi * 0.1 * t)
    z = band_limited(np.random.default_rng(1).standard_normal(t.size), 5.0, FS)
    expected = 10 * math.log10((4.5 + 0.09) / 0.09)
    assert snr_db(x + 0.3 * z, FS) == pytest.approx(expected, abs=1.0)


def test_weight_ramps_between_the_two_snr():
    cfg = StartupConfig(snr_full=25.0, snr_off=20.0)
    assert [weight_of(s, cfg) for s in (10.0, 20.0, 22.5, 25.0, 80.0, math.inf)] == \
        [0.0, 0.0, 0.5, 1.0, 1.0, 1.0]


def _valley(mu_s: float, mu_k: float):
    """A fake observer whose copies leave |e| = |mu_s - mu_s*| + 5 |mu_k - mu_k*|."""
    calls: list[tuple[int, float, float]] = []

    def run_error(t, w, sv):
        calls.append((len(t), sv["mu_s_0"], sv["mu_k_0"]))
        assert sv["l_s"] == 0.0 and sv["l_k"] == 0.0 and sv["p_0"] == 1.0
        return np.full(len(t), abs(sv["mu_s_0"] - mu_s) + 5.0 * abs(sv["mu_k_0"] - mu_k))

    return run_error, calls


def test_scan_runs_on_clean_records_from_rest_and_fits_both_frictions():
    """Coarse rows of mu_k around law (13)'s 0.28, mu_s over (mu_k, 2.5 mu_k] on each, then
    fine: the fit lands on the best copy (0.443, 0.285) even though law (12)'s 0.36 is far
    from it."""
    tau, omega = _signals()
    run_error, calls = _valley(0.443, 0.285)
    cfg = StartupConfig(window=10.0)
    fit = startup_fit(tau, omega, FS, {"p_0": 1.0}, OMEGA_C, 0.36, 0.28, run_error, cfg)
    assert fit.weight == 1.0 and fit.from_rest and fit.fit_weight == 1.0, fit.reason
    assert fit.mu_s == pytest.approx(0.443, abs=1e-3)
    assert fit.mu_k == pytest.approx(0.285, abs=3e-4)
    assert all(n == 1001 for n, _, _ in calls)
    rows = np.unique(np.round(fit.coarse_mu_k, 12))
    assert rows == pytest.approx(0.28 * (1.0 + 0.01 * np.arange(-6, 7)))
    top = fit.coarse_mu_k == rows[0]
    assert fit.coarse_mu_s[top].min() == pytest.approx(rows[0] + 0.01)
    assert fit.coarse_mu_s[top].max() <= 2.5 * rows[0]
    assert fit.grid.size == 81 and fit.mu_k_grid.size == 21


def test_below_snr_wide_the_scan_is_local_around_the_laws():
    """Below snr_wide: mu_s alone, mu_s_law +- half_width at law (13)'s mu_k (the earlier
    stage), so a minimum far from the law is not reached."""
    tau, omega = _signals()
    run_error, calls = _valley(0.443, 0.28)
    cfg = StartupConfig(half_width=0.01, snr_wide=200.0)
    fit = startup_fit(tau, omega, FS, {"p_0": 1.0}, OMEGA_C, 0.44, 0.28, run_error, cfg)
    assert fit.weight == 1.0 and fit.mu_k == 0.28 and "below 200 dB" in fit.reason
    assert fit.mu_s == pytest.approx(0.443) and len(calls) == 21
    assert all(mk == 0.28 for _, _, mk in calls) and fit.coarse_cost.size == 0
    assert fit.grid.min() == pytest.approx(0.43) and fit.grid.max() == pytest.approx(0.45)
    far, _ = _valley(0.30, 0.28)
    assert startup_fit(tau, omega, FS, {"p_0": 1.0}, OMEGA_C, 0.44, 0.28, far, cfg).mu_s \
        == pytest.approx(0.43)  # the grid's end nearest 0.30


def test_a_minimum_on_the_edge_of_the_mu_k_rows_is_not_used():
    """The best copy lies beyond law (13)'s +-6%: the scan's edge wins, weight 0, reason."""
    tau, omega = _signals()
    run_error, _ = _valley(0.40, 0.32)
    fit = startup_fit(tau, omega, FS, {"p_0": 1.0}, OMEGA_C, 0.36, 0.28, run_error)
    assert fit.weight == 0.0 and "edge" in fit.reason
    assert fit.coarse_mu_k.max() == pytest.approx(0.28 * 1.06)


def test_without_mu_k_rows_mu_k_stays_the_law_value():
    tau, omega = _signals()
    run_error, calls = _valley(0.443, 0.28)
    fit = startup_fit(tau, omega, FS, {"p_0": 1.0}, OMEGA_C, 0.36, 0.28, run_error,
                      StartupConfig(k_half_width=0.0))
    assert fit.mu_k == 0.28 and fit.mu_k_grid.size == 0
    assert {mk for _, _, mk in calls} == {0.28}
    assert fit.mu_s == pytest.approx(0.443, abs=1e-3) and fit.weight == 1.0


@pytest.mark.parametrize("kwargs, reason", [
    ({"sigma": 1.5}, "not informative"),        # about 10 dB on the speed
    ({"omega0": 6.0}, "does not start at rest"),
    ({"seconds": 5.0}, "shorter than the start-up window"),
])
def test_scan_is_skipped_when_it_cannot_inform(kwargs, reason):
    tau, omega = _signals(**kwargs)

    def run_error(t, w, sv):
        raise AssertionError("the scan must not run")

    fit = startup_fit(tau, omega, FS, {}, OMEGA_C, 0.44, 0.28, run_error)
    assert fit.weight == 0.0 and fit.mu_s is None and reason in fit.reason


def test_config_limits_are_named():
    with pytest.raises(ValueError, match="window"):
        StartupConfig(window=0.0)
    with pytest.raises(ValueError, match="step"):
        StartupConfig(step=0.1, half_width=0.01)
    with pytest.raises(ValueError, match="snr_wide"):
        StartupConfig(snr_wide=24.0)
    with pytest.raises(ValueError, match="ratio_max"):
        StartupConfig(ratio_max=1.0)
    with pytest.raises(ValueError, match="k_half_width"):
        StartupConfig(k_step=0.0)
    with pytest.raises(ValueError, match="snr_full"):
        StartupConfig(snr_full=20.0, snr_off=20.0)


def test_fit_factor_compares_the_best_copy_excess_with_the_contrast():
    """excess = min - noise variance, contrast = median - min; factor 1 up to 0.1, 0 from 0.5."""
    cfg = StartupConfig()
    cost = np.array([0.040, 0.050, 0.080, 0.080, 0.090])   # contrast 0.040
    assert fit_factor(cost, 0.040, cfg) == (1.0, 0.0)       # the best copy leaves only noise
    f, r = fit_factor(cost, 0.028, cfg)                      # excess 0.012 = 0.3 x contrast
    assert r == pytest.approx(0.3) and f == pytest.approx(0.5)
    assert fit_factor(cost, 0.0, cfg)[0] == 0.0              # excess 1.0 x contrast
    assert fit_factor(np.full(5, 0.1), 0.0, cfg)[0] == 0.0   # no contrast: nothing learnt


def test_a_failing_copy_leaves_the_law_estimate():
    """An FMU error in one copy ends the scan with weight 0 and says why; nothing is raised."""
    from harness.fmu import FmuError

    tau, omega = _signals()

    def run_error(t, w, sv):
        raise FmuError("fmi2DoStep", ["mu_s_0 = 9 is above muMax"])

    fit = startup_fit(tau, omega, FS, {}, OMEGA_C, 0.44, 0.28, run_error)
    assert fit.weight == 0.0 and fit.mu_s is None
    assert "the scan failed" in fit.reason and "muMax" in fit.reason
