"""DrillString.fmu's variables as its model description declares them (the one source).

The XML in ``modelDescription/`` is the source of every variable's unit, limits, start value and
enumeration items; the well file (:mod:`harness.well_file`) and the rig-data reader
(:mod:`harness.rig_data`) read units and limits from here rather than restating them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from .fmu import REPO_ROOT

#: The plant's model description (what build.sh packs into dist/DrillString.fmu).
PLANT_XML = REPO_ROOT / "modelDescription" / "DrillString.xml"


@dataclass(frozen=True)
class VariableInfo:
    """One scalar variable of the model description.

    Attributes
    ----------
    name, type, causality : str
        As declared (``type`` is Real, Integer, Enumeration, Boolean or String).
    unit : str or None
        SI unit in FMI spelling (``kg.m2``, ``N.m``), from the variable or its declared type.
    min, max : float or None
        Declared limits.
    start : str or None
        Declared start value (as the XML writes it).
    items : tuple of str
        Enumeration item names in value order (empty for other types).
    """

    name: str
    type: str
    causality: str
    unit: str | None
    min: float | None
    max: float | None
    start: str | None
    items: tuple[str, ...] = ()


@lru_cache(maxsize=4)
def _read(path: str) -> dict[str, VariableInfo]:
    from fmpy import read_model_description

    md = read_model_description(path)
    out: dict[str, VariableInfo] = {}
    for v in md.modelVariables:
        dt = v.declaredType
        unit = v.unit or (getattr(dt, "unit", None) if dt is not None else None)
        lo = v.min if v.min is not None else (getattr(dt, "min", None) if dt is not None else None)
        hi = v.max if v.max is not None else (getattr(dt, "max", None) if dt is not None else None)
        items = tuple(i.name for i in sorted(dt.items, key=lambda i: int(i.value))) \
            if v.type == "Enumeration" and dt is not None else ()
        out[v.name] = VariableInfo(
            name=v.name, type=v.type, causality=v.causality, unit=unit,
            min=None if lo is None else float(lo), max=None if hi is None else float(hi),
            start=None if v.start is None else str(v.start), items=items)
    return out


def plant_variables(path: str | Path | None = None) -> dict[str, VariableInfo]:
    """Name -> :class:`VariableInfo` of DrillString.fmu's variables (read once, cached)."""
    return _read(str(path or PLANT_XML))


def plant_variable(name: str) -> VariableInfo:
    """One variable of DrillString.fmu by name (KeyError naming it when there is none)."""
    try:
        return plant_variables()[name]
    except KeyError:
        raise KeyError(f"DrillString.fmu has no variable '{name}'") from None


def plant_start(name: str) -> float | int | str:
    """DrillString.fmu's declared start value of ``name``, typed (a Real as float, an Integer
    or Enumeration as int, a String as str): what a simulation that does not set it uses."""
    var = plant_variable(name)
    text = var.start or ""
    if var.type == "Real":
        return float(text)
    if var.type in ("Integer", "Enumeration"):
        return int(text)
    return text


__all__ = ["PLANT_XML", "VariableInfo", "plant_start", "plant_variable", "plant_variables"]
