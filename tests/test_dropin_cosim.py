"""Co-simulation engines no one on this project wrote: the Open Simulation Platform's libcosim
(PyPI libcosimpy) and Ecos (PyPI ecospy), as a rig simulator built on them would use the FMUs.

- libcosim lists every variable of both FMI 2 FMUs (it ignores FMI 2 Enumerations, so the FMUs
  declare them as Integers) and takes an initial value for every parameter, which the
  instance then holds; normalForceModel and controlMode set to 1 there give the run the
  harness gives with their item names.
- plant -> observer (tau_m -> tau_m_meas, omega_td -> omega_td_meas, 0.01 s) in libcosim and in
  Ecos (FMI 2 and FMI 3) equals the harness's co-simulation (``estimate_online``) bit for bit.
- dist/fmi2/ and dist/fmi3/DrillStringWithObserver.ssp (SSP 1.0, validated against the SSP
  1.0 schema fmpy ships; dist/DrillStringWithObserver.ssp is the FMI 2 one) bind each
  version's own names at the FMUs' start values and carry the OSP step annotation: libcosim
  runs the FMI 2 one with ``from_ssp_file(path)`` alone, Ecos runs both with ``init()`` and
  with the set ``referenceCase`` named, each as the harness does, bit for bit.
"""

from __future__ import annotations

import math
import subprocess
import sys
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import dropin
from estimators.observer import HISTORY, ObserverConfig, estimate_online
from harness.fmu import FmuRunner

STOP = 60.0
STEP_NS = 10_000_000  # libcosim counts time in nanoseconds
SSP = dropin.ROOT / "dist" / "DrillStringWithObserver.ssp"
SSPS = {v: dropin.ROOT / "dist" / f"fmi{v}" / "DrillStringWithObserver.ssp" for v in (2, 3)}
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


def _libcosim():
    try:
        from libcosimpy import CosimExecution, CosimLogging, CosimObserver, CosimSlave
    except ImportError:
        dropin.missing_tool("libcosimpy")
    CosimLogging.log_output_level(CosimLogging.CosimLogLevel.ERROR)
    return CosimExecution.CosimExecution, CosimSlave.CosimLocalSlave, CosimObserver.CosimObserver


def _ecos():
    try:
        from ecospy import EcosSimulation, EcosSimulationStructure
    except (ImportError, OSError) as exc:  # OSError: libtbb12 missing
        dropin.missing_tool(f"ecospy and Debian's libtbb12 ({exc})")
    return EcosSimulation, EcosSimulationStructure


@pytest.fixture(scope="module")
def harness_run() -> np.ndarray:
    """The observer's outputs at every point of the harness's co-simulation, FMU defaults."""
    res = estimate_online({}, STOP, config=ObserverConfig(startup=None)).result
    out = np.column_stack([res.outputs["observer"][k] for k in HISTORY])
    assert out.shape == (round(STOP / 0.01) + 1, len(HISTORY))
    return out


def _scalar_variables(model: str) -> list[ET.Element]:
    root = ET.fromstring(zipfile.ZipFile(dropin.fmu_path(model)).read("modelDescription.xml"))
    return list(root.iter("ScalarVariable"))


def _vr(ex, slave: int, name: str) -> int:
    return next(v.reference for v in ex.slave_variables(slave) if v.name.decode() == name)


