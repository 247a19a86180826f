"""Rig data in: surface measurements from a CSV, LAS 2.0 or Parquet file as :class:`Record`\\ s.

:func:`read_rig_data` (``harness.read_rig_data(path, well, columns=..., units=...)``) reads a
file of surface data, converts it to SI, puts it on a uniform time grid and returns the longest
continuous piece as a :class:`~harness.record.Record` whose metadata come from the well file
(:class:`~harness.well_file.WellFile`), complete: nothing is filled in from defaults.
:func:`read_rig_segments` returns every piece (:class:`RigData`). What was done to the data is
in :attr:`RigData.report` (a :class:`~harness.rig_report.RigDataReport`) and, as JSON, in
``record.meta["rig_data"]``.

Channels: ``time``, ``omega_td`` (top-drive speed), ``tau_m`` (motor torque), ``tau_surface``
(torque sub, optional). The column of a channel is the one whose header is the channel's
name, or ``columns[channel]``; a header ``NAME [UNIT]`` or ``NAME (UNIT)`` carries its unit.
Units (pint: ``rpm``, ``ft*lbf``, ``kN*m``, ``kft*lbf``, ``ms`` ...) come from ``units``, else
from the header, the LAS curve or the Parquet field's ``unit`` metadata, else SI (s, rad/s,
N*m, as the FMU declares them). Time may start anywhere and may be ISO 8601 timestamps; the
records' time starts at 0 at the beginning of each piece and the report says where that is.

What is done, in order (all of it reported):

1. Rows without a time are dropped; time must then increase strictly (else an error naming the
   row); a channel with no finite value, a missing column, an unknown unit or one of another
   dimension is an error.
2. Sampling: the mean of the steps that are no holes (at most 1.5 median steps) is the data's
   step. Steps within 1% of it are regular (timestamps
   rounded to the millisecond are regular); data with regular steps keep their samples,
   snapped to the grid t0 + k*step. Otherwise (uneven sampling), or when ``sample_rate`` asks
   for another rate, every channel is linearly interpolated onto a uniform grid.
3. Holes: a time jump longer than 1.5 steps, or NaNs in a channel, leave a hole. A hole of at
   most ``max_bridge`` seconds of missing data is bridged by linear interpolation; a longer
   one splits the data into pieces (segments).

The import is a chain of small steps, each returning a typed result: read the table
(:func:`harness.rig_files.read_table`), select the columns, convert to SI, drop the rows without
a time, put on the grid and split (:mod:`harness.rig_grid`); the report is built from their
results. Error messages name the parameter at fault (``units["tau_m"] = "kft*lbz"``,
``columns["time"]``, ``sample_rate``, ``max_bridge``); :func:`rename_parameters` rewrites those
mentions, e.g. into command-line flags.

:func:`write_rig_data` writes a record the same way (CSV, LAS or Parquet, any units, a time
origin, rows left out to make gaps): the examples and the tests use it to make rig files.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from .record import Record
from .rig_files import (CHANNELS, NULL_SPELLINGS, REQUIRED_CHANNELS, RigDataError, Table,
                        Timestamps, column_numbers, parse_timestamps, read_table, si_unit,
                        write_rig_data)
from .rig_grid import Grid, Pieces, split_at_holes, to_grid
from .rig_report import (UNIT_DEFAULT, UNIT_FROM_FILE, UNIT_GIVEN, ChannelColumn, MissingValues,
                         RigDataReport, Segment, TimeAxis)
from .units import si_factor
from .well_file import WellFile, read_well_file

#: Default longest hole bridged by linear interpolation [s].
MAX_BRIDGE = 0.1
_HEADER_UNIT = re.compile(r"^\s*(.*?)\s*[\[(]\s*([^\])]+?)\s*[\])]\s*$")


# ---------------------------------------------------------------------------------- parameters
def mention(name: str, key: str | None = None, value: Any = None) -> str:
    """A parameter of :func:`read_rig_segments` as the messages name it: ``sample_rate = 0.5``,
    ``columns["time"]``, ``units["tau_m"] = "kft*lbf"`` (strings as JSON)."""
    text = name if key is None else f"{name}[{json.dumps(key)}]"
    if value is None:
        return text
    return f"{text} = {json.dumps(value) if isinstance(value, str) else value}"


_JSON_STRING = r'"((?:[^"\\]|\\.)*)"'
_MENTION = re.compile(rf"\b(columns|units)\[{_JSON_STRING}\](?: = {_JSON_STRING})?"
                      r"|\b(sample_rate|max_bridge)\b(?: = ([^\s:;,]+))?")


def rename_parameters(message: str, spell: Callable[[str, str | None, str | None], str]) -> str:
    """``message`` with every :func:`mention` of a parameter replaced by
    ``spell(name, key, value)`` (key and value None where the mention has none; the value as
    text): how a command line names its flags instead."""

    def one(m: re.Match[str]) -> str:
        if m.group(1):
            value = None if m.group(3) is None else json.loads(f'"{m.group(3)}"')
            return spell(m.group(1), json.loads(f'"{m.group(2)}"'), value)
        return spell(m.group(4), None, m.group(5))

    return _MENTION.sub(one, message)


def _check_arguments(columns: Mapping[str, str], units: Mapping[str, str],
                     sample_rate: float | None, max_bridge: float) -> None:
    for name, given in (("columns", columns), ("units", units)):
        bad = [c for c in given if c not in CHANNELS]
        if bad:
            raise RigDataError(f"{mention(name, bad[0])}: unknown channel '{bad[0]}'; the "
                               f"channels are {', '.join(CHANNELS)}")
    if sample_rate is not None and not (math.isfinite(sample_rate) and sample_rate > 0):
        raise RigDataError(f"{mention('sample_rate', value=sample_rate)}: must be a positive "
                           f"number of Hz")
    if not (math.isfinite(max_bridge) and max_bridge >= 0):
        raise RigDataError(f"{mention('max_bridge', value=max_bridge)}: must be >= 0 s")


# ---------------------------------------------------------------------------------- columns
@dataclass(frozen=True)
class _Column:
    """The table's header of a channel and the unit the file declares for it (None: none)."""

    header: str
    declared_unit: str | None


