"""Noise model (docs/design.md section 4): white Gaussian, SNR in dB of the measured signal power."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import harness
from harness.noise import channel_rng, empirical_snr_db, noise_sigma
from harness.record import Record


@pytest.fixture(scope="module")
def reference():
    """The 120 s reference record at 100 Hz (case 1, 2500 m), noise-free."""
    return harness.simulate({}, 120.0, 100.0)


@pytest.mark.parametrize("snr_db", [0.0, 10.0, 20.0])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_empirical_snr_of_the_reference_record_is_within_0p2_db(reference, snr_db, seed):
    noisy = harness.add_noise(reference, snr_db, seed)
    for c in ("tau_m", "omega_td", "tau_surface"):
        got = empirical_snr_db(reference.channel(c), noisy.channel(c))
        assert abs(got - snr_db) < 0.2, (c, got)


def test_10_db_levels_match_design_figures(reference):
    """docs/design.md section 4: at 10 dB sigma is about 1.97 rad/s on omega_td and 4.2 kN.m on the torques."""
    sig = harness.add_noise(reference, 10.0, 0).noise["sigma"]
    assert sig["omega_td"] == pytest.approx(1.97, rel=0.03)
    assert sig["tau_m"] == pytest.approx(4.2e3, rel=0.05)
    assert sig["tau_surface"] == pytest.approx(4.2e3, rel=0.05)
    # the definition: sigma**2 = mean(x**2) / 10**(snr/10)
    x = reference.tau_m
    assert sig["tau_m"] == pytest.approx(math.sqrt(np.mean(x**2) / 10.0), rel=1e-12)


def test_noise_is_white_zero_mean_gaussian(reference):
    noisy = harness.add_noise(reference, 10.0, 11)
    n = noisy.tau_m - reference.tau_m
    sigma = noisy.noise["sigma"]["tau_m"]
    z = n / sigma
    assert abs(z.mean()) < 4 / math.sqrt(z.size)
    assert z.std() == pytest.approx(1.0, abs=0.03)
    lag1 = np.corrcoef(z[:-1], z[1:])[0, 1]
    assert abs(lag1) < 4 / math.sqrt(z.size)
    # Gaussian tails: share beyond 2 sigma is 4.55 %
    assert np.mean(np.abs(z) > 2) == pytest.approx(0.0455, abs=0.006)


def test_same_seed_reproduces_and_different_seeds_differ(reference):
    a = harness.add_noise(reference, 10.0, 42)
    b = harness.add_noise(reference, 10.0, 42)
    c = harness.add_noise(reference, 10.0, 43)
    for ch in a.channels:
        assert np.array_equal(a.channel(ch), b.channel(ch))
        diff = c.channel(ch) - a.channel(ch)
        assert np.count_nonzero(diff) == diff.size
    # channels get independent streams
    na = a.tau_m - reference.tau_m
    ns = a.tau_surface - reference.tau_surface
    assert abs(np.corrcoef(na, ns)[0, 1]) < 0.05


def test_noise_of_a_channel_is_independent_of_channel_order_and_choice(reference):
    both = harness.add_noise(reference, 10.0, 7, channels=["tau_m", "omega_td"])
    rev = harness.add_noise(reference, 10.0, 7, channels=["omega_td", "tau_m"])
    one = harness.add_noise(reference, 10.0, 7, channels=["omega_td"])
    assert np.array_equal(both.omega_td, rev.omega_td) and np.array_equal(both.tau_m, rev.tau_m)
    assert np.array_equal(both.omega_td, one.omega_td)
    assert np.array_equal(one.tau_m, reference.tau_m)  # untouched
    assert one.noise["snr_db"] == {"omega_td": 10.0}


def test_per_channel_levels_and_clean_channels(reference):
    noisy = harness.add_noise(reference, {"tau_m": 5.0, "omega_td": 15.0, "tau_surface": math.inf}, 3)
    assert abs(empirical_snr_db(reference.tau_m, noisy.tau_m) - 5.0) < 0.2
    assert abs(empirical_snr_db(reference.omega_td, noisy.omega_td) - 15.0) < 0.2
    assert np.array_equal(noisy.tau_surface, reference.tau_surface)
    assert noisy.noise["sigma"]["tau_surface"] == 0.0
    # the input record is not modified
    assert reference.noise is None


def test_bad_requests_are_refused(reference):
    noisy = harness.add_noise(reference, 10.0, 0)
    with pytest.raises(ValueError, match="already carries noise"):
        harness.add_noise(noisy, 10.0, 1)
    with pytest.raises(ValueError, match="not a measured channel"):
        harness.add_noise(reference, 10.0, 0, channels=["omega_bit"])
    with pytest.raises(ValueError, match="no SNR given"):
        harness.add_noise(reference, {"tau_m": 10.0}, 0, channels=["tau_m", "omega_td"])
    with pytest.raises(ValueError, match="non-negative integer"):
        harness.add_noise(reference, 10.0, -1)
    bare = Record(time=reference.time, tau_m=reference.tau_m, omega_td=reference.omega_td,
                  sample_rate=100.0)
    with pytest.raises(ValueError, match="no channel 'tau_surface'"):
        harness.add_noise(bare, 10.0, 0, channels=["tau_surface"])
    assert harness.add_noise(bare, 10.0, 0).noise["snr_db"].keys() == {"tau_m", "omega_td"}


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**63), channel=st.sampled_from(["tau_m", "omega_td", "tau_surface"]),
       n=st.integers(1, 300))
def test_stream_depends_only_on_seed_channel_and_length(seed, channel, n):
    a = channel_rng(seed, channel).standard_normal(n)
    b = channel_rng(seed, channel).standard_normal(n + 5)[:n]  # a longer record extends it
    assert np.array_equal(a, b)
    other = "omega_td" if channel != "omega_td" else "tau_m"
    assert not np.array_equal(a, channel_rng(seed, other).standard_normal(n))


@settings(max_examples=30, deadline=None)
@given(snr=st.floats(-20.0, 60.0), scale=st.floats(1e-6, 1e6))
def test_sigma_scales_with_the_signal_and_the_snr(snr, scale):
    x = scale * np.sin(np.linspace(0.0, 20.0, 500))  # power scale**2 * ~0.5
    assert noise_sigma(x, snr) == pytest.approx(
        math.sqrt(np.mean(x**2)) * 10 ** (-snr / 20), rel=1e-12)


def test_band_limited_noise_is_stationary_at_the_record_s_ends():
    """A stationary process has the same spread at every sample: over 400 seeds the first and
    last samples spread as the middle one does (a zero-phase filter run on the record alone
    pins its ends to the end samples of the white draw, about 3 sigma at 5 Hz and 100 Hz)."""
    from harness.noise import band_limited_noise

    draws = np.array([band_limited_noise(s, "omega_td", 600, 1.0, 5.0, 100.0)
                      for s in range(400)])
    mid = float(np.std(draws[:, 300]))
    assert mid == pytest.approx(1.0, rel=0.15)
    for k in (0, 1, 10, -1):
        assert float(np.std(draws[:, k])) == pytest.approx(mid, rel=0.2), k


def test_band_limited_noise_on_a_record_starts_as_small_as_it_goes_on(reference):
    """Through add_noise: the noise at t = 0 of 50 seeds stays within 4 sigma (it was a
    3-sigma spread there, so about 9 in 50 beyond); what it does elsewhere is unchanged: the
    same sigma and SNR as white noise."""
    sig = []
    for seed in range(50):
        noisy = harness.add_noise(reference, 10.0, seed, channels=["omega_td"], bandwidth=5.0)
        sigma = noisy.noise["sigma"]["omega_td"]
        z = noisy.omega_td - reference.omega_td
        sig.append(abs(z[0]) / sigma)
        assert float(np.std(z)) == pytest.approx(sigma, rel=0.1)
    assert max(sig) < 4.0, max(sig)
