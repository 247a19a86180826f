"""The friction log's pieces against independent derivations: the trend's interval over many
draws of a known line, the drag fit on torques made from the soft-string formula, the window
finder on a synthetic log whose windows are known."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from harness.record import Record
from harness.units import RPM
from harness.well_file import read_well_file
from workflows.drilling_log.drag import SteadyPart, fit_group
from workflows.drilling_log.trend import Z90, fit_trend
from workflows.drilling_log.windows import find_windows

ROOT = Path(__file__).resolve().parent.parent
J_WELL = ROOT / "examples" / "wells" / "j_shaped.toml"


def test_the_trend_interval_covers_the_true_slope_nine_times_in_ten():
    """400 logs of 12 windows on a known line with errors of known sigma: the slope's 90%
    interval holds the true slope in at least 90% - 3% (2 binomial standard errors) of them and
    at most 98% (it is never narrower than the intervals say, so somewhat conservative: t with
    10 degrees of freedom on a scale of at least 1), and the slope is unbiased."""
    rng = np.random.default_rng(7)
    slope, intercept, sigma = 2.4e-4, 0.1, 0.004
    covered, slopes = 0, []
    for _ in range(400):
        d = np.sort(rng.uniform(3000, 3400, 12))
        y = intercept + slope * d + rng.normal(0, sigma, d.size)
        iv = [(v - Z90 * sigma, v + Z90 * sigma) for v in y]
        t = fit_trend("mu_k", d, y, iv)
        assert t is not None
        covered += t.slope_interval[0] <= slope <= t.slope_interval[1]
        slopes.append(t.slope)
    assert 0.87 <= covered / 400 <= 0.98, covered
    assert abs(np.mean(slopes) / slope - 1) < 0.05


def test_the_trend_widens_for_scatter_beyond_the_intervals():
    """Windows that scatter three times more than their intervals say: the interval is scaled
    by the scatter and still covers about 90%."""
    rng = np.random.default_rng(3)
    covered = 0
    for _ in range(300):
        d = np.linspace(2000, 2600, 10)
        y = 0.2 + 1e-4 * d + rng.normal(0, 0.006, d.size)
        t = fit_trend("mu_k", d, y, [(v - Z90 * 0.002, v + Z90 * 0.002) for v in y])
        covered += t.slope_interval[0] <= 1e-4 <= t.slope_interval[1]
    assert 0.85 <= covered / 300 <= 0.95, covered


def test_the_trend_sentence_and_too_few_windows():
    t = fit_trend("mu_k", [3000, 3100, 3200], [0.20, 0.214, 0.228],
                  [(0.199, 0.201), (0.213, 0.215), (0.227, 0.229)])
    assert t is not None and t.slope == pytest.approx(1.4e-4)
    assert t.sentence().startswith("mu_k rises 0.014 per 100 m (90%:")
    assert fit_trend("mu_k", [3000, 3100], [0.2, 0.21], [(0.19, 0.21)] * 2) is None
    assert fit_trend("mu_k", [3000] * 4, [0.2] * 4, [(0.19, 0.21)] * 4) is None


def _parts(mu_k: float, k_t: float, speeds_rpm: list[float], depth: float = 3200.0,
           offset: float = 0.0) -> list[SteadyPart]:
    """Steady means made from the soft-string formula at the J well's depth."""
    well = read_well_file(J_WELL).at_depth(depth).well()
    C, D = well.coulomb_integral(), well.damping_integral()
    return [SteadyPart(i, depth, s * RPM, mu_k * C + k_t * s * RPM * D + offset, C, D)
            for i, s in enumerate(speeds_rpm)]


def test_the_drag_fit_recovers_damping_and_friction_from_two_speeds():
    fit = fit_group(_parts(0.24, 1.3, [60, 120]), assumed_k_t=0.13)
    assert fit.used and fit.k_t == pytest.approx(1.3, rel=1e-9)
    assert fit.mu_k == pytest.approx(0.24, rel=1e-9)
    # the drag's share at 90 rpm, derived by hand
    p = _parts(0.24, 1.3, [90])[0]
    assert fit.drag_share == pytest.approx(1.3 * 90 * RPM * p.damping / (
        0.24 * p.coulomb + 1.3 * 90 * RPM * p.damping), rel=0.02)
    assert "damping fitted near 3200 m" in fit.note and "60, 120 rpm" in fit.note


def test_the_drag_fit_refuses_a_torque_that_does_not_follow_the_model():
    """A negative offset larger than the friction torque: the fit's friction is negative, the
    damping stays assumed, the note says why."""
    parts = _parts(0.05, 1.3, [60, 120], offset=-30_000.0)
    fit = fit_group(parts, assumed_k_t=0.13)
    assert not fit.used and "does not follow friction plus linear drag" in fit.note
    assert fit.note.startswith("near 3200 m (60, 120 rpm) the fit gives")


@pytest.fixture(scope="module")
def short_log():
    from harness.log_simulation import LogPlan, FrictionLaw, consecutive_stands, simulate_log

    wf = read_well_file(J_WELL)
    stands = consecutive_stands(3203.0, [70 * RPM, 110 * RPM], [90 * RPM, 60 * RPM], 5000.0,
                                connection=60.0, startup=70.0, drilling=120.0, offbottom=60.0)
    plan = LogPlan(well=wf, sample_rate=10.0, stands=stands,
                   friction=FrictionLaw(0.22, 3200.0, 2e-4, 1.5))
    return simulate_log(plan)


def test_the_windows_are_the_log_s_rotation_off_bottom(short_log):
    """Every start-up and off-bottom rotation of the plan is found at its depth; drilling on
    bottom never is; start-ups begin at rest before the motion."""
    log = short_log
    rec = Record(time=log.time, tau_m=log.tau_m, omega_td=log.omega_td, sample_rate=10.0,
                 bit_depth=log.bit_depth, hole_depth=log.hole_depth)
    found = find_windows(rec)
    truth = [w for w in log.truth.windows]
    assert len(found) == len(truth), (found, truth)
    for f, t in zip(found, truth):
        assert (f.kind == "startup") == (t.kind == "startup"), (f, t)
        assert abs(f.bit_depth - t.bit_depth) < 0.1
        assert t.t_start - 6.0 <= f.t_start <= t.t_start + 1.0, (f.t_start, t.t_start)
        if f.kind == "startup":
            assert f.record is not None and abs(float(f.record.omega_td[0])) < 0.5 * RPM
    on_bottom = [s for s in log.truth.segments if s.kind == "drilling"]
    for s in on_bottom:
        assert not any(f.t_start < s.t_end and f.t_end > s.t_start for f in found)


def test_a_constant_bit_depth_takes_every_rotation_as_off_bottom(short_log):
    log = short_log
    rec = Record(time=log.time, tau_m=log.tau_m, omega_td=log.omega_td, sample_rate=10.0)
    found = find_windows(rec, bit_depth=3200.0)
    assert all(w.bit_depth == 3200.0 for w in found)
    # the drilling is rotation too: without a hole depth it is not told apart
    assert len(found) < len(log.truth.windows) + 2 * 2
    assert math.isfinite(found[0].set_point)
