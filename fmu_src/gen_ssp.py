"""Write DrillStringWithObserver.ssp: the plant and the observer as one SSP 1.0 system.

The archive holds ``SystemStructure.ssd`` and, in ``resources/``, the two FMUs of one FMI
version (2.0 or 3.0: one SSP each, since FMI 3 names some variables differently: the array
``probe.fraction`` where FMI 2 has the scalars ``probe[k].fraction``). Everything the SSD says
about a variable (name, causality, type, start value) is read from the modelDescription.xml
of the FMU it packs, so the bindings are that FMU's own names.

- Two components, ``plant`` (DrillString) and ``observer`` (FrictionObserver), each with a
  connector for every input and output, and the two connections a rig simulator makes
  (plant.tau_m -> observer.tau_m_meas, plant.omega_td -> observer.omega_td_meas).
- One parameter set ``referenceCase`` per component: every parameter at its start value (the
  reference case: Well B, bit at 2500 m, mu_s 0.34, mu_k 0.187, omega_c 14 rpm; the
  observer's gains and initial guesses at their defaults). The values are the FMU's own start
  values, so every engine runs this case without naming the set: libcosim applies a
  component's first set, Ecos applies a set only when ``init(parameter_set=...)`` names it and
  otherwise runs the FMUs' start values, which are the same numbers. FMI 3 only: the
  Enumerations (``controlMode``, ``normalForceModel``) and the arrays (``probe.fraction``) are
  not in the set (SSP 1.0 has no array value; Ecos refuses an ``ssv:Enumeration`` and skips
  FMI 3 Enumerations), so they run at their start values, the reference case's.
- The default experiment: 0-600 s (the observer's record length), with the Open Simulation
  Platform's step annotation (``osp:FixedStepAlgorithm baseStepSize`` = 0.01 s, the step the
  observer's estimates were calibrated for), which libcosim reads when no step is given.

Usage: python gen_ssp.py OUT.ssp PLANT.fmu OBSERVER.fmu
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
SYSTEM = "DrillStringWithObserver"
COMPONENTS = (("plant", "DrillString"), ("observer", "FrictionObserver"))
#: (source component, output) -> (target component, input)
CONNECTIONS = (("plant", "tau_m", "observer", "tau_m_meas"),
               ("plant", "omega_td", "observer", "omega_td_meas"))
STOP_TIME = 600.0
#: the master's step: the observer's calibrated communication step (100 Hz)
BASE_STEP = 0.01
OSP_ANNOTATION = "com.opensimulationplatform"
#: SSP 1.0 type of each FMI type element (FMI 2 Integers include the enumerated ones)
SSP_TYPE = {"Real": "Real", "Float64": "Real", "Float32": "Real", "Integer": "Integer",
            "Int32": "Integer", "Int16": "Integer", "Int8": "Integer", "UInt16": "Integer",
            "UInt8": "Integer", "Boolean": "Boolean", "String": "String",
            "Enumeration": "Enumeration"}


@dataclass(frozen=True)
class FmuVariable:
    """One variable of a packed FMU as the SSD names it.

    Attributes
    ----------
    name : str
        The FMU's own name (FMI 3: an array's name, ``probe.fraction``).
    causality : str
        ``parameter``, ``input``, ``output``, ...
    ssp_type : str
        SSP 1.0 type: Real, Integer, Boolean, String or Enumeration.
    start : str or None
        The start value as written in the model description.
    enumeration : str or None
        FMI 3 Enumeration: its declared type's name.
    is_array : bool
        FMI 3 array (has a ``Dimension``).
    """

    name: str
    causality: str
    ssp_type: str
    start: str | None
    enumeration: str | None
    is_array: bool


@dataclass(frozen=True)
class PackedFmu:
    """What the SSD needs of one FMU: its variables and (FMI 3) its enumeration types."""

    path: Path
    model: str
    fmi_version: str
    variables: list[FmuVariable]
    enumerations: dict[str, list[tuple[str, int]]]


def q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def read_fmu(path: str | Path) -> PackedFmu:
    """The variables and enumeration types of the FMU at ``path`` (FMI 2.0 or 3.0)."""
    path = Path(path)
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    version = root.get("fmiVersion") or ""
    variables: list[FmuVariable] = []
    if version.startswith("2."):
        for sv in root.iter("ScalarVariable"):
            elem = sv[0]
            variables.append(FmuVariable(sv.get("name") or "", sv.get("causality", "local"),
                                         SSP_TYPE[elem.tag], elem.get("start"), None, False))
    elif version.startswith("3."):
        for v in root.find("ModelVariables") or []:
            if v.get("causality") == "independent":
                continue
            enum = v.get("declaredType") if v.tag == "Enumeration" else None
            variables.append(FmuVariable(v.get("name") or "", v.get("causality", "local"),
                                         SSP_TYPE[v.tag], v.get("start"), enum,
                                         v.find("Dimension") is not None))
    else:
        raise ValueError(f"{path}: fmiVersion {version!r} is neither 2.0 nor 3.0")
    enums = {t.get("name") or "": [(i.get("name") or "", int(i.get("value") or 0))
                                   for i in t.iter("Item")]
             for t in root.iter("EnumerationType")}
    return PackedFmu(path, root.get("modelName") or "", version, variables, enums)


def bindable(v: FmuVariable) -> bool:
    """A parameter the set carries: SSP 1.0 has no array value, and Ecos refuses an
    ``ssv:Enumeration`` (module docstring)."""
    return v.causality == "parameter" and not v.is_array and v.ssp_type != "Enumeration"


def _value(v: FmuVariable) -> str:
    if v.ssp_type == "Boolean":
        return "true" if v.start in ("true", "1") else "false"
    return v.start or ""


def component(elements: ET.Element, name: str, fmu: PackedFmu) -> None:
    comp = ET.SubElement(elements, q("ssd", "Component"), name=name,
                         type="application/x-fmu-sharedlibrary",
                         source=f"resources/{fmu.model}.fmu")
    conns = ET.SubElement(comp, q("ssd", "Connectors"))
    for v in fmu.variables:
        if v.causality in ("input", "output") and not v.is_array:
            c = ET.SubElement(conns, q("ssd", "Connector"), name=v.name, kind=v.causality)
            t = ET.SubElement(c, q("ssc", v.ssp_type))
            if v.enumeration is not None:
                t.set("name", v.enumeration)
    values = ET.SubElement(ET.SubElement(ET.SubElement(comp, q("ssd", "ParameterBindings")),
                                         q("ssd", "ParameterBinding")),
                           q("ssd", "ParameterValues"))
    pset = ET.SubElement(values, q("ssv", "ParameterSet"), version="1.0",
                         name="referenceCase")
    params = ET.SubElement(pset, q("ssv", "Parameters"))
    for v in fmu.variables:
        if bindable(v):
            p = ET.SubElement(params, q("ssv", "Parameter"), name=v.name)
            ET.SubElement(p, q("ssv", v.ssp_type), value=_value(v))


def _enumerations(root: ET.Element, fmus: list[PackedFmu]) -> None:
    """The SSD's Enumerations: the FMI 3 enumeration types its connectors name."""
    named = {v.enumeration for f in fmus for v in f.variables
             if v.enumeration is not None and v.causality in ("input", "output")}
    if not named:
        return
    enums = ET.SubElement(root, q("ssd", "Enumerations"))
    done: set[str] = set()
    for f in fmus:
        for type_name, items in f.enumerations.items():
            if type_name in named and type_name not in done:
                done.add(type_name)
                e = ET.SubElement(enums, q("ssc", "Enumeration"), name=type_name)
                for item, value in items:
                    ET.SubElement(e, q("ssc", "Item"), name=item, value=str(value))


