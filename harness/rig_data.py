"""Rig data in: surface measurements from a CSV, LAS 2.0 or Parquet file as :class:`Record`\\ s.

:func:`read_rig_data` (``harness.read_rig_data(path, well, columns=..., units=...)``) reads a
file of surface data, converts it to SI, puts it on a uniform time grid and returns the longest
continuous piece as a :class:`~harness.record.Record` whose metadata come from the well file
(:class:`~harness.well_file.WellFile`), complete: nothing is filled in from defaults.
:func:`read_rig_segments` returns every piece (:class:`RigData`). What was done to the data is
in :attr:`RigData.report` (a :class:`~harness.rig_report.RigDataReport`) and, as JSON, in
``record.meta["rig_data"]``.

Channels: ``time``, ``omega_td`` (top-drive speed), ``tau_m`` (motor torque), ``tau_surface``
(torque sub, optional), ``bit_depth`` and ``hole_depth`` (measured depths, optional: carried
in the records for drilling logs). The column of a channel is the one whose header is the
channel's name, or ``columns[channel]``; a header ``NAME [UNIT]`` or ``NAME (UNIT)`` carries
its unit. Units (pint: ``rpm``, ``ft*lbf``, ``kN*m``, ``kft*lbf``, ``ft``, ``ms`` ...) come
from ``units``, else from the header, the LAS curve or the Parquet field's ``unit`` metadata,
else SI (s, rad/s, N*m as the FMU declares them, m). Time may start anywhere and may be ISO
8601 timestamps (with or without a zone, with or without zero padding) or epoch seconds or
milliseconds (:mod:`harness.rig_columns` says how they are told apart); the records' time
starts at 0 at the beginning of each piece and the report says where that is.

What is done, in order (all of it reported):

1. Null values (a LAS file's NULL, the -999.25 and -9999 of exports) and empty cells are
   missing. Rows without a time are dropped; time must then increase strictly (else an error
   naming the row); a channel with no finite value or only one value, a missing column, a
   header on several columns, an unknown unit or one of another dimension is an error, and so
   are a sampling rate outside the rates of rig logs and a grid too big for the machine
   (:mod:`harness.rig_checks`; the list of checks: docs/input-checks.md).
2. Frozen channels: a run of one value longer than ``max_frozen`` seconds while the other
   channels move is missing after its first sample (:mod:`harness.rig_checks`).
3. Sampling: the mean of the steps that are no holes (at most 1.5 median steps) is the data's
   step. Steps within 1% of it are regular (timestamps rounded to the millisecond are
   regular); data with regular steps keep their samples, snapped to the grid t0 + k*step.
   Otherwise (uneven sampling), or when ``sample_rate`` asks for another rate, every channel
   is linearly interpolated onto a uniform grid.
4. Holes: a time jump longer than 1.5 steps, or missing samples in a channel, leave a hole.
   A hole of at most ``max_bridge`` seconds of missing data is bridged by linear
   interpolation; a longer one splits the data into pieces (segments).

The import is a chain of small steps, each returning a typed result: read the table
(:func:`harness.rig_files.read_table`), select the columns and convert to SI
(:mod:`harness.rig_columns`), keep the rows with a time, find frozen runs, put on the grid and
split (:mod:`harness.rig_grid`); the report is built from their results. Error messages name
the parameter at fault (``units["tau_m"] = "kft*lbz"``, ``columns["time"]``, ``sample_rate``,
``max_bridge``); :func:`rename_parameters` rewrites those mentions, e.g. into command-line
flags.

:func:`write_rig_data` (:mod:`harness.rig_writer`) writes a record the same way (CSV, LAS or
Parquet, any units, a time origin, rows left out to make gaps): the examples and the tests use
it to make rig files.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .record import Record
from .rig_checks import (FROZEN, MAX_FROZEN, NAN, NULL, check_data_rate, check_grid,
                         check_moving, check_sample_rate, frozen_runs)
from .rig_columns import SiData, select_columns, to_si
from .rig_files import (CHANNELS, REQUIRED_CHANNELS, RigDataError, Table, mention, read_table,
                        rename_parameters, si_unit)
from .rig_grid import Grid, Pieces, split_at_holes, to_grid
from .rig_report import FrozenRun, MissingValues, NullValues, RigDataReport, Segment
from .rig_writer import write_rig_data
from .well_file import WellFile, read_well_file

#: Default longest hole bridged by linear interpolation [s].
MAX_BRIDGE = 0.1


def _check_arguments(columns: Mapping[str, str], units: Mapping[str, str],
                     sample_rate: float | None, max_bridge: float,
                     max_frozen: float | None) -> None:
    for name, given in (("columns", columns), ("units", units)):
        bad = [c for c in given if c not in CHANNELS]
        if bad:
            raise RigDataError(f"{mention(name, bad[0])}: unknown channel '{bad[0]}'; the "
                               f"channels are {', '.join(CHANNELS)}")
    if sample_rate is not None and not (math.isfinite(sample_rate) and sample_rate > 0):
        raise RigDataError(f"{mention('sample_rate', value=sample_rate)}: must be a positive "
                           f"number of Hz")
    if sample_rate is not None:
        check_sample_rate(sample_rate)
    if not (math.isfinite(max_bridge) and max_bridge >= 0):
        raise RigDataError(f"{mention('max_bridge', value=max_bridge)}: must be >= 0 s")
    if max_frozen is not None and not (math.isfinite(max_frozen) and max_frozen > 0):
        raise RigDataError(f"{mention('max_frozen', value=max_frozen)}: must be > 0 s (or None: "
                           f"no check)")


# ---------------------------------------------------------------------------------- rows
@dataclass
class _Rows:
    """The rows with a time: times [s] strictly increasing, the channels at them (NaN where
    missing), why samples are missing (harness.rig_checks codes), how many rows had no time,
    the channels' NaN and null-value samples, the frozen runs; ``row`` maps them to the
    table's rows (None: one to one)."""

    time: np.ndarray
    values: dict[str, np.ndarray]
    reasons: dict[str, np.ndarray]
    dropped_no_time: int
    missing: dict[str, MissingValues]
    nulls: dict[str, NullValues]
    frozen: list[FrozenRun]
    row: np.ndarray | None = None

    def where(self, table: Table) -> Any:
        """Row ``i`` of these as the file numbers it (``line 12``)."""
        return lambda i: table.where(i if self.row is None else int(self.row[i]))


