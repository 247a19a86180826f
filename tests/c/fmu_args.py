"""The reference run each model gets in tests/c/fmu_driver, and its arguments read from the XML:

    python tests/c/fmu_args.py MODEL   ->   GUID STOP STEP OUT_VRS [VR=VALUE ...]

OUT_VRS are the model's Real outputs, comma-separated; each Real input of the run becomes
VR=VALUE. The memory checks (tests/c/run.sh, tests/c/memcheck.sh) and the Windows check
(tests/test_dropin_windows.py) run these.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class DriverRun:
    """A driver run: ``stop`` and ``step`` [s], Real inputs held for the whole run (SI)."""

    stop: float
    step: float
    inputs: dict[str, float] = field(default_factory=dict)


#: DrillString's is the DefaultExperiment (120 s, the reference case); the observer gets
#: constant measurements (motor torque 9 kN.m, top drive 6 rad/s).
DRIVER_RUNS = {
    "DrillString": DriverRun(120.0, 0.01),
    "FrictionObserver": DriverRun(20.0, 0.01, {"tau_m_meas": 9000.0, "omega_td_meas": 6.0}),
}


def driver_args(model: str) -> list[str]:
    """GUID, stop time, step, the comma-separated Real output value references of ``model``
    and each input of its run as ``VR=VALUE``."""
    run = DRIVER_RUNS[model]
    root = ET.parse(ROOT / "modelDescription" / f"{model}.xml").getroot()
    real = [sv for sv in root.iter("ScalarVariable") if sv.find("Real") is not None]
    outs = [sv.get("valueReference", "") for sv in real if sv.get("causality") == "output"]
    vrs = {sv.get("name"): sv.get("valueReference") for sv in real if sv.get("causality") == "input"}
    pairs = []
    for name, value in run.inputs.items():
        if name not in vrs:
            raise SystemExit(f"fmu_args.py: {model} has no Real input {name}")
        pairs.append(f"{vrs[name]}={value!r}")
    return [root.get("guid", ""), repr(run.stop), repr(run.step), ",".join(outs)] + pairs


if __name__ == "__main__":
    print(" ".join(driver_args(sys.argv[1])))
