"""Property tests (hypothesis) over the legal parameter space of both FMUs.

DrillString, over the physical space (friction factors with mu_k <= mu_s, Stribeck speed,
damping, depth, set-point or torque input, each control mode, both normal-force models, grid,
top-drive gains and the mitigation filters):
every output finite at every point, stuck_fraction in [0, 1], min_omega (the minimum over the
string) never above the bit speed, and the energy bounded by passivity: the mechanical energy
of string and top drive never exceeds the work the motor has done on them (the string only
dissipates: friction and damping), integrated at the 0.01 s communication step; the 1%
margin is that integration's error (measured below 0.05% on a lossless spin-up).

Both FMUs, generically from their XML (so parameters added on main are covered): every Real
parameter scaled by a factor in [0.8, 1.25] within its XML limits. A combination the FMU
rejects must be rejected with a message at initialisation (never at a step); an accepted one
must give finite outputs.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from functools import lru_cache
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dropin
from harness.fmu import FmuError, FmuRunner, RunOutput

STOP = 20.0
SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def plant() -> FmuRunner:
    r = FmuRunner(dropin.fmu_path("DrillString"), instance_name="properties-plant")
    yield r
    r.close()


@pytest.fixture(scope="module")
def observer() -> FmuRunner:
    r = FmuRunner(dropin.fmu_path("FrictionObserver"), instance_name="properties-observer")
    yield r
    r.close()


@st.composite
def physical_parameters(draw: st.DrawFn) -> dict[str, Any]:
    """A point of DrillString's legal parameter space."""
    mu_s = draw(st.floats(0.02, 0.7))
    p: dict[str, Any] = {
        "mu_s": mu_s,
        "mu_k": mu_s * draw(st.floats(0.1, 1.0)),
        "omega_c": draw(st.floats(0.2, 4.0)),
        "k_t": draw(st.floats(0.0, 1.0)),
        "bitDepth": draw(st.floats(1000.0, 3000.0)),
        "normalForceModel": draw(st.sampled_from([0, 1])),
        "nCells": draw(st.integers(200, 2000)),
        "J_TD": 2900.0 * draw(st.floats(1.0, 3.0)),
        "kp": 38000.0 * draw(st.floats(0.25, 2.0)),
        "ki": 100000.0 * draw(st.floats(0.25, 2.0)),
        "setpointTimeConstant": draw(st.floats(0.0, 5.0)),
    }
    mode = draw(st.sampled_from(["pi", "pi", "pi", "torqueInput", "softTorque", "zTorque",
                                 "switching"]))
    if mode == "torqueInput":
        p["controlMode"] = 1
        p["tau_m_in"] = draw(st.floats(0.0, 40000.0))
    else:
        p["omega_sp"] = draw(st.floats(0.5, 20.0))
    if mode in ("softTorque", "zTorque", "switching"):
        p["controlMode"] = mode
        # the feedback doubles the top drive's stiffness: a grid fine enough for J_TD >= 2900
        p["nCells"] = max(p["nCells"], 600)
        p["zTorqueCutoff"] = draw(st.floats(0.05, 1.0))
        p["softTorqueDamping"] = draw(st.floats(0.3, 2.0))
    return p


def _power(res: RunOutput) -> np.ndarray:
    """|tau_m*omega_td|, the motor's power at the output steps [W]."""
    return np.abs(res["tau_m"] * res["omega_td"])


def _motor_work(res: RunOutput) -> np.ndarray:
    """Cumulative work of the motor on string and top drive, trapezoid of |tau_m*omega_td|."""
    power = _power(res)
    steps = 0.5 * (power[1:] + power[:-1]) * np.diff(res.time)
    return np.concatenate([[0.0], np.cumsum(steps)])


@SETTINGS
@given(params=physical_parameters())
def test_drillstring_outputs_finite_energy_bounded_stuck_fraction_in_unit_interval(plant, params):
    res = plant.run(params, stop_time=STOP, step=0.01)
    for name, values in res.values.items():
        assert np.all(np.isfinite(values)), (name, params)
    sf = res["stuck_fraction"]
    assert sf.min() >= 0.0 and sf.max() <= 1.0, params
    assert np.all(res["min_omega"] <= res["omega_bit"]), params
    energy, work = res["energy"], _motor_work(res)
    assert energy.min() >= 0.0, params
    # passivity, up to the trapezoid's own error: within a step in which the power is
    # monotone the true work lies between the rectangle rules, at most h*|dP|/2 from the
    # trapezoid (a set-point step makes tau_m jump after t = 0, its output there being 0:
    # 21.8 J of trapezoid against 22.8 J of energy at 0.01 s, 22.79 J of work at 0.001 s)
    slack = np.concatenate([[0.0], np.cumsum(0.5 * np.abs(np.diff(_power(res))) *
                                             np.diff(res.time))])
    assert np.all(energy <= 1.01 * work + slack + 1e-9), (float(np.max(energy - work)), params)


@lru_cache(maxsize=None)
def _real_parameters(model: str) -> tuple[tuple[str, float, float, float], ...]:
    """(name, start, min, max) of every Real parameter with a non-zero start, from the XML."""
    root = ET.fromstring(zipfile.ZipFile(dropin.fmu_path(model)).read("modelDescription.xml"))
    out = []
    for sv in root.iter("ScalarVariable"):
        real = sv.find("Real")
        if sv.get("causality") != "parameter" or real is None or real.get("start") is None:
            continue
        start = float(real.get("start"))
        if start == 0.0:
            continue
        out.append((sv.get("name"), start, float(real.get("min", "-inf")),
                    float(real.get("max", "inf"))))
    return tuple(out)


def _scaled(model: str) -> st.SearchStrategy[dict[str, float]]:
    """Every Real parameter of ``model`` scaled by [0.8, 1.25], kept within its XML limits."""
    return st.fixed_dictionaries({
        name: st.floats(0.8, 1.25).map(lambda f, s=start, lo=lo, hi=hi: min(max(s * f, lo), hi))
        for name, start, lo, hi in _real_parameters(model)})


@lru_cache(maxsize=1)
def _record() -> RunOutput:
    return dropin.plant_record(stop_time=STOP)


def _run_or_rejected(runner: FmuRunner, params: dict[str, float], inputs=None) -> RunOutput | None:
    """The run, or None if the FMU rejected the parameters at initialisation with a message."""
    try:
        runner.start(params)
    except FmuError as exc:
        assert exc.call.startswith(("fmi2ExitInitializationMode", "fmi2SetReal")), exc
        assert exc.messages, exc
        return None
    return runner.run(params, stop_time=STOP, step=0.01, inputs=inputs)


def _check_finite(res: RunOutput | None) -> None:
    if res is None:
        return
    for name, values in res.values.items():
        assert np.all(np.isfinite(values)), name
    for name in ("stuck_fraction", "stuck_fraction_hat"):
        if name in res.values:
            assert res[name].min() >= 0.0 and res[name].max() <= 1.0


@SETTINGS
@given(data=st.data())
def test_every_real_parameter_near_its_default_keeps_drillstring_finite(plant, data):
    _check_finite(_run_or_rejected(plant, data.draw(_scaled("DrillString"))))


@SETTINGS
@given(data=st.data())
def test_every_real_parameter_near_its_default_keeps_the_observer_finite(observer, data):
    params = data.draw(_scaled("FrictionObserver"))
    _check_finite(_run_or_rejected(observer, params, dropin.observer_inputs(_record())))
