"""harness.well: string geometry, survey and side-force profile against the FMU and by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.simulation import simulate
from harness.well import RESOURCES, Section, Survey, Well
from reference import RPM, inclination, reference_string

DEFAULTS = {
    "bitDepth": 2500.0, "pipe.od": 0.146529, "pipe.id": 0.123024, "pipe.G": 61e9,
    "pipe.rho": 7850.0, "nMidSections": 0, "bha.length": 230.0, "bha.od": 0.2019,
    "bha.id": 0.1079, "bha.G": 67e9, "bha.rho": 7850.0, "normalForceModel": "gravity",
    "mudDensity": 1200.0, "surveyFile": "",
}


def steady_run(runner, start: dict, omega: float = 150 * RPM, stop: float = 250.0):
    res = runner.run(start, stop_time=stop, outputs=["tau_surface", "omega_td", "min_omega"],
                     inputs=lambda t: {"omega_sp": omega})
    runner_params = runner.parameter_values()
    return res, runner_params


@pytest.mark.parametrize("model", ["gravity", "softString"])
def test_steady_torque_equals_side_force_integral_from_fmu(runner, model):
    """In steady rotation at 150 rpm (mu_s = mu_k = 0.2) the FMU's surface torque is the
    integral of r_o*mu_k*F_N plus the damping torque k_t*rho*J*omega, computed by harness.well."""
    mu, omega = 0.2, 150 * RPM
    res, params = steady_run(runner, {"mu_s": mu, "mu_k": mu, "normalForceModel": model})
    late = res.time > 240.0
    assert res["min_omega"][late].min() > 140 * RPM  # kinematic everywhere
    well = Well.from_parameters(params)
    assert well.normal_force_model == model
    expected = well.steady_surface_torque(mu, omega, float(params["k_t"]))
    got = res["tau_surface"][late].mean()
    assert got == pytest.approx(expected, rel=5e-3), (got, expected)


def test_intermediate_section_and_pipe_length(runner):
    """A string with a mid section: pipe length = bitDepth - mid - BHA, and the steady torque
    still matches (a mid section of heavy pipe changes the side force)."""
    start = {"mu_s": 0.2, "mu_k": 0.2, "nMidSections": 1, "midSection[1].length": 300.0,
             "midSection[1].od": 0.127, "midSection[1].id": 0.0762}
    res, params = steady_run(runner, start)
    well = Well.from_parameters(params)
    assert [s.name for s in well.sections] == ["pipe", "midSection[1]", "bha"]
    assert well.sections[0].length == pytest.approx(2500.0 - 300.0 - 230.0)
    assert well.length == pytest.approx(2500.0)
    late = res.time > 240.0
    expected = well.steady_surface_torque(0.2, 150 * RPM, float(params["k_t"]))
    assert res["tau_surface"][late].mean() == pytest.approx(expected, rel=5e-3)


def test_fmu_identical_with_builtin_or_file_survey(runner):
    """The built-in survey and fmu_src/resources/WellB.csv give bit-identical FMU results, and
    harness.well reads the same stations for both."""
    outs = ["tau_surface", "omega_bit"]
    a = runner.run({"mu_k": 0.2, "mu_s": 0.3}, stop_time=20.0, outputs=outs)
    b = runner.run({"mu_k": 0.2, "mu_s": 0.3, "surveyFile": "WellB.csv"}, stop_time=20.0,
                   outputs=outs)
    for name in outs:
        np.testing.assert_array_equal(a[name], b[name])
    s0, s1 = Survey.from_name(""), Survey.from_name("WellB.csv")
    np.testing.assert_array_equal(s0.md, s1.md)
    np.testing.assert_allclose(s0.inc, s1.inc, rtol=0, atol=1e-15)
    assert (RESOURCES / "WellB.csv").is_file()


def test_record_gives_the_same_well_as_its_parameters():
    rec = simulate({"bitDepth": 2200.0}, stop_time=1.0)
    well = Well.from_record(rec)
    assert well.length == pytest.approx(2200.0)
    assert well.sections[-1].length == pytest.approx(230.0)
    with pytest.raises(KeyError, match="estimator estimates"):
        rec.parameter("mu_k")


def test_sections_match_design_values():
    well = Well.from_parameters(DEFAULTS)
    ref = reference_string()
    for mine, theirs in zip(well.sections, ref):
        assert mine.length == pytest.approx(theirs.length)
        assert mine.J == pytest.approx(theirs.J, rel=1e-12)
        assert mine.Z == pytest.approx(theirs.Z, rel=1e-12)
        assert mine.c == pytest.approx(theirs.c, rel=1e-12)
    assert well.travel_time == pytest.approx(sum(s.length / s.c for s in ref))


def test_gravity_normal_force_by_hand():
    well = Well.from_parameters(DEFAULTS)
    pipe, bha = well.sections
    md = np.array([100.0, 500.0, 1000.0, 2000.0, 2400.0])
    expected = 9.81 * np.array([pipe.rho * pipe.A] * 4 + [bha.rho * bha.A]) * np.sin(inclination(md))
    np.testing.assert_allclose(well.normal_force(md), expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(well.torque_density(md[-1:]), bha.r_o * expected[-1:], rtol=1e-9)


def test_soft_string_tension_from_bit_up():
    """softString: F_N = |T*dinc/ds - w*sin(inc)| (constant azimuth) with the buoyed tension
    T(s) = integral from s to the bit of w*cos(inc), checked against an independent quadrature
    on the hold (no curvature: F_N = w*sin(inc)) and in the 3 deg/30 m build at 500 m."""
    p = dict(DEFAULTS, normalForceModel="softString")
    well = Well.from_parameters(p)
    pipe, bha = well.sections
    w_pipe = 9.81 * pipe.A * (pipe.rho - 1200.0)
    w_bha = 9.81 * bha.A * (bha.rho - 1200.0)
    np.testing.assert_allclose(well.normal_force(np.array([1500.0, 2100.0])),
                               w_pipe * math.sin(math.radians(45.0)), rtol=1e-9)
    x = np.linspace(500.0, 2500.0, 200001)
    wx = np.where(x < 2270.0, w_pipe, w_bha)
    tension = np.trapezoid(wx * np.cos(inclination(x)), x)
    build = math.radians(3.0) / 30.0
    expected = abs(tension * build - w_pipe * math.sin(inclination(500.0)))
    assert float(well.normal_force(500.0)) == pytest.approx(expected, rel=1e-4)


def test_mean_inclination_of_the_drill_pipe():
    """Well B pipe (0-2270 m): by hand, (400*20 + 550*40 + 75*42.5 + 945*45) deg*m / 2270 m."""
    well = Well.from_parameters(DEFAULTS)
    by_hand = math.radians((400 * 20 + 550 * 40 + 75 * 42.5 + 945 * 45) / 2270.0)
    assert well.mean_inclination() == pytest.approx(by_hand, rel=1e-6)
    assert well.mean_inclination("bha") == pytest.approx(math.radians(45.0), rel=1e-9)


def test_minimum_curvature_in_three_dimensions():
    """Between two stations the tangent turns at a constant rate about a fixed axis: it is the
    slerp of the station tangents, whatever the azimuth change."""
    s = Survey.from_stations([(0, 10, 20), (100, 50, 80)])
    t1 = np.array([math.sin(math.radians(10)) * math.cos(math.radians(20)),
                   math.sin(math.radians(10)) * math.sin(math.radians(20)), math.cos(math.radians(10))])
    t2 = np.array([math.sin(math.radians(50)) * math.cos(math.radians(80)),
                   math.sin(math.radians(50)) * math.sin(math.radians(80)), math.cos(math.radians(50))])
    beta = math.acos(float(t1 @ t2))
    for f in (0.01, 0.3, 0.5, 0.9):
        t = (math.sin((1 - f) * beta) * t1 + math.sin(f * beta) * t2) / math.sin(beta)
        p = s.evaluate(100.0 * f)
        assert float(p.inc) == pytest.approx(math.acos(t[2]), abs=1e-12)
        assert float(p.azi) == pytest.approx(math.atan2(t[1], t[0]), abs=1e-12)
        # the curvature (dogleg severity) is constant: beta per 100 m
        dls = math.hypot(float(p.dinc_ds), float(p.dazi_ds_sin_inc))
        assert dls == pytest.approx(beta / 100.0, rel=1e-9)


def test_survey_csv_header_and_comments(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("# comment\nmd,inc,azi\n0,0,0\n1000;30;45\n3000 60 90\n")
    s = Survey.from_csv(path)
    np.testing.assert_allclose(s.md, [0, 1000, 3000])
    np.testing.assert_allclose(np.degrees(s.azi), [0, 45, 90])


def test_bad_inputs_are_refused(tmp_path):
    with pytest.raises(ValueError, match="bitDepth"):
        Well.from_parameters(dict(DEFAULTS, bitDepth=200.0))
    short = tmp_path / "short.csv"
    short.write_text("0,0,0\n1000,10,0\n")
    with pytest.raises(ValueError, match="reach the bit"):
        Well.from_parameters(dict(DEFAULTS, surveyFile=str(short)))
    with pytest.raises(ValueError, match="id"):
        Section("pipe", 100.0, 0.1, 0.2, 61e9, 7850.0)
    with pytest.raises(FileNotFoundError):
        Survey.from_name(str(tmp_path / "missing.csv"))
