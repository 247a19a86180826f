"""The industry baseline: one friction factor from the mean rotating torque (soft-string model).

In steady rotation the surface torque is the integral of r_o*mu_k*F_N plus the damping torque
(tests/test_physics.py checks the plant against tests/reference.py), so on a soft-string
plant rotating steadily the baseline must return the true mu_k; elsewhere it is biased, and
it says why it gives no mu_s.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

import harness
from estimators import EstimationError, get_estimator
from estimators.baseline import BaselineConfig, estimate
from harness.units import RPM


@pytest.fixture(scope="module")
def steady():
    """Soft-string plant at 150 rpm: kinematic everywhere after the start-up."""
    return harness.simulate({"mu_s": 0.3, "mu_k": 0.2, "normalForceModel": "softString",
                             "bitDepth": 2200.0}, 90.0, inputs=lambda t: {"omega_sp": 150 * RPM})


def test_steady_rotation_gives_the_true_kinetic_factor(steady):
    est = get_estimator("baseline")(steady)
    assert est.method == "baseline" and est.mu_s is None and est.omega_c is None
    assert est.mu_k == pytest.approx(0.2, rel=0.005)
    assert "single friction factor" in est.reasons["mu_s"]
    lo, hi = est.intervals["mu_k"]
    assert lo <= 0.2 <= hi
    # the motor torque gives the same mean (the top drive does not accelerate on average)
    motor = estimate(steady, BaselineConfig(torque="motor"))
    assert motor.mu_k == pytest.approx(0.2, rel=0.005)
    # any window after the start-up says the same
    late = estimate(steady, BaselineConfig(window=(60.0, 90.0)))
    assert late.mu_k == pytest.approx(est.mu_k, rel=0.003)
    assert late.diagnostics["window"] == (60.0, 90.0)
    # once the start-up's torsional ring-down has died out the torque is steady and the
    # interval is the mean's standard error and the model's 0.25%: narrow, and holding 0.2
    assert late.diagnostics["torque_oscillation"].steady
    lo, hi = late.intervals["mu_k"]
    assert lo <= 0.2 <= hi and hi - lo < 0.01 * 0.2


def test_a_soft_string_factor_of_a_string_of_another_normal_force_is_withheld():
    """Steady rotation on the gravity plant (150 rpm, mu_k 0.2): the record's own normal force
    gives the true factor, and the soft-string force (about 30% more on Well B,
    docs/baseline.md) another one. The baseline must not return that one as mu_k with its
    0.25% interval: it withholds it, naming both factors and the way to the right one."""
    import re

    rec = harness.simulate({"mu_s": 0.3, "mu_k": 0.2, "bitDepth": 2200.0}, 90.0,
                           inputs=lambda t: {"omega_sp": 150 * RPM})
    own = estimate(rec, BaselineConfig(normal_force="record"))
    assert own.mu_k == pytest.approx(0.2, rel=0.005)
    est = estimate(rec)
    assert est.mu_k is None and est.intervals == {}
    why = est.reasons["mu_k"]
    assert "normal force decides" in why and "normal_force='record'" in why, why
    soft, record_model = (float(x) for x in re.findall(r"(\d\.\d{4})", why)[:2])
    assert record_model == pytest.approx(own.mu_k, abs=1e-4)
    assert abs(soft / 0.2 - 1) > 0.05 and soft == pytest.approx(
        est.diagnostics["mu_k_unidentified"], abs=1e-4)


def without(rec, name):
    """The record without the parameter ``name`` in its metadata."""
    return replace(rec, parameters={k: v for k, v in rec.parameters.items() if k != name},
                   start_values={k: v for k, v in rec.start_values.items() if k != name})


@pytest.mark.parametrize("name", ["k_t", "bitDepth"])
def test_a_record_without_what_the_baseline_needs_is_refused_by_name(steady, name):
    with pytest.raises(EstimationError, match=f"has no {name}"):
        estimate(without(steady, name))


def test_no_window_and_no_rotation_are_refused(steady):
    with pytest.raises(EstimationError, match="holds no samples"):
        estimate(steady, BaselineConfig(window=(200.0, 300.0)))
    still = harness.simulate({}, 20.0, inputs=lambda t: {"omega_sp": 0.0})
    with pytest.raises(EstimationError, match="does not rotate"):
        estimate(still)


def test_stick_slip_gives_no_number_but_the_reason_and_the_swing():
    """Case 1 (gravity normal force, stick-slip): the mean torque is not the kinetic torque
    (the value is 0.147 for 0.187, docs/baseline.md); an interval spanning the torque's swing
    (-0.006 to 0.43 on a drilling log) says nothing, so mu_k is not identified, with the
    reason naming the stick-slip and the swing, and the value in the diagnostics."""
    rec = harness.simulate({"mu_s": 0.34, "mu_k": 0.187}, 120.0,
                           inputs=lambda t: {"omega_sp": 60 * RPM})
    est = estimate(rec)
    assert est.mu_k is None and est.intervals == {}
    why = est.reasons["mu_k"]
    assert "stick-slip" in why and "not the kinetic torque" in why and " to " in why, why
    assert est.diagnostics["mu_k_unidentified"] < 0.9 * 0.187  # the bias of docs/baseline.md


def _with_depths(rec, bit, hole):
    import numpy as np

    n = rec.time.size
    return replace(rec, bit_depth=np.full(n, 2200.0) + bit, hole_depth=np.full(n, 2200.0) + hole)


def test_a_window_with_a_stop_a_depth_change_or_the_bit_on_bottom_is_refused(steady):
    """One factor cannot average a stop, two depths or the bit's torque into the rotating
    torque: each is named with where."""
    import numpy as np

    t = steady.time
    w = steady.omega_td.copy()
    w[(t > 70) & (t < 75)] = 0.0
    with pytest.raises(EstimationError, match=r"the rotation stops in the averaging window .*"
                                              r"from t = 70\.\d s"):
        estimate(replace(steady, omega_td=w))
    moving = _with_depths(steady, np.where(t > 60, 3.0, 0.0), 5.0)
    with pytest.raises(EstimationError, match=r"the bit moves by 3\.0 m"):
        estimate(moving)
    on_bottom = _with_depths(steady, 0.0, np.where(t > 80, 0.0, 5.0))
    with pytest.raises(EstimationError, match=r"the bit is on bottom .* from t = 80\.\d s"):
        estimate(on_bottom)
    # off bottom at one depth: the same factor as without depth channels
    off = estimate(_with_depths(steady, 0.0, 5.0))
    assert off.mu_k == estimate(steady).mu_k


def test_the_soft_string_force_needs_the_records_mud_density():
    """A gravity record says nothing of the mud: the baseline's soft-string force refuses to
    assume one, and says how to go on."""
    rec = harness.simulate({"mu_s": 0.34, "mu_k": 0.187}, 30.0)
    with pytest.raises(EstimationError, match="has no mudDensity"):
        estimate(without(rec, "mudDensity"))
    est = estimate(without(rec, "mudDensity"), BaselineConfig(normal_force="record"))
    # 30 s of stick-slip: no number, but the factor was computed with the record's force
    assert est.mu_k is None and est.diagnostics["mu_k_unidentified"] > 0