def _find_column(table: Table, channel: str, header: str, path: Path,
                 explicit: bool) -> _Column:
    """The column of a channel: the header itself, ``header [UNIT]``, or (LAS) the header in
    another case."""
    if header in table.columns:
        return _Column(header, table.units.get(header))
    matches = []
    for h in table.columns:
        m = _HEADER_UNIT.match(h)
        if m and m.group(1) == header:
            matches.append(_Column(h, m.group(2)))
    if len(matches) == 1:
        return matches[0]
    if not matches:  # LAS mnemonics are upper case by convention: TIME for time
        folded = [h for h in table.columns if h.casefold() == header.casefold()]
        if len(folded) == 1:
            return _Column(folded[0], table.units.get(folded[0]))
    how = mention("columns", channel, header) if explicit else f"the default header '{header}'"
    if matches:
        raise RigDataError(f"{path}: {how}: several columns match "
                           f"({[m.header for m in matches]})")
    have = ", ".join(repr(h) for h in table.columns)
    raise RigDataError(f"{path}: no column for channel {channel} ({how}); the columns are {have};"
                       f" map one with {mention('columns', channel, 'HEADER')}")


def _select_columns(table: Table, columns: Mapping[str, str], path: Path) -> dict[str, _Column]:
    """Channel -> its column, for the channels the file has; RigDataError for a required or
    asked-for channel that it has not."""
    found = {}
    for ch in CHANNELS:
        try:
            found[ch] = _find_column(table, ch, columns.get(ch, ch), path, ch in columns)
        except RigDataError:
            if ch in REQUIRED_CHANNELS or ch in columns:
                raise
    return found


# ---------------------------------------------------------------------------------- to SI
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


