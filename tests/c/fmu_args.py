"""Print the arguments of tests/c/fmu_driver for one model, read from its XML:

    python tests/c/fmu_args.py MODEL [NAME=VALUE ...]   ->   GUID OUT_VRS [VR=VALUE ...]

OUT_VRS are the Real outputs, comma-separated; each Real input NAME=VALUE becomes VR=VALUE.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def driver_args(model: str, inputs: list[str]) -> list[str]:
    """GUID, the comma-separated Real output value references of ``model`` and each
    ``NAME=VALUE`` of ``inputs`` as ``VR=VALUE``."""
    root = ET.parse(ROOT / "modelDescription" / f"{model}.xml").getroot()
    real = [sv for sv in root.iter("ScalarVariable") if sv.find("Real") is not None]
    outs = [sv.get("valueReference", "") for sv in real if sv.get("causality") == "output"]
    vrs = {sv.get("name"): sv.get("valueReference") for sv in real if sv.get("causality") == "input"}
    pairs = []
    for item in inputs:
        name, value = item.split("=", 1)
        if name not in vrs:
            raise SystemExit(f"fmu_args.py: {model} has no Real input {name}")
        pairs.append(f"{vrs[name]}={value}")
    return [root.get("guid", ""), ",".join(outs)] + pairs


if __name__ == "__main__":
    print(" ".join(driver_args(sys.argv[1], sys.argv[2:])))