def _timed_rows(si: SiData, table: Table, path: Path) -> _Rows:
    """Drop the rows without a time; RigDataError where time does not increase or a channel
    has no finite value."""
    has_time = np.isfinite(si.time)
    idx = np.flatnonzero(has_time)
    if idx.size == si.time.size:  # every row has a time: no copies
        t, values, reasons = si.time, si.values, si.reasons
    else:
        t = si.time[idx]
        values = {c: v[idx] for c, v in si.values.items()}
        reasons = {c: r[idx] for c, r in si.reasons.items()}
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0])
        raise RigDataError(
            f"{path}: time does not increase at {table.where(int(idx[i + 1]))} ({t[i]:.6g} s, "
            f"then {t[i + 1]:.6g} s after the first sample): sort the file or fix the time "
            f"column")
    missing, nulls = {}, {}
    for ch, v in values.items():
        bad = ~np.isfinite(v)
        if bad.all():
            raise RigDataError(f"{path}: channel {ch} (column '{si.channels[ch].header}') has "
                               f"no finite value")
        nan, null = reasons[ch] == NAN, reasons[ch] == NULL
        if nan.any():
            missing[ch] = MissingValues(int(nan.sum()), float(t[nan][0]))
        if null.any():
            nulls[ch] = NullValues(int(null.sum()), float(t[null][0]), si.null_values[ch])
    return _Rows(t, values, reasons, int((~has_time).sum()), missing, nulls, [],
                 None if idx.size == si.time.size else idx)