def _default_experiment(root: ET.Element) -> None:
    exp = ET.SubElement(root, q("ssd", "DefaultExperiment"), startTime="0.0",
                        stopTime=repr(STOP_TIME))
    ann = ET.SubElement(ET.SubElement(exp, q("ssd", "Annotations")), q("ssc", "Annotation"),
                        type=OSP_ANNOTATION)
    ET.SubElement(ET.SubElement(ann, q("osp", "Algorithm")), q("osp", "FixedStepAlgorithm"),
                  baseStepSize=repr(BASE_STEP))


def system_structure(plant: PackedFmu, observer: PackedFmu) -> ET.Element:
    """The SystemStructureDescription of plant and observer (module docstring)."""
    if plant.fmi_version != observer.fmi_version:
        raise ValueError(f"{plant.path} is FMI {plant.fmi_version}, {observer.path} FMI "
                         f"{observer.fmi_version}: one SSP holds FMUs of one version")
    for prefix, uri in NS.items():
        ET.register_namespace(prefix, uri)
    root = ET.Element(q("ssd", "SystemStructureDescription"), version="1.0", name=SYSTEM)
    system = ET.SubElement(root, q("ssd", "System"), name=SYSTEM,
                           description=f"DrillString.fmu (plant) feeding FrictionObserver.fmu "
                                       f"its measured motor torque and top-drive speed (FMI "
                                       f"{plant.fmi_version})")
    elements = ET.SubElement(system, q("ssd", "Elements"))
    fmus = dict(zip((name for name, _ in COMPONENTS), (plant, observer)))
    for name, model in COMPONENTS:
        if fmus[name].model != model:
            raise ValueError(f"{fmus[name].path} is {fmus[name].model}, not {model}")
        component(elements, name, fmus[name])
    conns = ET.SubElement(system, q("ssd", "Connections"))
    for a, out, b, inp in CONNECTIONS:
        ET.SubElement(conns, q("ssd", "Connection"), startElement=a, startConnector=out,
                      endElement=b, endConnector=inp)
    _enumerations(root, [plant, observer])
    _default_experiment(root)
    return root


def main(argv: list[str]) -> int:
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    out, plant_fmu, obs_fmu = argv[1:]
    plant, observer = read_fmu(plant_fmu), read_fmu(obs_fmu)
    root = system_structure(plant, observer)
    ET.indent(root, space="  ")
    text = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", text)
        z.write(plant.path, f"resources/{plant.model}.fmu")
        z.write(observer.path, f"resources/{observer.model}.fmu")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
