"""A rig file's table in SI (:mod:`harness.rig_data`): which column is which channel, in which
unit, and the time axis.

- A channel's column is the header named like the channel (or ``columns[channel]``), a
  header ``NAME [UNIT]`` / ``NAME (UNIT)``, or (LAS) the name in another case; a header on
  more than one column is refused (its data would be ambiguous).
- Units: ``units[channel]``, else the file's, else SI.
- Time: numbers in a unit, or ISO 8601 timestamps. A number time without a unit is seconds,
  unless its first value is :data:`EPOCH_MS_FROM` or more: that is epoch milliseconds (as
  seconds it would be after the year 5138). Epoch time (at least :data:`EPOCH_S_FROM` s, 1973)
  gets its origin as a UTC timestamp in the report.
- Null values (:func:`harness.rig_checks.null_mask`) and empty cells are missing.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from .rig_checks import NAN, NULL, OK, null_mask
from .rig_files import (CHANNELS, REQUIRED_CHANNELS, RigDataError, Table, Timestamps,
                        column_numbers, first_text, is_text, mention, parse_timestamps, si_unit)
from .rig_report import (UNIT_BY_MAGNITUDE, UNIT_DEFAULT, UNIT_FROM_FILE, UNIT_GIVEN,
                         ChannelColumn, TimeAxis)
from .units import si_factor

#: A unitless time whose first value is at least this is epoch milliseconds (1e11 s would be
#: the year 5138; 1e11 ms is 1973-03-03).
EPOCH_MS_FROM = 1e11
#: A time in seconds of at least this is epoch time (1973-03-03): the report dates its origin.
EPOCH_S_FROM = 1e8
_HEADER_UNIT = re.compile(r"^\s*(.*?)\s*[\[(]\s*([^\])]+?)\s*[\])]\s*$")


@dataclass(frozen=True)
class Column:
    """The table's header of a channel and the unit the file declares for it (None: none)."""

    header: str
    declared_unit: str | None


def _find_column(table: Table, channel: str, header: str, path: Path,
                 explicit: bool) -> Column:
    """The column of a channel: the header itself, ``header [UNIT]``, or (LAS) the header in
    another case."""
    if header in table.columns:
        return Column(header, table.units.get(header))
    matches = []
    for h in table.columns:
        m = _HEADER_UNIT.match(h)
        if m and m.group(1) == header:
            matches.append(Column(h, m.group(2)))
    if len(matches) == 1:
        return matches[0]
    if not matches:  # LAS mnemonics are upper case by convention: TIME for time
        folded = [h for h in table.columns if h.casefold() == header.casefold()]
        if len(folded) == 1:
            return Column(folded[0], table.units.get(folded[0]))
    how = mention("columns", channel, header) if explicit else f"the default header '{header}'"
    if matches:
        raise RigDataError(f"{path}: {how}: several columns match "
                           f"({[m.header for m in matches]})")
    have = ", ".join(repr(h) for h in table.columns)
    raise RigDataError(f"{path}: no column for channel {channel} ({how}); the columns are {have};"
                       f" map one with {mention('columns', channel, 'HEADER')}")


def select_columns(table: Table, columns: Mapping[str, str], path: Path) -> dict[str, Column]:
    """Channel -> its column, for the channels the file has; RigDataError for a required or
    asked-for channel that it has not, and for a channel whose header is on several columns."""
    found = {}
    for ch in CHANNELS:
        try:
            found[ch] = _find_column(table, ch, columns.get(ch, ch), path, ch in columns)
        except RigDataError:
            if ch in REQUIRED_CHANNELS or ch in columns:
                raise
            continue
        n = table.duplicated.get(found[ch].header, 1)
        if n > 1:  # a reader would take one of them silently, or (before) interleave them
            raise RigDataError(f"{path}: {n} columns are headed '{found[ch].header}' (channel "
                               f"{ch}): which one is meant? rename the others")
    return found


def _unit_factor(channel: str, given: str | None, declared: str | None, column: str,
                 path: Path) -> tuple[float, str, str]:
    """(factor to SI, the unit used, where it came from) of one channel."""
    si = si_unit(channel)
    declared_factor = None
    if declared is not None:
        for spelling in (declared, declared.lower()):
            try:
                declared_factor = si_factor(spelling, si, f"{channel}")
                declared = spelling
                break
            except ValueError:
                continue
    if given is not None:
        try:
            f = si_factor(given, si, f"{path}: {mention('units', channel, given)}")
        except ValueError as exc:
            raise RigDataError(str(exc)) from None
        if declared_factor is not None and not math.isclose(f, declared_factor, rel_tol=1e-12):
            raise RigDataError(f"{path}: {mention('units', channel, given)} contradicts column "
                               f"'{column}', which says {declared}")
        return f, given, UNIT_GIVEN
    if declared is not None:
        if declared_factor is None:
            raise RigDataError(f"{path}: column '{column}' ({channel}) has unit '{declared}', "
                               f"which is unknown or not {si}-like; give "
                               f"{mention('units', channel, 'UNIT')}")
        return declared_factor, declared, UNIT_FROM_FILE
    return 1.0, si, UNIT_DEFAULT