def _unfreeze(rows: _Rows, max_frozen: float | None) -> None:
    """Find the frozen runs and make their samples after the first missing (in place)."""
    if max_frozen is None:
        return
    units = {c: si_unit(c) for c in rows.values}
    rows.frozen = frozen_runs(rows.time, rows.values, units, max_frozen)
    for f in rows.frozen:
        a = int(np.searchsorted(rows.time, f.start_s, "right"))
        b = int(np.searchsorted(rows.time, f.end_s, "right"))
        rows.values[f.channel][a:b] = np.nan
        rows.reasons[f.channel][a:b] = FROZEN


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
        (rate, whether resampled and how), missing samples per channel (NaN, null values,
        frozen runs), dropped rows, every hole (bridged or split), the segments;
        ``report.to_dict()`` is its JSON form (the records' ``meta["rig_data"]``).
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
        ``sample_rate`` [Hz], ``max_bridge`` [s] and ``max_frozen`` [s] of
        :func:`read_rig_segments`.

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
                      max_bridge: float = MAX_BRIDGE,
                      max_frozen: float | None = MAX_FROZEN) -> RigData:
    """Every continuous piece of a rig file (see :func:`read_rig_data`).

    ``sample_rate`` [Hz]: the records' rate (default the data's own); ``max_bridge`` [s]: the
    longest hole bridged by linear interpolation (0.1 s; a drilling log may bridge seconds);
    ``max_frozen`` [s]: the longest run of one value taken as data (5 s; None: no check).
    """
    p = Path(path)
    wf = well if isinstance(well, WellFile) else read_well_file(well)
    columns, units = dict(columns or {}), dict(units or {})
    _check_arguments(columns, units, sample_rate, max_bridge, max_frozen)
    table = read_table(p)
    if table.rows < 2:
        raise RigDataError(f"{p}: {table.rows} data row(s); need at least 2")
    si = to_si(table, select_columns(table, columns, p), units, p)
    table.release()
    rows = _timed_rows(si, table, p)
    check_moving(rows.values, si.channels, p)
    _unfreeze(rows, max_frozen)
    rate = check_data_rate(rows.time, si.axis, p)
    check_grid(rows.time, sample_rate or rate, len(rows.values), p, rows.where(table),
               sample_rate)
    grid = to_grid(rows.time, rows.values, sample_rate, si.axis.resolution_s)
    pieces = split_at_holes(grid, rows.time, rows.values, max_bridge, rows.reasons)
    report = RigDataReport(
        file=str(p), format=table.format, rows=table.rows, time=si.axis, channels=si.channels,
        sampling=grid.sampling, max_bridge_s=max_bridge,
        delimiter=table.notes.get("delimiter"), index_curve=table.notes.get("index_curve"),
        decimal_point=table.notes.get("decimal_point"),
        compression=table.notes.get("compression"), dropped_no_time=rows.dropped_no_time,
        missing=rows.missing, null_values=rows.nulls, frozen=rows.frozen,
        max_frozen_s=max_frozen, holes=pieces.holes,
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
        piece = {c: g[a:b] for c, g in grid.values.items()}  # views: the grid is not kept
        out.append(Record(
            time=np.arange(b - a) / fs,
            tau_m=piece["tau_m"],
            omega_td=piece["omega_td"],
            tau_surface=piece.get("tau_surface"),
            sample_rate=fs,
            parameters=dict(params),
            meta={"source": "rig data", "well": wf.describe(),
                  "time_origin": report.time.to_dict(), "segment": seg.to_dict(),
                  "rig_data": doc},
            bit_depth=piece.get("bit_depth"),
            hole_depth=piece.get("hole_depth"),
        ))
    return out


__all__ = ["CHANNELS", "MAX_BRIDGE", "MAX_FROZEN", "REQUIRED_CHANNELS", "RigData",
           "RigDataError", "mention", "read_rig_data", "read_rig_segments", "rename_parameters",
           "si_unit", "write_rig_data"]