@pytest.mark.parametrize("model", dropin.MODELS)
def test_libcosim_lists_and_sets_every_parameter(model):
    Execution, LocalSlave, Observer = _libcosim()
    ex = Execution.from_step_size(step_size=STEP_NS)
    s = ex.add_local_slave(LocalSlave(fmu_path=str(dropin.fmu_path(model)),
                                      instance_name="fmu"))
    listed = {v.name.decode(): v for v in ex.slave_variables(s)}
    xml = _scalar_variables(model)
    assert set(listed) == {sv.get("name") for sv in xml}
    # every parameter gets an initial value of its type: its start value, the enumerated
    # Integers their other item (a value libcosim's instance must refuse, e.g. off the
    # observer's 0.01 s schedule, aborts libcosim itself: the values are legal ones)
    setters = {"Real": ex.real_initial_value, "Integer": ex.integer_initial_value,
               "Boolean": ex.boolean_initial_value, "String": ex.string_initial_value}
    wanted: dict[str, object] = {}
    for sv in xml:
        if sv.get("causality") != "parameter":
            continue
        elem = sv[0]
        start = elem.get("start")
        if elem.tag == "Real":
            value: object = float(start)
        elif elem.tag == "Integer":
            value = int(start)
            if sv.get("name") in ("normalForceModel", "controlMode"):
                value = int(elem.get("max"))  # the other item
        elif elem.tag == "Boolean":
            value = start == "true"
        else:
            value = start or ""
        assert setters[elem.tag](s, listed[sv.get("name")].reference, value), sv.get("name")
        wanted[sv.get("name")] = value
    observer = Observer.create_last_value()
    ex.add_observer(observer)
    assert ex.step(1), ex.status()
    for tag, getter in (("Real", observer.last_real_values),
                        ("Integer", observer.last_integer_values)):
        names = [sv.get("name") for sv in xml if sv.get("causality") == "parameter"
                 and sv[0].tag == tag]
        got = getter(s, [listed[n].reference for n in names])
        assert list(got) == [wanted[n] for n in names]
    assert {"normalForceModel", "controlMode"} <= set(wanted) or model == "FrictionObserver"


def test_libcosim_enumerated_integers_act_like_the_harness_items():
    """controlMode = 1 and normalForceModel = 1 set in libcosim give the harness's run with
    controlMode = "torqueInput", normalForceModel = "softString" (tau_m_in = 9 kN.m)."""
    Execution, LocalSlave, Observer = _libcosim()
    ex = Execution.from_step_size(step_size=STEP_NS)
    s = ex.add_local_slave(LocalSlave(fmu_path=str(dropin.fmu_path("DrillString")),
                                      instance_name="plant"))
    assert ex.integer_initial_value(s, _vr(ex, s, "controlMode"), 1)
    assert ex.integer_initial_value(s, _vr(ex, s, "normalForceModel"), 1)
    assert ex.real_initial_value(s, _vr(ex, s, "tau_m_in"), 9000.0)
    observer = Observer.create_last_value()
    ex.add_observer(observer)
    refs = [_vr(ex, s, n) for n in ("omega_td", "tau_m", "omega_bit")]
    rows = []
    for _ in range(500):
        assert ex.step(1)
        rows.append(observer.last_real_values(s, refs))
    runner = FmuRunner(dropin.fmu_path("DrillString"))
    try:
        ref = runner.run({"controlMode": "torqueInput", "normalForceModel": "softString",
                          "tau_m_in": 9000.0}, 5.0, 0.01, outputs=["omega_td", "tau_m",
                                                                    "omega_bit"])
    finally:
        runner.close()
    expected = np.column_stack([ref["omega_td"], ref["tau_m"], ref["omega_bit"]])[1:]
    np.testing.assert_array_equal(np.array(rows), expected)
    assert np.all(expected[:, 1] == 9000.0)  # torque input, not the PI


def _libcosim_chain(ex, plant: int, obs: int) -> np.ndarray:
    """Step a libcosim execution STOP seconds, the observer's HISTORY after every step."""
    _, _, Observer = _libcosim()
    observer = Observer.create_last_value()
    ex.add_observer(observer)
    refs = [_vr(ex, obs, k) for k in HISTORY]
    rows = []
    for _ in range(round(STOP / 0.01)):
        assert ex.step(1), ex.status()
        rows.append(observer.last_real_values(obs, refs))
    return np.array(rows)