def _time_axis(table: Table, column: _Column, given: str | None,
               path: Path) -> tuple[np.ndarray, TimeAxis]:
    """Time [s] relative to the first valid time (NaN where missing), and how it was read."""
    header, values = column.header, table.columns[column.header]
    stamps: Timestamps | None = values if isinstance(values, Timestamps) else None
    if stamps is None and not isinstance(values, np.ndarray):
        first = next((v for v in values if v is not None and v not in NULL_SPELLINGS), None)
        try:
            float(first) if first is not None else None
        except ValueError:
            stamps = parse_timestamps(values, table, header, path)
    if stamps is not None:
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
    # a unit given overrides the file's without a contradiction check (time has no declared
    # unit to contradict once it is given)
    declared = column.declared_unit if given is None and column.declared_unit else None
    factor, used, source = _unit_factor("time", given, declared, header, path)
    t = column_numbers(values, table, header, path) * factor
    valid = np.isfinite(t)
    if not valid.any():
        raise RigDataError(f"{path}: time column '{header}' has no finite value")
    t0 = float(t[valid][0])
    return t - t0, TimeAxis(header, "numbers", origin_s=t0, unit=used, unit_source=source)


@dataclass
class _SiData:
    """The file's rows in SI: time [s after the first valid time] (NaN where missing), the
    channels (NaN where missing), how each was read."""

    time: np.ndarray
    values: dict[str, np.ndarray]
    axis: TimeAxis
    channels: dict[str, ChannelColumn]


def _to_si(table: Table, found: Mapping[str, _Column], units: Mapping[str, str],
           path: Path) -> _SiData:
    t, axis = _time_axis(table, found["time"], units.get("time"), path)
    values, channels = {}, {}
    for ch in CHANNELS[1:]:
        if ch not in found:
            continue
        header, declared = found[ch].header, found[ch].declared_unit
        factor, used, source = _unit_factor(ch, units.get(ch), declared, header, path)
        values[ch] = column_numbers(table.columns[header], table, header, path) * factor
        channels[ch] = ChannelColumn(ch, header, used, source)
    return _SiData(t, values, axis, channels)


# ---------------------------------------------------------------------------------- rows
@dataclass
class _Rows:
    """The rows with a time: times [s] strictly increasing, the channels at them (NaN where
    missing), how many rows had no time, the channels' missing samples."""

    time: np.ndarray
    values: dict[str, np.ndarray]
    dropped_no_time: int
    missing: dict[str, MissingValues]


def _timed_rows(si: _SiData, table: Table, path: Path) -> _Rows:
    """Drop the rows without a time; RigDataError where time does not increase or a channel
    has no finite value."""
    has_time = np.isfinite(si.time)
    idx = np.flatnonzero(has_time)
    t = si.time[idx]
    values = {c: v[idx] for c, v in si.values.items()}
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0])
        raise RigDataError(
            f"{path}: time does not increase at {table.where(int(idx[i + 1]))} ({t[i]:.6g} s, "
            f"then {t[i + 1]:.6g} s after the first sample): sort the file or fix the time "
            f"column")
    missing = {}
    for ch, v in values.items():
        bad = ~np.isfinite(v)
        if bad.all():
            raise RigDataError(f"{path}: channel {ch} (column '{si.channels[ch].header}') has "
                               f"no finite value")
        if bad.any():
            missing[ch] = MissingValues(int(bad.sum()), float(t[bad][0]))
    return _Rows(t, values, int((~has_time).sum()), missing)


# ---------------------------------------------------------------------------------- the result
@dataclass
class RigData:
    """Every continuous piece of a rig file, as records, and the report of what was done.

    Attributes
    ----------
    segments : list of Record
        The pieces in time order; each starts at time 0 (its start in the file is in
        ``record.meta["segment"]["start_s"]``, seconds after the file's first sample).
    report : RigDataReport
        The file, format, columns, units and their source, the time origin, the sampling
        (rate, whether resampled and how), missing samples per channel, dropped rows, every
        hole (bridged or split), the segments; ``report.to_dict()`` is its JSON form (the
        records' ``meta["rig_data"]``).
    well : WellFile
        Where the metadata came from.
    """

    segments: list[Record]
    report: RigDataReport
    well: WellFile

    @property
    def longest(self) -> Record:
        """The piece with the most samples (the first of equals)."""
        return max(self.segments, key=lambda r: r.time.size)

    def summary(self) -> list[str]:
        """The report as short sentences (what a user reads under an estimate)."""
        return self.report.sentences()


