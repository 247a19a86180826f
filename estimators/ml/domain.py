"""The well a network was trained on (:class:`estimators.domain.TrainingDomain`), read from a
trained model's information.

Models from ``ml-study`` carry the domain in ``info["dataset"]["domain"]``. For older models
without it, the domain is rebuilt from the dataset's campaign spec and the FMU's defaults, but
only when the model was made with the FMU of the current model description (same GUID): then
the defaults are the ones its records had.
"""

from __future__ import annotations

from typing import Any, Mapping

from harness.model_variables import PLANT_XML

from ..domain import DYNAMIC_PARAMETERS, TrainingDomain, domain_names


def plant_guid() -> str:
    """The GUID of the current model description (DrillString.fmu)."""
    import xml.etree.ElementTree as ET

    return str(ET.parse(PLANT_XML).getroot().get("guid"))


def model_domain(info: Mapping[str, Any]) -> TrainingDomain | None:
    """A trained model's domain (from ``info``): stored, rebuilt from its campaign spec when
    it was made with the current FMU, else None (unknown)."""
    ds = info.get("dataset") or {}
    if ds.get("domain"):
        return TrainingDomain.from_dict(ds["domain"])
    spec = ds.get("campaign_spec")
    if spec and ds.get("fmu_guid") == plant_guid():
        return TrainingDomain.from_campaign(spec)
    return None


__all__ = ["DYNAMIC_PARAMETERS", "TrainingDomain", "domain_names", "model_domain", "plant_guid"]