def _reasons(raw: np.ndarray, nulls: np.ndarray) -> np.ndarray:
    """Per sample: OK, NAN (an empty or NaN cell) or NULL (a null value)."""
    return np.where(nulls, NULL, np.where(np.isfinite(raw), OK, NAN)).astype(np.uint8)


def _is_number(text: str, table: Table) -> bool:
    try:
        float(text.replace(",", ".") if table.notes.get("decimal_point") == "," else text)
    except ValueError:
        return False
    return True


def _stamp_axis(stamps: Timestamps, header: str, given: str | None,
                path: Path) -> tuple[np.ndarray, TimeAxis]:
    if given is not None:
        raise RigDataError(f"{path}: time column '{header}' holds timestamps; "
                           f"{mention('units', 'time', given)} does not apply to them")
    valid = ~stamps.missing
    if not valid.any():
        raise RigDataError(f"{path}: time column '{header}' has no value")
    t0 = int(stamps.ns[valid][0])
    rel = np.where(valid, (stamps.ns - t0) / 1e9, np.nan)
    text = np.datetime_as_string(np.datetime64(t0, "ns"), unit="us" if t0 % 1000 == 0 else "ns")
    return rel, TimeAxis(header, "timestamps", origin=text + ("Z" if stamps.tz else ""),
                         time_zone=stamps.tz)


def time_axis(table: Table, column: Column, given: str | None,
              path: Path) -> tuple[np.ndarray, TimeAxis]:
    """Time [s] relative to the first valid time (NaN where missing), and how it was read."""
    header, values = column.header, table.columns[column.header]
    if is_text(values):
        first = first_text(values)
        if first is not None and not _is_number(first, table):
            values = parse_timestamps(values, table, header, path)
    if isinstance(values, Timestamps):
        return _stamp_axis(values, header, given, path)
    raw = column_numbers(values, table, header, path)
    raw[null_mask(raw, table.null_value)] = np.nan
    valid = np.isfinite(raw)
    if not valid.any():
        raise RigDataError(f"{path}: time column '{header}' has no finite value")
    # a unit given overrides the file's without a contradiction check (time has no declared
    # unit to contradict once it is given)
    declared = column.declared_unit if given is None and column.declared_unit else None
    raw0 = float(raw[valid][0])
    if given is None and declared is None and raw0 >= EPOCH_MS_FROM:
        factor, used, source = 1e-3, "ms", UNIT_BY_MAGNITUDE
    else:
        factor, used, source = _unit_factor("time", given, declared, header, path)
    # from the origin in the file's unit, then scaled: epoch ms keep their 0.1 s steps exact
    t = (raw - raw0) * factor
    t0 = raw0 * factor
    origin = None
    if t0 >= EPOCH_S_FROM and used in ("s", "ms"):
        ns = int(round(t0 * 1e9))
        origin = np.datetime_as_string(np.datetime64(ns, "ns"), unit="ms") + "Z"
    resolution = float(np.spacing(np.nanmax(np.abs(raw)))) * factor
    return t, TimeAxis(header, "numbers", origin_s=t0, unit=used, unit_source=source,
                       origin=origin, resolution_s=resolution)


@dataclass
class SiData:
    """The file's rows in SI: time [s after the first valid time] (NaN where missing), the
    channels (NaN where missing), why each sample is missing (harness.rig_checks codes), the
    null values each channel holds (as in the file), how each channel was read."""

    time: np.ndarray
    values: dict[str, np.ndarray]
    reasons: dict[str, np.ndarray]
    null_values: dict[str, tuple[float, ...]]
    axis: TimeAxis
    channels: dict[str, ChannelColumn]


def to_si(table: Table, found: Mapping[str, Column], units: Mapping[str, str],
          path: Path) -> SiData:
    """Every channel found in SI, null values made missing."""
    t, axis = time_axis(table, found["time"], units.get("time"), path)
    values, reasons, seen, channels = {}, {}, {}, {}
    for ch in CHANNELS[1:]:
        if ch not in found:
            continue
        header, declared = found[ch].header, found[ch].declared_unit
        factor, used, source = _unit_factor(ch, units.get(ch), declared, header, path)
        raw = column_numbers(table.columns[header], table, header, path)
        nulls = null_mask(raw, table.null_value)
        seen_here = set(np.unique(raw[nulls]).tolist())
        if table.nan_is_null and np.isnan(raw).any():
            nulls |= np.isnan(raw)
            seen_here.add(float(table.null_value))  # type: ignore[arg-type]
        reasons[ch] = _reasons(raw, nulls)
        seen[ch] = tuple(sorted(seen_here))
        raw[nulls] = np.nan
        raw *= factor  # in place: a day of data is 7 MB a channel
        values[ch] = raw
        channels[ch] = ChannelColumn(ch, header, used, source)
    return SiData(t, values, reasons, seen, axis, channels)


__all__ = ["Column", "EPOCH_MS_FROM", "EPOCH_S_FROM", "SiData", "select_columns", "time_axis",
           "to_si"]