def test_libcosim_plant_to_observer_equals_the_harness(harness_run):
    Execution, LocalSlave, _ = _libcosim()
    ex = Execution.from_step_size(step_size=STEP_NS)
    p = ex.add_local_slave(LocalSlave(fmu_path=str(dropin.fmu_path("DrillString")),
                                      instance_name="plant"))
    o = ex.add_local_slave(LocalSlave(fmu_path=str(dropin.fmu_path("FrictionObserver")),
                                      instance_name="observer"))
    for out, inp in (("tau_m", "tau_m_meas"), ("omega_td", "omega_td_meas")):
        # (returns libcosim's status code, 0 = success)
        assert ex.connect_real_variables(p, _vr(ex, p, out), o, _vr(ex, o, inp)) == 0
    got = _libcosim_chain(ex, p, o)
    # libcosim's values after step k are those at t_(k+1)
    np.testing.assert_array_equal(got, harness_run[1:])
    mu_k = got[:, HISTORY.index("mu_k_hat")]
    assert mu_k[-1] != mu_k[0]  # the adaptation ran


def _ecos_chain(sim) -> np.ndarray:
    rows = [[sim.get_real(f"observer::{k}") for k in HISTORY]]
    for _ in range(round(STOP / 0.01)):
        sim.step()
        rows.append([sim.get_real(f"observer::{k}") for k in HISTORY])
    assert math.isclose(sim.get_time(), STOP, abs_tol=1e-9)
    return np.array(rows)


@pytest.mark.parametrize("version", [2, 3])
def test_ecos_plant_to_observer_equals_the_harness(version, harness_run):
    Simulation, Structure = _ecos()
    structure = Structure()
    structure.add_model("plant", dropin.fmu_of("DrillString", version))
    structure.add_model("observer", dropin.fmu_of("FrictionObserver", version))
    structure.make_real_connection("plant::tau_m", "observer::tau_m_meas")
    structure.make_real_connection("plant::omega_td", "observer::omega_td_meas")
    sim = Simulation(structure=structure, step_size=0.01)
    try:
        sim.init()
        got = _ecos_chain(sim)
    finally:
        sim.terminate()
        sim.free()
    np.testing.assert_array_equal(got, harness_run)


def _ssd(version: int) -> ET.Element:
    with zipfile.ZipFile(SSPS[version]) as z:
        assert {"SystemStructure.ssd", "resources/DrillString.fmu",
                "resources/FrictionObserver.fmu"} <= set(z.namelist())
        return ET.fromstring(z.read("SystemStructure.ssd"))


def _ssd_schema():
    """The SSP 1.0 schema as fmpy ships it (PyPI fmpy: fmpy/ssp/schema)."""
    import fmpy
    from lxml import etree

    return etree.XMLSchema(file=str(Path(fmpy.__file__).parent / "ssp" / "schema" /
                                    "SystemStructureDescription.xsd"))


@pytest.mark.parametrize("version", [2, 3])
def test_ssd_validates_against_the_ssp_1_0_schema(version):
    from lxml import etree

    schema = _ssd_schema()
    with zipfile.ZipFile(SSPS[version]) as z:
        text = z.read("SystemStructure.ssd")
    assert schema.validate(etree.fromstring(text)), schema.error_log
    # the check can fail: the step annotation outside its ssd:Annotations
    broken = text.replace(b"<ssd:Annotations>", b"").replace(b"</ssd:Annotations>", b"")
    assert not schema.validate(etree.fromstring(broken))


def test_ssp_archives_are_the_fmus_of_their_version():
    assert SSPS[2].read_bytes() == SSP.read_bytes()  # dist/*.ssp: the FMI 2 one
    for version, ssp in SSPS.items():
        with zipfile.ZipFile(ssp) as z:
            for model in dropin.MODELS:
                packed = z.read(f"resources/{model}.fmu")
                assert packed == dropin.fmu_of(model, version).read_bytes(), (version, model)


