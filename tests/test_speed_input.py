"""controlMode = speedInput: the top-drive speed omega_td_in imposed at the top of the string.

Each against an independent derivation:

- the speed trace of a `pi` run imposed: at the solver step the same speeds enter the same
  string, so tau_surface and omega_bit are the pi run's to the bit and tau_m (the torque the
  top drive's balance implies) is the PI's to the rounding of J_TD*d(omega)/dt; at 100 Hz the
  trace is linearly interpolated between samples, and tau_surface follows the pi run within
  the torque that interpolation error launches (plus, at a few samples, one node's static
  friction torque where a node breaks free a solver step apart);
- steady rotation at a constant imposed speed after a ramp: tau_surface = the Coulomb torque
  mu_k * integral(r_o F_N ds) + the viscous torque k_t * omega * integral(rho J ds)
  (harness.well.Well), both normal-force models, FMI 2 and FMI 3, within 0.5%; and tau_m =
  tau_surface (the top drive does not accelerate);
- a speed jump from rest: the surface torque at once Z_1*delta_omega, then the step response of
  a damped semi-infinite string (telegraph equation) until the first reflection comes back;
- passivity with the implied motor torque (in tests/test_control_modes.py with the other
  modes); a non-finite omega_td_in refused naming it; state save/restore; the XML's control
  modes against the core's; the record's handling by the estimators.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import ive

import dropin
import harness
from estimators import EstimationError, get_estimator
from estimators.hybrid.replay import replay_fit
from harness.cosim import Connection, CoSimulation, FmuBlock
from harness.fmu import FmuError, FmuRunner, default_fmu
from harness.well import Well
from reference import RPM, reference_string
from workflows.cases import CASES

CASE_1 = CASES["1"].start_values
SPEED = {"controlMode": "speedInput"}
SOLVER_STEP = 0.01 / 12  # the default grid: 12 solver steps per 0.01 s


def _replay(runner: FmuRunner, step: float, stop: float, outputs: list[str]):
    """Case 1 under pi, then its omega_td trace imposed: the value set before the step to
    t + h is the pi run's speed at t + h (the input's meaning, modelDescription/DrillString.xml)."""
    n = int(round(stop / step))
    pi = dropin.run_steps(runner, CASE_1, step, n, outputs)
    imposed = dropin.run_steps(runner, {**CASE_1, **SPEED}, step, n, outputs,
                   {"omega_td_in": pi["omega_td"][1:]})
    return pi, imposed


def test_the_pi_runs_speed_trace_at_the_solver_step_gives_the_pi_run_to_the_bit(runner):
    outputs = ["omega_td", "tau_surface", "tau_m", "omega_bit"]
    pi, imposed = _replay(runner, SOLVER_STEP, 60.0, outputs)
    assert runner.calculated_parameters()["solverStep"] == pytest.approx(SOLVER_STEP, rel=1e-12)
    assert np.ptp(pi["omega_bit"]) > 150 * RPM  # the trace holds stick-slip
    for name in ("omega_td", "tau_surface", "omega_bit"):
        np.testing.assert_array_equal(imposed[name], pi[name], err_msg=name)
    # tau_m = tau_surface + J_TD*(omega_n - omega_n-1)/dt inverts the PI run's explicit step
    # omega_n = omega_n-1 + dt*(tau_m - tau_surface)/J_TD, whose rounding of omega_n (half an
    # ulp) comes back multiplied by J_TD/dt
    j_td = runner.parameter_values()["J_TD"]
    bound = j_td / SOLVER_STEP * np.spacing(np.abs(pi["omega_td"]).max()) \
        + 1e-12 * np.abs(pi["tau_m"]).max()
    err = np.abs(imposed["tau_m"] - pi["tau_m"]).max()
    assert err <= bound, (err, bound)  # measured 1.5e-9 N.m, bound 3.1e-9


def test_the_pi_runs_speed_trace_at_100_hz_gives_its_surface_torque_within_the_interpolation_error(
        runner):
    """Sampled at 0.01 s, the trace is linearly interpolated between samples: the imposed speed
    departs from the PI's by e(t) (zero at the samples). The torque at a sample is Z*(omega -
    beta): omega agrees, and what differs in beta is what the string sends back of the waves
    Z*e launched, at most Z*max|e|, as long as every node sticks and slips at the same step in
    both runs. A node that breaks free one solver step apart changes the torque for a moment by
    at most its static friction torque, mu_s*r_o*F_N*dx. Checked over the first 15 s (the
    breakaway at 4.5 s and two cycles): later the bit's slip onsets drift apart by steps, and a
    stick-slip cycle keeps any shift of its phase (measured: 19.5 s on)."""
    fine = dropin.run_steps(runner, CASE_1, SOLVER_STEP, 12 * 1500, ["omega_td"])["omega_td"]
    t_fine = np.arange(fine.size) * SOLVER_STEP
    e = fine - np.interp(t_fine, t_fine[::12], fine[::12])
    pi, imposed = _replay(runner, 0.01, 15.0, ["omega_td", "tau_surface"])
    np.testing.assert_array_equal(pi["omega_td"], fine[::12])  # the same run, sampled
    calc = runner.calculated_parameters()
    wave_bound = calc["pipeImpedance"] * np.abs(e).max()
    params = runner.parameter_values()
    well = Well.from_parameters(params)
    node_bound = params["mu_s"] * well.profile().torque_density.max() \
        * max(s.c for s in well.sections) * SOLVER_STEP
    diff = np.abs(imposed["tau_surface"] - pi["tau_surface"])
    assert np.abs(pi["tau_surface"]).max() > 2e4
    # measured: Z*max|e| = 1.59 N.m, 8 of 1501 samples above it, largest 6.3 N.m; node 104 N.m
    assert np.mean(diff > wave_bound) < 0.01, (np.mean(diff > wave_bound), wave_bound)
    assert diff.max() <= node_bound, (diff.max(), node_bound)


def _steady_start(model: str) -> dict:
    # mu_s = mu_k: no stick-slip to excite, every node kinetic at 60 rpm
    return {"mu_s": 0.2, "mu_k": 0.2, "normalForceModel": model}


def _ramp(omega: float, ramp: float, step: float, n: int) -> np.ndarray:
    """omega_td_in before each step: a ramp from rest to ``omega`` over ``ramp`` s, then held."""
    return omega * np.minimum(1.0, (np.arange(n) + 1) * step / ramp)


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", ["gravity", "softString"])
def test_steady_rotation_at_an_imposed_speed_gives_the_analytic_torque(runner, model, fmi):
    omega, step, stop = 60 * RPM, 0.1, 150.0
    n = int(round(stop / step))
    trace = _ramp(omega, 20.0, step, n)
    outputs = ["tau_surface", "tau_m", "omega_td", "min_omega"]
    start = {**_steady_start(model), **SPEED}
    if fmi == 2:
        res = dropin.run_steps(runner, start, step, n, outputs, {"omega_td_in": trace})
    else:
        fmu3 = dropin.Fmi3Runner()
        try:
            res = fmu3.run_steps({**_steady_start(0 if model == "gravity" else 1),
                                  "controlMode": 5}, step, n, outputs, {"omega_td_in": trace})
        finally:
            fmu3.close()
    runner.start(_steady_start(model))  # the parameters the FMU used, for the well
    params = runner.parameter_values()
    late = np.arange(n + 1) * step > stop - 10.0
    assert res["min_omega"][late].min() > 55 * RPM  # kinematic everywhere
    assert res["omega_td"][-1] == omega
    expected = Well.from_parameters(params).steady_surface_torque(0.2, omega, params["k_t"])
    got = res["tau_surface"][late].mean()
    # measured: -2e-5 (gravity), -6.8e-4 (softString)
    assert got == pytest.approx(expected, rel=5e-3), (got, expected)
    # a top drive that does not accelerate: the motor torque is the surface torque
    assert res["tau_m"][late].mean() == pytest.approx(got, rel=1e-5)


def _step_response(t: float, k_t: float) -> float:
    """Surface torque over Z*delta_omega after a speed step at the top of a damped
    semi-infinite string: its input admittance is Z*sqrt(1 + k_t/s) (telegraph equation), so
    the step gives L^-1[sqrt(s + k_t)/s^(3/2)] = g(t) + k_t*int_0^t g, g = e^(-k_t t/2)*I0(k_t t/2)."""
    if t <= 0.0:
        return 0.0
    g = lambda x: ive(0, 0.5 * k_t * x)  # noqa: E731  (ive(0, x) = e^-x * I0(x))
    return g(t) + k_t * quad(g, 0.0, t)[0]


def test_a_speed_jump_from_rest_raises_the_surface_torque_at_once_by_z_times_the_jump(runner):
    """Well B is vertical (no side force) down to 300 m: until the first reflection from the
    friction below comes back (2*300 m/c), the top sees a damped semi-infinite pipe. The jump,
    set for the first 0.01 s step, is a ramp over that step; the analytic response is the step
    response averaged over it."""
    pipe = reference_string()[0]
    jump, step = 60 * RPM, 0.01
    res = dropin.run_steps(runner, SPEED, step, 30, ["tau_surface", "omega_td"],
               {"omega_td_in": np.full(30, jump)})
    k_t = runner.parameter_values()["k_t"]
    assert runner.calculated_parameters()["pipeImpedance"] == pytest.approx(pipe.Z, rel=1e-12)
    z_jump = pipe.Z * jump
    t = np.arange(31) * step
    assert res["tau_surface"][0] == 0.0 and res["omega_td"][1] == jump
    # at once: the first sample is Z_1*delta_omega (damping adds k_t*t/2 = 5e-4 by then)
    assert res["tau_surface"][1] == pytest.approx(z_jump, rel=1e-3)
    before_echo = (t >= step) & (t < 2 * 300.0 / pipe.c - 0.005)
    response = np.array([quad(_step_response, x - step, x, args=(k_t,))[0] / step
                         for x in t[before_echo]])
    err = np.abs(res["tau_surface"][before_echo] / z_jump - response).max()
    assert before_echo.sum() >= 20 and err < 1e-4, err  # measured 4.2e-5


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_speed_input_is_refused_naming_it(runner, bad):
    runner.start(SPEED)
    runner.set_values({"omega_td_in": 3.0})
    runner.do_step(0.01)
    with pytest.raises(FmuError, match="omega_td_in = .* is not finite"):
        runner.set_values({"omega_td_in": bad})
    runner.do_step(0.01)  # the instance goes on with the last accepted speed
    out = runner.get_real(["omega_td", "tau_m", "tau_surface", "omega_bit"])
    assert np.all(np.isfinite(out)) and out[0] == 3.0


def test_a_non_finite_speed_input_is_refused_by_the_fmi3_build():
    fmu3 = dropin.Fmi3Runner()
    try:
        fmu3.run_steps({"controlMode": 5}, 0.01, 1, ["omega_td"])
        with pytest.raises(Exception, match="fmi3SetFloat64"):
            fmu3.set({"omega_td_in": math.nan})
        assert any("omega_td_in = nan is not finite" in m for m in fmu3.messages), fmu3.messages
    finally:
        fmu3.close()


def test_the_fmu_state_holds_the_speed_inputs_ramp(runner):
    """Saved after a communication step of a speed-input run with a bit torque, restored: the
    same inputs give the same outputs, also through off-grid steps (a ramp that ends between
    solver steps)."""
    rng = np.random.default_rng(7)
    speeds = 6.0 + 0.3 * rng.standard_normal(400)
    steps = np.where(np.arange(400) % 3 == 0, 0.0037, 0.01)
    outs = [runner.vr(n) for n in ("omega_td", "tau_m", "tau_surface", "omega_bit", "energy")]
    runner.start({**CASE_1, **SPEED, "tau_bit": 2000.0})
    fmu = runner.fmu

    def go(k0: int, k1: int) -> np.ndarray:
        rows = []
        for k in range(k0, k1):
            runner.set_values({"omega_td_in": float(speeds[k])})
            runner.do_step(float(steps[k]))
            rows.append(fmu.getReal(outs))
        return np.array(rows)

    go(0, 200)
    state, t_saved = fmu.getFMUstate(), runner.time
    first = go(200, 400)
    fmu.setFMUstate(state)
    runner.time = t_saved
    again = go(200, 400)
    fmu.freeFMUstate(state)
    np.testing.assert_array_equal(first, again)


def test_the_xml_control_modes_are_the_cores_in_order():
    """modelDescription/DrillString.xml's ControlMode items and rig.h's DsControlMode: the same
    values, the names in the same order (speedInput = DS_CONTROL_SPEED_INPUT)."""
    xml = (dropin.ROOT / "modelDescription" / "DrillString.xml").read_text()
    block = xml[xml.index('<SimpleType name="ControlMode">'):]
    block = block[:block.index("</SimpleType>")]
    items = [(n, int(v)) for n, v in re.findall(r'<Item name="(\w+)" value="(\d+)"', block)]
    header = (dropin.ROOT / "fmu_src" / "core" / "rig.h").read_text()
    enum = [(n, int(v)) for n, v in re.findall(r"DS_CONTROL_(\w+) = (\d+)", header)]
    camel = [(re.sub(r"_(\w)", lambda m: m.group(1).upper(), n.lower()), v) for n, v in enum]
    assert camel == items, (camel, items)
    n_modes = int(re.search(r"#define DS_CONTROL_N_MODES (\d+)", header).group(1))
    assert n_modes == len(items)


def test_both_inputs_in_the_co_simulation_master_beside_the_observer(runner):
    """The plant in speedInput with the speed and the bit torque as schedules, the observer fed
    its tau_m and omega_td: the plant's outputs are those of a stand-alone run with the same
    inputs, bit for bit, and the observer's are finite."""
    def speed(t: float) -> float:
        return 2 * math.pi * min(1.0, (t + 0.01) / 3.0)

    def bit(t: float) -> float:
        return 3000.0 if t >= 5.0 else 0.0

    sim = CoSimulation(
        [FmuBlock("plant", runner, SPEED, outputs=["tau_m", "omega_td", "tau_surface"]),
         FmuBlock("observer", default_fmu("FrictionObserver"), {}, outputs=["mu_s_hat", "e"],
                  inputs=["tau_m_meas", "omega_td_meas"])],
        [Connection("plant.tau_m", "observer.tau_m_meas"),
         Connection("plant.omega_td", "observer.omega_td_meas")],
        schedules={"plant.omega_td_in": speed, "plant.tau_bit": bit})
    res = sim.run(10.0)
    alone = runner.run(SPEED, stop_time=10.0, outputs=["tau_m", "omega_td", "tau_surface"],
                       inputs=lambda t: {"omega_td_in": speed(t), "tau_bit": bit(t)})
    for name in ("tau_m", "omega_td", "tau_surface"):
        np.testing.assert_array_equal(res[f"plant.{name}"], alone[name], err_msg=name)
    assert alone["omega_td"][-1] == 2 * math.pi
    assert np.all(np.isfinite(res["observer.mu_s_hat"])) and np.all(np.isfinite(res["observer.e"]))


