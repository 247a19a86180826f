"""FrictionObserver.fmu knows its calibrated range (FMI 2 and FMI 3): its estimates were
calibrated at communication steps of 0.01 s (the harness's 100 Hz) under a Jacobi master.

- fmpy's default ``simulate_fmu`` (which communicates every 0.64 s on the 600 s default
  experiment) gets one warning naming the step and the range, and ``estimateStatus`` =
  stepOutsideCalibratedRange from the first step on; at 0.01 s nothing is logged and the
  status stays ok.
- One step off 0.01 s in a run (coarser or finer) is said at that step, once, and kept; the
  status survives an FMU state round trip.
- A Gauss-Seidel master is detected only on noise-free inputs (test_observer_live.py); with
  30 dB noise the order is not judged.

The item values are read from the variable source's EstimateStatus type, not from the C code.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from fmpy import simulate_fmu

import dropin
import harness
from harness.fmu import FmuRunner

SOURCE = dropin.ROOT / "modelDescription" / "FrictionObserver.xml"
CALIBRATED = 0.01


def _items() -> dict[str, int]:
    st = ET.parse(SOURCE).getroot().find("TypeDefinitions/SimpleType[@name='EstimateStatus']")
    return {i.get("name"): int(i.get("value")) for i in st.iter("Item")}


STATUS = _items()


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_default_simulation_warns_with_the_step_and_the_range(version, capfd):
    res = simulate_fmu(str(dropin.fmu_of("FrictionObserver", version)))
    printed = capfd.readouterr().out
    step = res["time"][1] - res["time"][0]
    assert step == pytest.approx(0.64) and res["time"][-1] == pytest.approx(600.0)
    warnings = [line for line in printed.splitlines() if line.startswith("[WARNING]")]
    assert len(warnings) == 1, warnings  # said once, not at every step
    assert "communication step 0.64 s" in warnings[0]
    assert "calibrated range: communication steps of 0.01 s" in warnings[0]
    status = res["estimateStatus"]
    assert status[0] == STATUS["ok"]  # before the first step
    assert np.all(status[1:] == STATUS["stepOutsideCalibratedRange"])


@pytest.mark.parametrize("version", [2, 3])
def test_at_the_calibrated_step_it_stays_silent(version, capfd):
    """The default experiment at 0.01 s on zero inputs, and 120 s fed the plant's reference
    record (the start-up stage's scan and the order check at 80 s included)."""
    fmu = str(dropin.fmu_of("FrictionObserver", version))
    quiet = simulate_fmu(fmu, output_interval=CALIBRATED)
    rec = dropin.plant_record(stop_time=120.0)
    inputs = np.array(list(zip(rec.time, rec["tau_m"], rec["omega_td"])),
                      dtype=[("time", float), ("tau_m_meas", float), ("omega_td_meas", float)])
    fed = simulate_fmu(fmu, stop_time=120.0, output_interval=CALIBRATED, input=inputs,
                       output=["estimateStatus", "startup", "mu_k_hat"])
    assert "[WARNING]" not in capfd.readouterr().out
    assert len(quiet["time"]) == 60001
    assert np.all(quiet["estimateStatus"] == STATUS["ok"])
    assert np.all(fed["estimateStatus"] == STATUS["ok"])
    assert fed["startup"][-1] == 2  # refined: the stage ran
    assert fed["mu_k_hat"][-1] != fed["mu_k_hat"][0]


def _stepped(steps: list[float], runner: FmuRunner) -> tuple[np.ndarray, list[str]]:
    """estimateStatus after each of ``steps`` [s] (constant inputs) and the warnings."""
    runner.start({"tau_m_meas": 8000.0, "omega_td_meas": 5.0})
    mark = len(runner.log.messages)
    vr = [runner.vr("estimateStatus")]
    status = []
    for h in steps:
        runner.do_step(h)
        status.append(runner.fmu.getInteger(vr)[0])
    return np.array(status), runner.log.errors_since(mark)


@pytest.mark.parametrize("off", [0.02, 0.005])
def test_one_step_off_the_calibrated_step_is_said_once_and_kept(off):
    runner = FmuRunner(dropin.fmu_path("FrictionObserver"), instance_name="range")
    try:
        steps = [CALIBRATED] * 500 + [off] + [CALIBRATED] * 100
        status, warnings = _stepped(steps, runner)
    finally:
        runner.close()
    assert np.all(status[:500] == STATUS["ok"])
    assert np.all(status[500:] == STATUS["stepOutsideCalibratedRange"])
    assert len(warnings) == 1, warnings
    word = "coarser" if off > CALIBRATED else "finer"
    assert f"communication step {off:g} s at t = 5 s is {word} than the 0.01 s" in warnings[0]


def test_a_master_counting_k_times_h_for_an_hour_stays_in_range():
    """t_(k+1) - t_k of k*0.01 s rounds differently at every step; it is the calibrated
    step."""
    runner = FmuRunner(dropin.fmu_path("FrictionObserver"), instance_name="hour")
    try:
        runner.start({"startupStage": False})
        vr = [runner.vr("estimateStatus")]
        n = 360_000
        out = np.empty((n + 1, 1))
        runner.step_loop(out, CALIBRATED, [runner.vr("mu_k_hat")], [], None)
        assert runner.fmu.getInteger(vr)[0] == STATUS["ok"]
        assert runner.log.errors_since(0) == []
    finally:
        runner.close()


def test_the_status_survives_an_fmu_state_round_trip():
    runner = FmuRunner(dropin.fmu_path("FrictionObserver"), instance_name="state")
    try:
        status, _ = _stepped([CALIBRATED] * 10, runner)
        fmu, vr = runner.fmu, [runner.vr("estimateStatus")]
        clean = fmu.getFMUstate()
        fmu.doStep(currentCommunicationPoint=0.1, communicationStepSize=0.05)
        coarse = fmu.serializeFMUstate(fmu.getFMUstate())
        assert fmu.getInteger(vr)[0] == STATUS["stepOutsideCalibratedRange"]
        fmu.setFMUstate(clean)
        assert fmu.getInteger(vr)[0] == STATUS["ok"]
        fmu.doStep(currentCommunicationPoint=0.1, communicationStepSize=CALIBRATED)
        assert fmu.getInteger(vr)[0] == STATUS["ok"]  # the last end time came back too
        fmu.setFMUstate(fmu.deSerializeFMUstate(coarse))
        assert fmu.getInteger(vr)[0] == STATUS["stepOutsideCalibratedRange"]
    finally:
        runner.close()
    assert np.all(status == STATUS["ok"])


def test_with_noisy_inputs_the_order_is_not_judged():
    """A Gauss-Seidel loop (the plant's outputs at t_k + h for the step from t_k) on 30 dB
    inputs: the first sample carries noise, not the plant's rest, so the status stays ok."""
    n = 9000
    rec = harness.simulate({}, stop_time=(n + 1) * CALIBRATED)
    rng = np.random.default_rng(3)
    noisy = {ch: getattr(rec, ch) + rng.normal(0.0, harness.noise_sigma(getattr(rec, ch), 30.0),
                                               len(rec.time)) for ch in ("tau_m", "omega_td")}
    runner = FmuRunner(dropin.fmu_path("FrictionObserver"), instance_name="noisy")
    try:
        runner.start({})
        fmu = runner.fmu
        in_vrs = [runner.vr("tau_m_meas"), runner.vr("omega_td_meas")]
        for k in range(n):
            fmu.setReal(in_vrs, [noisy["tau_m"][k + 1], noisy["omega_td"][k + 1]])
            fmu.doStep(currentCommunicationPoint=k * CALIBRATED, communicationStepSize=CALIBRATED)
        snr = fmu.getReal([runner.vr("startupSnr")])[0]
        status = fmu.getInteger([runner.vr("estimateStatus")])[0]
    finally:
        runner.close()
    assert 25.0 < snr < 35.0  # the stage measured the noise at 80 s
    assert status == STATUS["ok"]