@pytest.mark.parametrize("version", [2, 3])
def test_ssp_holds_the_connections_the_step_and_the_reference_case(version, tmp_path):
    root = _ssd(version)
    assert root.get("version") == "1.0"
    assert [c.get("name") for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component",
                                                 NS)] == ["plant", "observer"]
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
              c.get("endConnector")) for c in root.iterfind(".//ssd:Connection", NS)}
    assert conns == {("plant", "tau_m", "observer", "tau_m_meas"),
                     ("plant", "omega_td", "observer", "omega_td_meas")}
    # libcosim's step: the OSP annotation under the default experiment
    steps = root.findall("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation"
                         "[@type='com.opensimulationplatform']/osp:Algorithm/"
                         "osp:FixedStepAlgorithm", NS)
    assert [float(s.get("baseStepSize")) for s in steps] == [0.01]
    assert float(root.find("ssd:DefaultExperiment", NS).get("stopTime")) == 600.0
    plant = _parameter_set(root, "plant")
    # the reference case, independently of the generator: Table II's case 1 at 2500 m, 14 rpm
    assert float(plant["mu_s"]) == 0.34 and float(plant["mu_k"]) == 0.187
    assert float(plant["bitDepth"]) == 2500.0
    assert math.isclose(float(plant["omega_c"]), 14.0 * math.pi / 30.0, rel_tol=1e-15)


def _parameter_set(root: ET.Element, component: str) -> dict[str, str]:
    comp = root.find(f".//ssd:Component[@name='{component}']", NS)
    sets = comp.findall(".//ssv:ParameterSet", NS)
    assert [s.get("name") for s in sets] == ["referenceCase"]
    return {p.get("name"): p[0].get("value") for p in sets[0].iterfind(".//ssv:Parameter", NS)}


@pytest.mark.parametrize("version", [2, 3])
def test_ssp_binds_each_versions_own_names_at_the_fmus_start_values(version):
    """Every parameter of the FMU the SSP packs is in the set under that FMU's name, at its
    start value (so an engine that applies no set runs the same case); FMI 3 leaves out what
    SSP 1.0 and Ecos cannot bind: arrays (probe.fraction) and Enumerations."""
    from fmpy import read_model_description

    root = _ssd(version)
    for component, model in (("plant", "DrillString"), ("observer", "FrictionObserver")):
        md = read_model_description(str(dropin.fmu_of(model, version)))
        params = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
        left_out = {n for n, v in params.items()
                    if v.type == "Enumeration" or getattr(v, "dimensions", None)}
        bound = _parameter_set(root, component)
        assert set(bound) == set(params) - left_out, component
        for name, value in bound.items():
            start = params[name].start
            if params[name].type == "Boolean":
                assert value == ("true" if start in ("true", "1", True) else "false"), name
            elif params[name].type == "String":
                assert value == (start or ""), name
            else:
                assert float(value) == float(start), name
        if version == 3 and component == "plant":
            assert left_out == {"probe.fraction", "normalForceModel", "controlMode"}
            assert "probe[1].fraction" not in bound
        if version == 2 and component == "plant":
            assert left_out == set()
            assert {"probe[1].fraction", "normalForceModel", "controlMode"} <= set(bound)


def test_libcosim_runs_the_ssp_with_no_step_argument_like_the_harness(harness_run):
    """``from_ssp_file(path)`` alone: the step comes from the SSD's OSP annotation, the
    parameters from its (first) set."""
    Execution, _, _ = _libcosim()
    ex = Execution.from_ssp_file(str(SSP))
    got = _libcosim_chain(ex, ex.slave_index_from_instance_name("plant"),
                          ex.slave_index_from_instance_name("observer"))
    assert ex.status().current_time == round(STOP / 0.01) * STEP_NS
    np.testing.assert_array_equal(got, harness_run[1:])


@pytest.mark.parametrize("parameter_set", [None, "referenceCase"])
@pytest.mark.parametrize("version", [2, 3])
def test_ecos_runs_the_ssp_with_the_ssds_values_like_the_harness(version, parameter_set,
                                                                 harness_run):
    """Ecos's plain ``init()`` (no set named) and ``init(parameter_set="referenceCase")``:
    every Real parameter the SSD binds reads back at the SSD's value, and the run equals the
    harness's, FMI 2 and FMI 3."""
    Simulation, _ = _ecos()
    root = _ssd(version)
    sim = Simulation(ssp_path=str(SSPS[version]), step_size=0.01)
    try:
        if parameter_set is None:
            sim.init()
        else:
            sim.init(parameter_set=parameter_set)
        for component, model in (("plant", "DrillString"), ("observer", "FrictionObserver")):
            reals = {v.get("name") for v in _real_parameters(model, version)}
            for name, value in _parameter_set(root, component).items():
                if name in reals:
                    assert sim.get_real(f"{component}::{name}") == float(value), name
        assert sim.get_real("plant::mu_s") == 0.34
        got = _ecos_chain(sim)
    finally:
        sim.terminate()
        sim.free()
    np.testing.assert_array_equal(got, harness_run)