@pytest.fixture(scope="module")
def speed_record():
    """Case 1 made under speedInput from the pi run's 100 Hz speed trace, 120 s."""
    pi = harness.simulate(CASE_1, 120.0)
    trace = pi.omega_td[1:].copy()

    def pi_speed_trace(t: float) -> dict[str, float]:
        return {"omega_td_in": float(trace[int(round(t * 100.0))])}

    return pi, harness.simulate({**CASE_1, **SPEED}, 120.0, inputs=pi_speed_trace)


def test_a_speed_input_record_is_refused_by_the_replay_and_the_network(speed_record):
    _, rec = speed_record
    assert rec.parameters["controlMode"] == "speedInput"
    fit = replay_fit(rec, 0.187, (0.186, 0.188))
    assert fit.mu_s is None and "speed-input record has no controller" in fit.reason
    with pytest.raises(EstimationError, match="controlMode = speedInput"):
        get_estimator("ml")(rec)


def test_the_rdf_reads_a_speed_input_record_as_the_pi_record(speed_record):
    """The RDF marches the measured surface signals down the string: it does not depend on what
    drove the top (measured: mu_k 0.18731 against 0.18723 on the pi record, true 0.187)."""
    pi, rec = speed_record
    rdf = get_estimator("rdf")
    on_pi, on_speed = rdf(pi).mu_k, rdf(rec).mu_k
    assert on_speed == pytest.approx(on_pi, rel=2e-3), (on_speed, on_pi)
    assert on_speed == pytest.approx(CASES["1"].mu_k, rel=5e-3)
