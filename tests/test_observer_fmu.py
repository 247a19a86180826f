"""FrictionObserver.fmu as an FMU: validation, variables shared with the plant, bad parameters
(fmi2Error with a message naming the variable and the limit), reset and FMU state."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_start_refused
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from harness.fmu import FmuError, FmuRunner, default_fmu

ROOT = Path(__file__).resolve().parent.parent
SHARED = ["bitDepth", "pipe.od", "pipe.id", "pipe.G", "pipe.rho", "bha.length", "bha.od",
          "bha.id", "bha.G", "bha.rho", "nMidSections", "omega_c", "k_t", "normalForceModel",
          "mudDensity", "surveyFile", "nCells", "J_TD"] + [
    f"midSection[{i}].{f}" for i in range(1, 7) for f in ("length", "od", "id", "G", "rho")]
OUTPUTS = ["mu_s_hat", "mu_k_hat", "omega_bit_hat", "tau_surface_hat", "omega_td_hat", "e"]


@pytest.fixture(scope="module")
def obs() -> FmuRunner:
    r = FmuRunner(default_fmu("FrictionObserver"), instance_name="observer-test")
    yield r
    r.close()


def test_fmpy_validation_passes():
    assert validate_fmu(str(default_fmu("FrictionObserver"))) == []


def test_fmu_contents_and_default_experiment():
    path = default_fmu("FrictionObserver")
    names = set(zipfile.ZipFile(path).namelist())
    assert {"modelDescription.xml", "binaries/linux64/FrictionObserver.so", "resources/WellB.csv",
            "sources/observer.c", "sources/friction_observer_model.c",
            "sources/FrictionObserver_vars.h"} <= names
    res = simulate_fmu(str(path), stop_time=2.0, output=OUTPUTS,
                       start_values={"tau_m_meas": 5000.0})
    for name in OUTPUTS:
        assert np.all(np.isfinite(res[name])), name


def test_xml_start_values_are_what_the_binary_holds(obs):
    """The C table is generated from the XML; every parameter and input reads back its start
    (in Initialization Mode: a get before it is an error)."""
    obs.fmu.reset()
    obs.fmu.setupExperiment(startTime=0.0)
    obs.fmu.enterInitializationMode()
    for v in obs.md.modelVariables:
        if v.causality not in ("parameter", "input"):
            continue
        vr = [v.valueReference]
        if v.type == "Real":
            assert obs.fmu.getReal(vr)[0] == float(v.start), v.name
        elif v.type in ("Integer", "Enumeration"):
            assert obs.fmu.getInteger(vr)[0] == int(v.start), v.name
        elif v.type == "String":
            assert obs.fmu.getString(vr)[0].decode() == (v.start or ""), v.name


def test_two_instances_do_not_disturb_each_other(obs):
    def drive(t):
        return {"tau_m_meas": 12000.0 + 3000.0 * math.sin(t), "omega_td_meas": 6.28}

    ref = obs.run({}, stop_time=1.0, inputs=drive, outputs=OUTPUTS)
    other = FmuRunner(default_fmu("FrictionObserver"), instance_name="observer-2")
    try:
        other.start({"mu_s_0": 0.5, "mu_k_0": 0.1})
        obs.start({})
        rows = []
        for k in range(100):
            other.set_values({"tau_m_meas": 1.0, "omega_td_meas": 0.0})
            other.do_step(0.01)
            obs.set_values(drive(k * 0.01))
            obs.do_step(0.01)
            rows.append(obs.get_real(OUTPUTS))
        for j, name in enumerate(OUTPUTS):
            assert np.array_equal(np.array(rows)[:, j], ref[name][1:]), name
    finally:
        other.close()


def test_variables_the_issue_asks_for(obs):
    v = obs.variables
    assert v["tau_m_meas"].causality == "input" and v["omega_td_meas"].causality == "input"
    for name in OUTPUTS:
        assert v[name].causality == "output", name
    for name in ["omega_c", "mu_s_0", "mu_k_0", "p_0", "P_0", "p_alpha", "p_beta", "P_1",
                 "l_s", "l_k"]:
        assert v[name].causality == "parameter", name
    assert "mu_s" not in v and "mu_k" not in v  # the unknowns are not parameters


def _scalar_variables(xml: Path) -> dict[str, ET.Element]:
    root = ET.parse(xml).getroot()
    return {sv.get("name"): sv for sv in root.find("ModelVariables")}


def test_shared_parameters_match_the_plant():
    plant = _scalar_variables(ROOT / "modelDescription" / "DrillString.xml")
    obs_vars = _scalar_variables(ROOT / "modelDescription" / "FrictionObserver.xml")
    for name in SHARED:
        a, b = plant[name], obs_vars[name]
        assert a.get("valueReference") == b.get("valueReference"), name
        assert a[0].tag == b[0].tag, name
        for key in ("unit", "declaredType", "start", "min", "max"):
            assert a[0].get(key) == b[0].get(key), (name, key)


def test_runs_and_outputs_are_finite(obs):
    out = obs.run({"mu_s_0": 0.3, "mu_k_0": 0.2}, stop_time=2.0, step=0.01, outputs=OUTPUTS,
                  inputs=lambda t: {"tau_m_meas": 12000.0, "omega_td_meas": 6.28})
    for name in OUTPUTS:
        assert np.all(np.isfinite(out[name])), name
    assert out.calculated["coulombScale"] > 0 and out.calculated["nNodes"] > 1000
    assert out["omega_td_hat"][-1] > 0.5  # the torque spins the observer's top drive up


BAD = [
    ({"p_0": -1.0}, "p_0", "minimum"),
    ({"l_s": math.nan}, "l_s", "not finite"),
    ({"delta_s": 0.0}, "delta_s", "> 0"),
    ({"costTimeConstant": 0.0}, "costTimeConstant", "> 0"),
    ({"mu_s_0": 0.2, "mu_k_0": 0.3}, "mu_k_0", "mu_s_0"),
    ({"muMin": 0.5, "muMax": 0.4, "mu_s_0": 0.45, "mu_k_0": 0.45}, "muMin", "muMax"),
    ({"mu_s_0": 3.0}, "mu_s_0", "muMax"),
    ({"p_0": 700.0}, "p_0", "explicit-coupling limit"),
    ({"omega_c": 0.0}, "omega_c", "> 0"),
    ({"J_TD": 0.0}, "J_TD", "> 0"),
    ({"bitDepth": 200.0}, "bitDepth", "bha.length"),
    ({"pipe.id": 0.2}, "pipe.id", "pipe.od"),
    ({"nCells": 3}, "nCells", "minimum 16"),
    ({"twinCellFraction": 0.0}, "twinCellFraction", "(0, 1]"),
    ({"twinCellFraction": 1.5}, "twinCellFraction", "maximum"),
    ({"bitDepth": 3500.0}, "surveyFile", "reach the bit"),
    ({"surveyFile": "/nonexistent/survey.csv"}, "surveyFile", "cannot open"),
]


@pytest.mark.parametrize("start,variable,limit", BAD, ids=[f"{c[1]}-{c[2]}" for c in BAD])
def test_bad_parameter_is_rejected_with_a_message(obs, start, variable, limit):
    assert_start_refused(obs, start, variable, limit)


def test_bad_inputs_are_rejected(obs):
    obs.start({})
    with pytest.raises(FmuError, match="tau_m_meas.*not finite"):
        obs.set_values({"tau_m_meas": math.nan})
    with pytest.raises(FmuError, match="omega_td_meas.*maximum"):
        obs.set_values({"omega_td_meas": 1e6})
    obs.set_values({"tau_m_meas": 1000.0, "omega_td_meas": 1.0})
    obs.do_step(0.01)
    assert all(math.isfinite(x) for x in obs.get_real(OUTPUTS))


@pytest.mark.parametrize("twin_fraction", [1.0, 0.4])
def test_reset_and_fmu_state_roundtrip(obs, twin_fraction):
    """Also with the twins on a coarser grid (three of them, their own solver step)."""
    def drive(t):
        return {"tau_m_meas": 12000.0 + 3000.0 * math.sin(t), "omega_td_meas": 6.28}

    sv = {"adaptStart": 0.5, "costTimeConstant": 1.0, "twinCellFraction": twin_fraction}
    a = obs.run(sv, stop_time=3.0, inputs=drive, outputs=OUTPUTS)
    b = obs.run(sv, stop_time=3.0, inputs=drive, outputs=OUTPUTS)
    for name in OUTPUTS:  # reset restores the start: two runs are identical
        assert np.array_equal(a[name], b[name]), name
    assert a["mu_s_hat"][-1] != a["mu_s_hat"][0]  # law (12) acted: the twins ran
    obs.start(sv)
    fmu = obs.fmu
    for k in range(150):
        obs.set_values(drive(k * 0.01))
        obs.do_step(0.01)
    state = fmu.serializeFMUstate(fmu.getFMUstate())
    later = []
    for k in range(150, 300):
        obs.set_values(drive(k * 0.01))
        obs.do_step(0.01)
        later.append(obs.get_real(OUTPUTS))
    fmu.setFMUstate(fmu.deSerializeFMUstate(state))
    obs.time = 1.5
    again = []
    for k in range(150, 300):
        obs.set_values(drive(k * 0.01))
        obs.do_step(0.01)
        again.append(obs.get_real(OUTPUTS))
    assert np.array_equal(np.array(later), np.array(again))
    for j, name in enumerate(OUTPUTS):  # and the stepped run is the run() of the same inputs
        assert np.array_equal(np.array(later)[:, j], a[name][151:301]), name