def _real_parameters(model: str, version: int) -> list[ET.Element]:
    root = ET.fromstring(zipfile.ZipFile(dropin.fmu_of(model, version))
                         .read("modelDescription.xml"))
    if version == 2:
        return [sv for sv in root.iter("ScalarVariable")
                if sv.get("causality") == "parameter" and sv[0].tag == "Real"]
    return [v for v in root.find("ModelVariables") if v.tag == "Float64"
            and v.get("causality") == "parameter" and v.find("Dimension") is None]


#: the plant's inputs an engine drives: the bit on bottom, and the speed-input mode (its
#: controlMode item value 5, set as the FMI 2 Integer)
INPUT_CASES = {"tau_bit": {"tau_bit": 3000.0},
               "speedInput": {"controlMode": "speedInput", "omega_td_in": 6.0}}
SPEED_INPUT = 5
PLANT_OUTPUTS = ("omega_td", "tau_m", "omega_bit")


def _plant_reference(start: dict) -> np.ndarray:
    runner = FmuRunner(dropin.fmu_path("DrillString"), instance_name="reference")
    try:
        out = runner.run(start, 5.0, 0.01, outputs=list(PLANT_OUTPUTS))
    finally:
        runner.close()
    return np.column_stack([out[k] for k in PLANT_OUTPUTS])


@pytest.mark.parametrize("case", INPUT_CASES)
def test_libcosim_drives_the_bit_torque_and_the_speed_input(case):
    start = INPUT_CASES[case]
    Execution, LocalSlave, Observer = _libcosim()
    ex = Execution.from_step_size(step_size=STEP_NS)
    s = ex.add_local_slave(LocalSlave(fmu_path=str(dropin.fmu_path("DrillString")),
                                      instance_name="plant"))
    for name, value in start.items():
        if name == "controlMode":
            assert ex.integer_initial_value(s, _vr(ex, s, name), SPEED_INPUT)
        else:
            assert ex.real_initial_value(s, _vr(ex, s, name), value)
    observer = Observer.create_last_value()
    ex.add_observer(observer)
    refs = [_vr(ex, s, k) for k in PLANT_OUTPUTS]
    rows = []
    for _ in range(500):
        assert ex.step(1)
        rows.append(observer.last_real_values(s, refs))
    np.testing.assert_array_equal(np.array(rows), _plant_reference(start)[1:])


@pytest.mark.parametrize("case", INPUT_CASES)
@pytest.mark.parametrize("version", [2, 3])
def test_ecos_drives_the_bit_torque_and_the_speed_input(version, case):
    """tau_bit in both versions; speedInput through FMI 2's Integer controlMode: Ecos skips
    FMI 3 Enumerations, so with the FMI 3 FMU controlMode is not there to set."""
    start = INPUT_CASES[case]
    Simulation, Structure = _ecos()
    structure = Structure()
    structure.add_model("plant", dropin.fmu_of("DrillString", version))
    sim = Simulation(structure=structure, step_size=0.01)
    try:
        if "controlMode" in start and version == 3:
            with pytest.raises(Exception, match="controlMode"):
                sim.set_integer("plant::controlMode", SPEED_INPUT)
            return
        for name, value in start.items():
            if name == "controlMode":
                sim.set_integer("plant::controlMode", SPEED_INPUT)
            else:
                sim.set_real(f"plant::{name}", value)
        sim.init()
        rows = [[sim.get_real(f"plant::{k}") for k in PLANT_OUTPUTS]]
        for _ in range(500):
            sim.step()
            rows.append([sim.get_real(f"plant::{k}") for k in PLANT_OUTPUTS])
    finally:
        sim.terminate()
        sim.free()
    np.testing.assert_array_equal(np.array(rows), _plant_reference(start))


