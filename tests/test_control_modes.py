"""The stick-slip mitigation modes of DrillString.fmu (controlMode softTorque, zTorque, switching).

Each against an independent derivation where one exists:

- reflection at the top of a torque step coming up a frictionless uniform string: measured as
  the difference of the downgoing wave alpha = omega + tau/Z at the top between the string and
  one more than twice as long (the same launch, no reflection yet), against the continuous
  top-drive impedance Z_td(s) = (J*s + C(s))/(1 + C(s)*H(s)) (C the PI, H the torque feedback)
  through r = (Z - Z_td)/(Z + Z_td), integrated by scipy;
- passivity: the energy of string and top drive never exceeds the motor's work;
- every new parameter's bad values refused with a message naming it;
- case 1: the bit-speed oscillation under each mode against the PI's; switching reaches its
  second stage and stays.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import assert_start_refused
import scipy.signal

import harness
from workflows.cases import CASES
from reference import RPM, Section

PIPE = Section(0.0, 0.146529, 0.123024, 61e9, 7850.0)
KP, KI, J_TD = 38000.0, 100000.0, 2900.0  # the FMU's defaults (docs/design.md section 3)
W0 = 0.875  # rad/s: about the 5000 m string's lowest mode; set explicitly, the same for both runs


def _top_waves(runner, tmp_path, mode: str, depth: float, n_cells: int):
    survey = tmp_path / "vertical.csv"
    survey.write_text("0,0,0\n12000,0,0\n")
    start = {"mu_s": 0.0, "mu_k": 0.0, "k_t": 0.0, "surveyFile": str(survey), "controlMode": mode,
             "bitDepth": depth, "nCells": n_cells, "bha.length": 200.0,
             "bha.od": PIPE.od, "bha.id": PIPE.id, "bha.G": PIPE.G, "bha.rho": PIPE.rho,
             "zTorqueCutoff": 0.25 * W0, "softTorqueFrequency": W0, "softTorqueDamping": 1.0}
    res = runner.run(start, stop_time=8.0, outputs=["omega_td", "tau_surface"])
    z = PIPE.Z
    alpha = res["omega_td"] + res["tau_surface"] / z
    beta = res["omega_td"] - res["tau_surface"] / z
    return res.time, alpha, beta, res.calculated


def _reflection_tf(mode: str) -> tuple[np.ndarray, np.ndarray]:
    """r_omega(s) = alpha/beta = (Z - Z_td)/(Z + Z_td) as numerator, denominator in s."""
    z = PIPE.Z
    pi_num = np.array([J_TD, KP, KI])  # (J s^2 + kp s + ki) = s*(J s + C(s))
    if mode == "pi":  # Z_td = pi_num / s
        a, b = pi_num, np.array([1.0, 0.0])
    elif mode == "zTorque":  # H = s/(s + w_h)/Z
        wh = 0.25 * W0
        a = np.polymul(pi_num, [z, z * wh])
        b = np.polymul([1.0, 0.0], np.polyadd([z, z * wh], [KP, KI]))
    else:  # softTorque: H = 2*d*w0*s/(s^2 + 2*d*w0*s + w0^2)/Z, d = 1
        q = np.array([1.0, 2.0 * W0, W0**2])
        a = np.polymul(pi_num, z * q)
        b = np.polymul([1.0, 0.0], np.polyadd(z * q, 2.0 * W0 * np.array([KP, KI])))
    # Z_td = a/b: r = (Z*b - a)/(Z*b + a)
    return np.polysub(z * b, a), np.polyadd(z * b, a)


@pytest.mark.parametrize("mode,bound", [("pi", None), ("zTorque", 0.25), ("softTorque", 0.40)])
def test_top_reflection_of_a_torque_step_equals_the_analytic_top_drive_impedance(
        runner, tmp_path, mode, bound):
    t, a1, b1, c1 = _top_waves(runner, tmp_path, mode, 5000.0, 718)
    _, a2, b2, c2 = _top_waves(runner, tmp_path, mode, 11000.0, 1578)
    assert c1["solverStep"] == c2["solverStep"]
    assert c1["pipeImpedance"] == pytest.approx(PIPE.Z, rel=1e-12)
    t1 = c1["travelTime"]
    # after the step reflected at the free bit reaches the top, before it comes back a second
    # time and before the long string's first reflection
    win = (t > 2 * t1) & (t < min(4 * t1, 2 * c2["travelTime"]))
    assert np.abs(b2[win]).max() < 1e-12  # the long string: nothing has come back yet
    assert np.abs((a1 - a2)[t < 2 * t1 - 0.01]).max() < 1e-12  # the same launch
    incident, reflected = b1, a1 - a2
    peak = np.abs(incident[win]).max()
    assert peak > 5.0  # rad/s: a step of the order of the set-point (60 rpm) arrives
    k0 = int(np.flatnonzero(t > 2 * t1 - 0.5)[0])
    _, pred, _ = scipy.signal.lsim(_reflection_tf(mode), incident[k0:], t[k0:] - t[k0])
    err = np.abs(reflected[k0:] - pred)[win[k0:]].max()
    assert err < 2e-3 * peak, (mode, err / peak)  # measured 3e-5 (pi), 9e-4 (the others)
    ratio = np.abs(reflected[win]).max() / peak
    if bound is None:
        assert ratio > 0.99, ratio  # the stiff PI top drive reflects the whole step
    else:
        assert ratio < bound, ratio  # measured 0.229 (zTorque), 0.378 (softTorque)


def _motor_work(res) -> np.ndarray:
    p = res["tau_m"] * res["omega_td"]
    return np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(res.time))])


@pytest.mark.parametrize("mode", ["pi", "torqueInput", "softTorque", "zTorque", "switching",
                                  "speedInput"])
def test_energy_never_exceeds_the_motors_work(runner, mode):
    # speedInput: 60 rpm imposed from the first step on, tau_m the torque it implies
    res = runner.run({"controlMode": mode, "nCells": 300, "tau_m_in": 15000.0,
                      "omega_td_in": 2 * math.pi}, stop_time=60.0,
                     outputs=["energy", "tau_m", "omega_td"])
    energy, work = res["energy"], _motor_work(res)
    assert np.all(np.isfinite(energy)) and work[-1] > 1e5
    # friction and damping only take energy out; 0.5% for the trapezoid of the work at 0.01 s
    assert np.all(energy <= work + 5e-3 * np.abs(work).max()), float(np.max(energy - work))


BAD = [
    ({"zTorqueImpedance": -1.0}, "zTorqueImpedance", "minimum"),
    ({"zTorqueImpedance": math.nan}, "zTorqueImpedance", "not finite"),
    ({"zTorqueCutoff": -0.1}, "zTorqueCutoff", "minimum"),
    ({"zTorqueCutoff": math.inf}, "zTorqueCutoff", "not finite"),
    ({"softTorqueImpedance": -5.0}, "softTorqueImpedance", "minimum"),
    ({"softTorqueFrequency": -1.0}, "softTorqueFrequency", "minimum"),
    ({"softTorqueFrequency": 900.0, "nCells": 100}, "softTorqueFrequency", "1/solverStep"),
    ({"softTorqueDamping": 0.0}, "softTorqueDamping", "> 0"),
    ({"softTorqueDamping": math.nan}, "softTorqueDamping", "not finite"),
    ({"controlMode": 6}, "controlMode", "maximum"),
    ({"controlMode": "zTorque", "zTorqueImpedance": 10.0, "nCells": 100}, "J_TD",
     "Z_feedback"),
]


@pytest.mark.parametrize("start,variable,limit", BAD, ids=[f"{b[1]}-{b[2]}" for b in BAD])
def test_bad_mitigation_parameter_is_rejected_with_a_message(runner, start, variable, limit):
    assert_start_refused(runner, start, variable, limit)


@pytest.fixture(scope="module")
def case1(runner):
    out = {}
    for mode in ("pi", "softTorque", "zTorque", "switching"):
        out[mode] = runner.run({**CASES["1"].start_values, "controlMode": mode}, stop_time=120.0,
                               outputs=["omega_bit", "omega_td", "min_omega", "controlStage",
                                        "stageSwitches"])
    return out


def _p2p(res) -> float:
    w = res["omega_bit"][res.time >= 60.0]
    return float(np.ptp(w))


@pytest.mark.parametrize("mode", ["softTorque", "zTorque", "switching"])
def test_mitigation_halves_the_bit_speed_oscillation_of_case_1(case1, mode):
    pi, res = _p2p(case1["pi"]), _p2p(case1[mode])
    assert pi > 150 * RPM  # the PI run is in stick-slip
    assert res < 0.5 * pi, (mode, res / RPM, pi / RPM)
    late = case1[mode].time >= 60.0
    # rotating at the set-point, not stuck (a stopped bit has no oscillation either)
    assert case1[mode]["omega_bit"][late].mean() == pytest.approx(60 * RPM, rel=0.02)


def test_switching_reaches_its_second_stage_and_stays(case1):
    res = case1["switching"]
    stage, switches = res["controlStage"], res["stageSwitches"]
    assert stage[0] == 1 and set(np.unique(stage)) <= {1.0, 2.0}
    last = int(np.flatnonzero(np.diff(switches))[-1]) + 1  # the last stage change
    assert res.time[last] < 20.0
    assert np.all(stage[last:] == 2) and np.all(switches[last:] == switches[last])
    assert switches[-1] % 2 == 1
    # in stage 2 the whole string is kinetic: the Coulomb torque is the constant mu_k one
    assert res["min_omega"][last:].min() > CASES["1"].start_values.get("omega_c", 14 * RPM)
    assert np.all(case1["pi"]["controlStage"] == 0)


@pytest.fixture(scope="module")
def records():
    import harness

    return {mode: harness.simulate({**CASES["1"].start_values, "controlMode": mode},
                                   stop_time=120.0)
            for mode in ("pi", "softTorque", "zTorque", "switching")}


@pytest.mark.parametrize("mode", ["pi", "softTorque", "zTorque", "switching"])
def test_rdf_mu_k_does_not_care_which_controller_ran(records, mode):
    from estimators import get_estimator

    est = get_estimator("rdf")(records[mode])
    # noise-free; measured -0.28% (softTorque), +0.12% (pi), -0.01% (zTorque, switching)
    assert est.mu_k == pytest.approx(CASES["1"].mu_k, rel=0.01), est.mu_k


@pytest.mark.parametrize("mode", ["softTorque", "zTorque", "switching"])
def test_ml_network_trained_under_pi_refuses_a_mitigated_record(records, mode):
    from estimators import EstimationError, get_estimator

    from estimators.ml.estimator import REFERENCE_WELL_MODEL

    with pytest.raises(EstimationError, match=f"controlMode = {mode} \\(trained on pi\\)"):
        get_estimator("ml")(records[mode], REFERENCE_WELL_MODEL)
    # no network named: outside the Well B network's domain, so the every-well network's turn,
    # whose prior holds only pi
    with pytest.raises(EstimationError, match=f"every_well: controlMode = {mode} is outside "
                                              "the prior the network was trained on "
                                              "\\(pi only\\)"):
        get_estimator("ml")(records[mode])


def test_ml_domain_checks_the_control_mode_only_when_the_record_gives_it(records):
    from estimators.ml.domain import TrainingDomain

    dom = TrainingDomain.from_parameter_sets([records["pi"].parameters])
    assert dom.fixed["controlMode"] == "pi"
    assert dom.differences(records["pi"].parameters) == []
    assert dom.differences(records["zTorque"].parameters) == ["controlMode = zTorque (trained on pi)"]
    # rig data say nothing of the rig's controller: not a difference
    without = {k: v for k, v in records["zTorque"].parameters.items() if k != "controlMode"}
    assert dom.differences(without) == []


@pytest.mark.parametrize("mode", ["softTorque", "switching"])
def test_the_observer_identifies_nothing_under_a_mitigation_mode(mode):
    """Measured off by up to a third under these modes (docs/model.md): None with the mode
    named, the value held back in the diagnostics; the same record under pi is estimated."""
    from estimators import get_estimator
    from estimators.observer import MITIGATION_MODES

    assert mode in MITIGATION_MODES
    sv = {**CASES["1"].start_values, "controlMode": mode}
    est = get_estimator("observer")(harness.simulate(sv, 600.0))
    assert est.mu_s is None and est.mu_k is None
    assert f"controlMode = {mode}" in est.reasons["mu_k"]
    assert est.diagnostics["mu_k_unidentified"] is not None
