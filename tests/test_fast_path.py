"""The FMUs' many-steps extension (``drillstringDoSteps``, fmu_src/fmi/fmu_steps.h) against the
plain fmi2SetReal/fmi2DoStep/fmi2GetReal calls it replaces in the harness's loops
(``FmuRunner.step_loop``): the same samples to the bit, the same errors, the same steps kept.

- The plant: a 120 s case-1 run (``FmuRunner.run``), and a torque-input run (controlMode
  torqueInput, tau_m_in per step).
- The observer: a 600 s estimate of a noisy case-1 record (law run and start-up stage).
- An input the FMU refuses half-way: the same FmuError (call, messages), the same steps done,
  the same samples before it; the instance accepts a new run afterwards.
- A binary without the symbol (an FMU built elsewhere) falls back to the plain calls.
- What the loop does not read: at its inner points the FMU computes only the outputs the
  loop reads (fmu_src/fmi/fmu_instance.c, fmu_do_steps), so every output an importer can read
  after the call, complete or stopped by a refused input, and every step after it, are
  checked against the plain calls.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

import harness
from estimators.observer import ObserverConfig, estimate, observer_fmu, run_inputs
from harness.fmu import FAST_PATH_SYMBOL, DirectCalls, FmuError, FmuRunner, default_fmu
from workflows.cases import case as paper_case

OUTPUTS = ["omega_td", "tau_m", "tau_surface", "omega_bit", "stuck_fraction", "energy"]
CASE_1 = paper_case("1").start_values


@pytest.fixture(scope="module")
def plant() -> Iterator[FmuRunner]:
    r = FmuRunner(default_fmu(), instance_name="fast-path-plant")
    yield r
    r.close()


@pytest.fixture(scope="module")
def observer() -> Iterator[FmuRunner]:
    r = FmuRunner(default_fmu("FrictionObserver"), instance_name="fast-path-observer")
    yield r
    r.close()


def _both(runner: FmuRunner, fn):
    """fn() with the fast path, then with the plain calls (the runner's setting restored)."""
    saved = runner.fast_path
    try:
        runner.fast_path = True
        fast = fn()
        runner.fast_path = False
        plain = fn()
    finally:
        runner.fast_path = saved
    return fast, plain


def test_the_binaries_have_the_extension(plant, observer):
    assert plant.has_fast_path and observer.has_fast_path
    assert plant.direct_calls().do_steps is not None


def test_plant_120s_case_1_identical(plant):
    fast, plain = _both(plant, lambda: plant.run(CASE_1, stop_time=120.0, step=0.01,
                                                 outputs=OUTPUTS))
    for name in OUTPUTS:
        assert np.array_equal(fast[name], plain[name]), name
        assert np.all(np.isfinite(fast[name])), name
    assert fast.time.size == 12001
    assert np.ptp(fast["tau_m"]) > 1e3  # the run did something (stick-slip)
    assert fast.calculated == plain.calculated


def test_plant_torque_input_identical(plant):
    """controlMode torqueInput: tau_m_in set before every step from an array."""
    n, h = 3000, 0.01
    t = np.arange(n) * h
    u = (8000.0 + 3000.0 * np.sin(2 * np.pi * 0.3 * t)).reshape(n, 1)
    vrs = [plant.vr(x) for x in OUTPUTS]

    def run() -> np.ndarray:
        plant.start(dict(CASE_1, controlMode="torqueInput"))
        data = np.empty((n + 1, len(vrs)))
        plant.step_loop(data, h, vrs, [plant.vr("tau_m_in")], u)
        return data

    fast, plain = _both(plant, run)
    assert np.array_equal(fast, plain)
    assert np.all(np.isfinite(fast))
    # the input arrived: the motor torque output is tau_m_in of the step just taken
    assert np.array_equal(fast[1:, OUTPUTS.index("tau_m")], u[:, 0])


def test_observer_estimate_600s_identical():
    rec = harness.simulate(CASE_1, stop_time=600.0, sample_rate=100.0, snr_db=10.0, seed=4)
    cfg = ObserverConfig()
    runner = observer_fmu(cfg)
    fast, plain = _both(runner, lambda: estimate(rec, cfg))
    assert fast.mu_s == plain.mu_s and fast.mu_k == plain.mu_k
    assert fast.mu_s is not None and fast.mu_k is not None
    hf, hp = fast.diagnostics["history"], plain.diagnostics["history"]
    assert set(hf) == set(hp)
    for name in hf:
        assert np.array_equal(hf[name], hp[name]), name
    assert hf["time"].size == 60001


def test_a_refused_input_mid_run_fails_alike(observer):
    """omega_td_meas above its maximum at sample 700: the same FmuError on both paths, 700
    steps done, the samples before it identical; the instance runs again afterwards."""
    n, h = 1500, 0.01
    tau = np.full(n + 1, 9000.0)
    omega = np.full(n + 1, 6.0)
    omega[700] = 2000.0  # omega_td_meas max = 1000 rad/s
    outs = ["mu_s_hat", "mu_k_hat", "omega_bit_hat", "e"]
    vrs = [observer.vr(x) for x in outs]
    u = np.ascontiguousarray(np.column_stack([tau[:n], omega[:n]]))

    def run() -> tuple[FmuError, np.ndarray]:
        observer.start({})
        data = np.full((n + 1, len(vrs)), -7.0)
        with pytest.raises(FmuError) as info:
            observer.step_loop(data, h, vrs,
                               [observer.vr("tau_m_meas"), observer.vr("omega_td_meas")], u)
        return info.value, data

    (ef, df), (ep, dp) = _both(observer, run)
    assert ef.call == ep.call == "fmi2SetReal(inputs)"
    assert ef.messages == ep.messages
    assert len(ef.messages) == 1 and "omega_td_meas = 2000 is above its maximum 1000" \
        in ef.messages[0], ef.messages
    assert ef.steps_done == ep.steps_done == 700
    assert np.array_equal(df, dp)
    assert np.all(np.isfinite(df[:701])) and np.all(df[701:] == -7.0)
    # through the observer's own loop: the same error from run_inputs
    fast, plain = _both(observer, lambda: _error_of(lambda: run_inputs(
        tau, omega, 100.0, {}, observer, outputs=outs)))
    assert (fast.call, fast.messages, fast.steps_done) == \
        (plain.call, plain.messages, plain.steps_done)
    # a set refused leaves the instance usable: a clean run afterwards is identical too
    ok_f, ok_p = _both(observer, lambda: run_inputs(tau[:800], np.full(800, 6.0), 100.0, {},
                                                    observer, outputs=outs))
    for name in outs:
        assert np.array_equal(ok_f[name], ok_p[name]), name


def _error_of(fn) -> FmuError:
    with pytest.raises(FmuError) as info:
        fn()
    return info.value


def test_a_failing_step_fails_alike(plant):
    """fmi2DoStep refused (the instance is terminated after 50 steps): both paths report the
    step's own error with the steps done before it."""
    vrs = [plant.vr("omega_td")]

    def run() -> FmuError:
        plant.start(CASE_1)
        data = np.empty((51, 1))
        plant.step_loop(data, 0.01, vrs)
        plant.fmu.terminate()
        more = np.empty((11, 1))
        err = _error_of(lambda: plant.step_loop(more, 0.01, vrs))
        return err

    fast, plain = _both(plant, run)
    assert fast.call == plain.call == "fmi2DoStep"
    assert fast.messages == plain.messages
    assert any("fmi2DoStep is not allowed in state 'terminated'" in m for m in fast.messages), \
        fast.messages
    assert fast.steps_done == plain.steps_done == 0


def test_without_the_symbol_the_plain_calls_are_made(plant, monkeypatch):
    """An FMU built elsewhere has no drillstringDoSteps: the loop falls back to the standard
    calls and gives the same samples."""
    vrs = [plant.vr(x) for x in OUTPUTS]
    plant.start(CASE_1)
    with_ext = np.empty((501, len(vrs)))
    plant.step_loop(with_ext, 0.01, vrs)
    real = plant.direct_calls

    def without() -> DirectCalls:
        calls = real()
        assert calls.do_steps is not None
        return DirectCalls(calls.component, calls.do_step, calls.get_real, calls.set_real, None)

    monkeypatch.setattr(plant, "direct_calls", without)
    assert plant.fast_path
    plant.start(CASE_1)
    fallback = np.empty((501, len(vrs)))
    plant.step_loop(fallback, 0.01, vrs)
    assert np.array_equal(with_ext, fallback)
    assert FAST_PATH_SYMBOL == "drillstringDoSteps"


def _real_outputs(runner: FmuRunner) -> list[str]:
    return [v.name for v in runner.md.modelVariables
            if v.causality == "output" and v.type == "Real"]


def _all_outputs(runner: FmuRunner) -> np.ndarray:
    return np.array(runner.get_real(_real_outputs(runner)))


@pytest.mark.parametrize("read", [["omega_td"], [], ["energy", "tau_surface"]])
def test_what_the_loop_does_not_read_is_complete_after_it(plant, read):
    """The loop reads one output (or none, or energy): afterwards every Real output, and every
    output of the off-grid and tiny steps that follow (interpolated between, or reusing, the
    loop's last snapshots), equals the plain calls'."""
    names = _real_outputs(plant)
    assert {"energy", "stuck_fraction", "min_omega", "omega_bit"} <= set(names)
    vrs = [plant.vr(x) for x in read]

    def run() -> list[np.ndarray]:
        plant.start(CASE_1)
        data = np.empty((3001, len(vrs)))
        plant.step_loop(data, 0.01, vrs)  # 30 s: into stick-slip
        seen = [data, _all_outputs(plant)]
        for h in (0.0037, 1e-9, 0.0063, 0.02):
            plant.do_step(h)
            seen.append(_all_outputs(plant))
        return seen

    fast, plain = _both(plant, run)
    for a, b in zip(fast, plain):
        assert np.array_equal(a, b)
    assert np.all(np.isfinite(fast[1]))
    after = dict(zip(names, fast[1]))
    assert after["stuck_fraction"] > 0.0 or after["min_omega"] < after["omega_bit"]


def test_a_refused_input_leaves_every_output_complete(plant):
    """tau_m_in refused at step 400 of a torqueInput run that reads only omega_td: the FMU is
    left at the last inner point, and every output there equals the plain calls'."""
    n, h = 1000, 0.01
    u = np.full((n, 1), 9000.0)
    u[400, 0] = float("inf")
    vrs = [plant.vr("omega_td")]

    def run() -> tuple[FmuError, np.ndarray, np.ndarray]:
        plant.start(dict(CASE_1, controlMode="torqueInput"))
        data = np.empty((n + 1, 1))
        err = _error_of(lambda: plant.step_loop(data, h, vrs, [plant.vr("tau_m_in")], u))
        return err, data, _all_outputs(plant)

    (ef, df, of), (ep, dp, op) = _both(plant, run)
    assert ef.steps_done == ep.steps_done == 400
    assert ef.messages == ep.messages and "tau_m_in" in ef.messages[0], ef.messages
    assert np.array_equal(df[:401], dp[:401])
    assert np.array_equal(of, op)
    assert np.all(np.isfinite(of))