@pytest.mark.parametrize("version", [2, 3])
def test_ssp_connects_the_plants_inputs_in_both_versions(version):
    """The bit torque and the speed-input trace are connectors of the plant in both SSPs, so
    an SSP tool can wire a bit-rock model and a speed trace to them."""
    root = _ssd(version)
    plant = root.find(".//ssd:Component[@name='plant']", NS)
    inputs = {c.get("name") for c in plant.iterfind("ssd:Connectors/ssd:Connector", NS)
              if c.get("kind") == "input"}
    assert inputs == {"omega_sp", "tau_m_in", "omega_td_in", "tau_bit"}
    observer = root.find(".//ssd:Component[@name='observer']", NS)
    outputs = {c.get("name"): c[0] for c in observer.iterfind("ssd:Connectors/ssd:Connector",
                                                             NS)}
    tag = "Integer" if version == 2 else "Enumeration"
    assert outputs["estimateStatus"].tag == f"{{{NS['ssc']}}}{tag}"


def test_libcosim_cannot_load_an_fmi3_fmu():
    """The README's libcosim row: libcosimpy 0.0.6 crashes on an FMI 3 FMU (so the FMI 3 SSP
    is for other engines). Run apart, since it takes the process down; when a libcosimpy
    loads it, this fails and the row is to be updated."""
    _libcosim()
    fmu = str(dropin.fmi3_path("DrillString"))
    code = ("from libcosimpy import CosimExecution, CosimSlave\n"
            "ex = CosimExecution.CosimExecution.from_step_size(step_size=10_000_000)\n"
            f"slave = CosimSlave.CosimLocalSlave(fmu_path={fmu!r}, instance_name='p')\n"
            "print('loaded', ex.add_local_slave(slave), ex.step(1))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode != 0 and "loaded" not in proc.stdout, (proc.returncode, proc.stdout)


def test_ecos_refuses_an_ssv_enumeration(tmp_path):
    """Why the FMI 3 SSD binds no Enumeration: the same SSP with controlMode = pi as an
    ssv:Enumeration value does not load in Ecos."""
    Simulation, _ = _ecos()
    src = SSPS[3]
    broken = tmp_path / "enumeration.ssp"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(broken, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "SystemStructure.ssd":
                marker = b'<ssv:Parameter name="mu_s">'
                assert data.count(marker) == 1
                data = data.replace(marker, b'<ssv:Parameter name="controlMode">'
                                    b'<ssv:Enumeration value="pi" /></ssv:Parameter>' + marker)
            zout.writestr(info, data)
    from lxml import etree

    ssd = etree.fromstring(zipfile.ZipFile(broken).read("SystemStructure.ssd"))
    assert _ssd_schema().validate(ssd)  # valid SSP 1.0 ...
    with pytest.raises(Exception, match="ssv:Parameter"):  # ... that Ecos does not read
        Simulation(ssp_path=str(broken), step_size=0.01)


@pytest.mark.parametrize("version", [2, 3])
def test_ecos_sees_the_enumerations_only_as_fmi2_integers(version):
    """The README's Ecos row: FMI 2 Integers readable, FMI 3 Enumerations not there."""
    Simulation, Structure = _ecos()
    structure = Structure()
    structure.add_model("plant", dropin.fmu_of("DrillString", version))
    structure.add_model("observer", dropin.fmu_of("FrictionObserver", version))
    sim = Simulation(structure=structure, step_size=0.01)
    names = ("plant::controlMode", "plant::normalForceModel", "observer::startup",
             "observer::estimateStatus")
    try:
        sim.init()
        for name in names:
            if version == 2:
                assert sim.get_integer(name) == 0, name  # pi, gravity, waiting, ok
            else:
                with pytest.raises(Exception, match=name.split("::")[1]):
                    sim.get_integer(name)
    finally:
        sim.terminate()
        sim.free()
