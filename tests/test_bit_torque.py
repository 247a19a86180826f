"""The bit on bottom: the input tau_bit, the boundary condition tau(t,L) = tau_bit (positive
opposes forward rotation; 0, the default, is off bottom).

Against independent derivations, for both normal-force models and both FMI versions, with the
PI top drive holding 150 rpm and mu_s = mu_k (steady rotation, every node kinetic):

- steady rotation: the surface torque is the off-bottom torque (harness.well.Well: Coulomb
  mu_k * integral(r_o F_N ds) + viscous k_t * omega * integral(rho J ds)) plus tau_bit, within
  0.5%; the bit torque crosses the string unchanged (with minus without it = tau_bit);
- a step of tau_bit: nothing changes at the surface for one wave travel time (sum of L/c,
  harness.well.Well.travel_time), then the front arrives within a sample, its height the
  transmission into the pipe times the reflection at the top drive's inertia, damped by
  exp(-k_t*travel/2) on the way;
- a non-finite tau_bit refused with a message naming it; a record simulated with the bit on
  bottom refused by the estimators, which model the string off bottom.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dropin
import harness
from estimators import EstimationError, get_estimator
from estimators.checks import Requirements, check_record
from harness.fmu import FmuError
from harness.well import Well
from reference import RPM

OMEGA = 150 * RPM
TAU_BIT = 5000.0  # N.m


def _start(model: str, fmi: int) -> dict:
    nf = model if fmi == 2 else {"gravity": 0, "softString": 1}[model]
    return {"mu_s": 0.2, "mu_k": 0.2, "normalForceModel": nf, "omega_sp": OMEGA}


def _runs(runner, model: str, fmi: int, step: float, n: int, outputs: list[str],
          tau_bit: list[np.ndarray]) -> list[dict[str, np.ndarray]]:
    """One run per tau_bit schedule (n values each), on the FMI 2 or the FMI 3 build."""
    if fmi == 2:
        return [dropin.run_steps(runner, _start(model, 2), step, n, outputs, {"tau_bit": u})
                for u in tau_bit]
    fmu3 = dropin.Fmi3Runner()
    try:
        return [fmu3.run_steps(_start(model, 3), step, n, outputs, {"tau_bit": u})
                for u in tau_bit]
    finally:
        fmu3.close()


def _well(runner, model: str) -> tuple[Well, dict]:
    runner.start(_start(model, 2))
    params = runner.parameter_values()
    return Well.from_parameters(params), params


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", ["gravity", "softString"])
def test_steady_surface_torque_is_the_off_bottom_torque_plus_the_bit_torque(runner, model, fmi):
    step, n = 0.1, 2500
    off, on = _runs(runner, model, fmi, step, n, ["tau_surface", "min_omega", "omega_td"],
                    [np.zeros(n), np.full(n, TAU_BIT)])
    well, params = _well(runner, model)
    late = np.arange(n + 1) * step > 240.0
    assert on["min_omega"][late].min() > 140 * RPM  # kinematic everywhere
    assert abs(on["omega_td"][-1] - OMEGA) < 1e-4 * OMEGA
    off_bottom = well.steady_surface_torque(0.2, OMEGA, params["k_t"])
    got = on["tau_surface"][late].mean()
    # measured: -9e-5 (gravity), -5.7e-4 (softString)
    assert got == pytest.approx(off_bottom + TAU_BIT, rel=5e-3), (got, off_bottom)
    # the same string without it: the difference is the bit torque (measured 1.7e-7)
    assert got - off["tau_surface"][late].mean() == pytest.approx(TAU_BIT, rel=1e-5)


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", ["gravity", "softString"])
def test_a_step_of_the_bit_torque_reaches_the_surface_after_one_travel_time(runner, model, fmi):
    """tau_bit steps to 5 kN.m at t_s = 60 s (set before the step that starts there). The
    runs with and without the step are the same numbers until the front arrives (exact
    transport: nothing travels faster than c). The front's torque passes into the pipe with
    T = 2*Z_pipe/(Z_pipe + Z_bha), and the top drive's inertia holds its speed as it arrives
    (reflection +1 for torque: J_TD*d(omega)/dt moves omega by 2.4 kN.m*0.01 s/J_TD in a
    sample, Z times that is 4 N.m, 0.2%); damping takes exp(-k_t*t/2) of a front on the way."""
    step, t_s = 0.01, 60.0
    n, k_s = 6300, 6000
    stepped = np.where(np.arange(n) >= k_s, TAU_BIT, 0.0)
    off, on = _runs(runner, model, fmi, step, n, ["tau_surface"], [np.zeros(n), stepped])
    well, params = _well(runner, model)
    t = np.arange(n + 1) * step
    diff = on["tau_surface"] - off["tau_surface"]
    first = int(np.flatnonzero(diff != 0.0)[0])
    arrival = t_s + well.travel_time
    # the front reaches the top between the samples around t_s + travel (measured: at 60.90 s
    # for 60.893 s): within a sample, and not before it
    assert arrival - step < t[first] <= arrival + step, (t[first], arrival)
    pipe, bha = well.sections
    transmitted = 2.0 * pipe.Z / (pipe.Z + bha.Z) * TAU_BIT
    height = 2.0 * transmitted * math.exp(-0.5 * params["k_t"] * well.travel_time)
    assert diff[first] == pytest.approx(height, rel=1e-2), (diff[first], height)  # 5e-4


def test_a_non_finite_bit_torque_is_refused_naming_it(runner):
    runner.start({"tau_bit": 1000.0})
    runner.do_step(0.01)
    for bad in (math.nan, math.inf):
        with pytest.raises(FmuError, match="tau_bit = .* is not finite"):
            runner.set_values({"tau_bit": bad})
    runner.do_step(0.01)
    assert np.all(np.isfinite(runner.get_real(["tau_surface", "omega_bit", "energy"])))
    with pytest.raises(FmuError, match="tau_bit = .* is not finite"):
        runner.run({"tau_bit": -math.inf}, stop_time=0.1)


def test_a_non_finite_bit_torque_is_refused_by_the_fmi3_build():
    fmu3 = dropin.Fmi3Runner()
    try:
        fmu3.run_steps({}, 0.01, 1, ["tau_surface"])
        with pytest.raises(Exception, match="fmi3SetFloat64"):
            fmu3.set({"tau_bit": math.inf})
        assert any("tau_bit = inf is not finite" in m for m in fmu3.messages), fmu3.messages
    finally:
        fmu3.close()


def test_a_record_with_the_bit_on_bottom_is_refused_by_the_estimators():
    """Every estimator models the string off bottom: a record simulated with a bit torque,
    constant or scheduled, is refused by the record checks they share, naming it; tau_bit = 0
    is off bottom and passes."""
    on_bottom = harness.simulate({"tau_bit": 4000.0}, 120.0)
    with pytest.raises(EstimationError, match=r"bit on bottom \(tau_bit = 4000 N\*m\): the RDF"):
        get_estimator("rdf")(on_bottom)

    def bit_after_10_s(t: float) -> dict[str, float]:
        return {"tau_bit": 4000.0 if t >= 10.0 else 0.0}

    scheduled = harness.simulate({}, 20.0, inputs=bit_after_10_s)
    assert scheduled.meta["input_names"] == ["tau_bit"]
    req = Requirements("the observer", ("tau_m", "omega_td"))
    with pytest.raises(EstimationError, match="a tau_bit input schedule"):
        check_record(scheduled, req)
    assert check_record(harness.simulate({"tau_bit": 0.0}, 20.0), req) == 100.0