def read_rig_data(path: str | os.PathLike, well: WellFile | str | os.PathLike,
                  columns: Mapping[str, str] | None = None,
                  units: Mapping[str, str] | None = None, **kwargs: Any) -> Record:
    """The longest continuous piece of a rig file as a :class:`Record` (see the module
    docstring; the other pieces are listed in ``record.meta["rig_data"]["segments"]``).

    Parameters
    ----------
    path : path
        A CSV (any delimiter, a header row), LAS 2.0 (time index) or Parquet file.
    well : WellFile or path
        The well file: the record's metadata (:meth:`WellFile.start_values`).
    columns : mapping, optional
        Channel -> column header, e.g. ``{"omega_td": "TD_RPM"}``.
    units : mapping, optional
        Channel -> unit, e.g. ``{"omega_td": "rpm", "tau_m": "kft*lbf", "time": "ms"}``.
    **kwargs
        ``sample_rate`` [Hz] and ``max_bridge`` [s] of :func:`read_rig_segments`.

    Raises
    ------
    RigDataError
        One line naming the problem (missing column, unknown or wrong unit, time not
        increasing, a channel without a finite value, an unreadable file) and the parameter
        at fault (:func:`mention`).
    WellFileError
        From the well file.
    """
    return read_rig_segments(path, well, columns, units, **kwargs).longest


def read_rig_segments(path: str | os.PathLike, well: WellFile | str | os.PathLike,
                      columns: Mapping[str, str] | None = None,
                      units: Mapping[str, str] | None = None, *,
                      sample_rate: float | None = None,
                      max_bridge: float = MAX_BRIDGE) -> RigData:
    """Every continuous piece of a rig file (see :func:`read_rig_data`)."""
    p = Path(path)
    wf = well if isinstance(well, WellFile) else read_well_file(well)
    columns, units = dict(columns or {}), dict(units or {})
    _check_arguments(columns, units, sample_rate, max_bridge)
    table = read_table(p)
    n_rows = len(next(iter(table.columns.values()))) if table.columns else 0
    if n_rows < 2:
        raise RigDataError(f"{p}: {n_rows} data row(s); need at least 2")
    si = _to_si(table, _select_columns(table, columns, p), units, p)
    rows = _timed_rows(si, table, p)
    grid = to_grid(rows.time, rows.values, sample_rate)
    pieces = split_at_holes(grid, rows.time, rows.values, max_bridge)
    report = RigDataReport(
        file=str(p), format=table.format, rows=n_rows, time=si.axis, channels=si.channels,
        sampling=grid.sampling, max_bridge_s=max_bridge,
        delimiter=table.notes.get("delimiter"), index_curve=table.notes.get("index_curve"),
        dropped_no_time=rows.dropped_no_time, missing=rows.missing, holes=pieces.holes,
        segments=[Segment(k, float(grid.time[a]), float(grid.time[b - 1]), b - a)
                  for k, (a, b) in enumerate(pieces.bounds)])
    if not report.segments:
        raise RigDataError(f"{p}: no continuous piece of data remains after removing the holes")
    return RigData(_records(grid, pieces, report, wf), report, wf)


def _records(grid: Grid, pieces: Pieces, report: RigDataReport, wf: WellFile) -> list[Record]:
    """The pieces as records, each with time from 0, the well's metadata and the report."""
    fs = grid.sampling.sample_rate
    doc = report.to_dict()
    params = wf.start_values()
    out = []
    for seg, (a, b) in zip(report.segments, pieces.bounds):
        g = grid.values
        out.append(Record(
            time=np.arange(b - a) / fs,
            tau_m=g["tau_m"][a:b].copy(),
            omega_td=g["omega_td"][a:b].copy(),
            tau_surface=g["tau_surface"][a:b].copy() if "tau_surface" in g else None,
            sample_rate=fs,
            parameters=dict(params),
            meta={"source": "rig data", "well": wf.describe(), "time_origin": report.time.to_dict(),
                  "segment": seg.to_dict(), "rig_data": doc},
        ))
    return out


__all__ = ["CHANNELS", "MAX_BRIDGE", "REQUIRED_CHANNELS", "RigData", "RigDataError",
           "mention", "read_rig_data", "read_rig_segments", "rename_parameters", "si_unit",
           "write_rig_data"]
