"""A :class:`~harness.record.Record` written as a rig file (CSV, LAS 2.0 or Parquet), the way
rigs export them: any units, headers with units, a time origin (seconds or ISO 8601
timestamps), rows left out to make gaps. The examples and the tests make their rig files with
:func:`write_rig_data`; :mod:`harness.rig_data` reads them back.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from .record import Record
from .rig_files import CHANNELS, FORMATS, si_unit
from .units import si_factor


@dataclass
class _Export:
    """What a file gets: the channels (in their units), time as numbers (in ``time_unit``) or
    as ns timestamps from a datetime origin, headers and units per channel."""

    channels: list[str]
    data: dict[str, np.ndarray]
    t_rel: np.ndarray
    t_num: np.ndarray | None
    time_origin: float | datetime
    time_unit: str
    columns: dict[str, str]
    units: dict[str, str]

    @property
    def stamped(self) -> bool:
        return isinstance(self.time_origin, datetime)

    def stamps_ns(self) -> np.ndarray:
        """The timestamps (datetime64[ns], zone dropped)."""
        assert isinstance(self.time_origin, datetime)
        base = np.datetime64(self.time_origin.replace(tzinfo=None), "ns")
        return base + np.rint(self.t_rel * 1e9).astype("timedelta64[ns]")


def _write_csv(p: Path, ex: _Export, num: Callable[[float], str], delimiter: str,
               units_in_header: bool) -> None:
    def head(c: str) -> str:
        h = ex.columns.get(c, c)
        unit = None if (c == "time" and ex.stamped) else ex.units.get(c)
        return f"{h} [{unit}]" if unit and units_in_header else h

    if ex.stamped:
        ns = ex.stamps_ns()
        suffix = "Z" if ex.time_origin.tzinfo is not None else ""  # type: ignore[union-attr]
        whole_ms = bool(np.all(ns.astype(np.int64) % 1_000_000 == 0))
        t_text = [s + suffix for s in np.datetime_as_string(ns, unit="ms" if whole_ms else "us")]
    else:
        t_text = [num(x) for x in ex.t_num]  # type: ignore[union-attr]
    with p.open("w", newline="") as f:
        w = csv.writer(f, delimiter=delimiter)
        w.writerow([head("time")] + [head(c) for c in ex.channels])
        cols = [ex.data[c] for c in ex.channels]
        for i in range(ex.t_rel.size):
            w.writerow([t_text[i]] + [num(col[i]) for col in cols])


def _write_las(p: Path, ex: _Export, record: Record, digits: int | None) -> None:
    import lasio

    if ex.stamped:
        raise ValueError("LAS needs a numeric time index: give time_origin in seconds")
    las = lasio.LASFile()
    las.well["WELL"].value = str(record.meta.get("well", {}).get("name", ""))
    las.append_curve(ex.columns.get("time", "TIME"), ex.t_num, unit=ex.time_unit, descr="time")
    null = float(las.well["NULL"].value)  # a missing value is written as the file's NULL
    for c in ex.channels:
        las.append_curve(ex.columns.get(c, c.upper()), np.where(np.isnan(ex.data[c]), null,
                                                                 ex.data[c]),
                         unit=ex.units.get(c, si_unit(c)), descr=c)
    with p.open("w") as f:
        las.write(f, version=2.0, fmt="%.17g" if digits is None else f"%.{digits}g")


def _write_parquet(p: Path, ex: _Export) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    fields, arrays = [], []
    name = ex.columns.get("time", "time")
    if ex.stamped:
        tz = "UTC" if ex.time_origin.tzinfo is not None else None  # type: ignore[union-attr]
        fields.append(pa.field(name, pa.timestamp("ns", tz=tz)))
        arrays.append(pa.array(ex.stamps_ns().astype(np.int64), type=pa.timestamp("ns", tz=tz)))
    else:
        fields.append(pa.field(name, pa.float64(), metadata={"unit": ex.time_unit}))
        arrays.append(pa.array(ex.t_num))
    for c in ex.channels:
        fields.append(pa.field(ex.columns.get(c, c), pa.float64(),
                               metadata={"unit": ex.units.get(c, si_unit(c))}))
        arrays.append(pa.array(ex.data[c]))
    pq.write_table(pa.Table.from_arrays(arrays, schema=pa.schema(fields)), str(p))


def write_rig_data(path: str | os.PathLike, record: Record, *,
                   columns: Mapping[str, str] | None = None,
                   units: Mapping[str, str] | None = None,
                   time_origin: float | datetime = 0.0,
                   omit: Sequence[tuple[float, float]] = (),
                   digits: int | None = None,
                   delimiter: str = ",",
                   units_in_header: bool = True) -> Path:
    """Write a record as a rig file (CSV, LAS or Parquet by the suffix of ``path``).

    Parameters
    ----------
    columns : mapping, optional
        Channel -> header (LAS: the curve mnemonic); default the channel names.
    units : mapping, optional
        Channel -> unit to write in (pint), e.g. ``{"omega_td": "rpm", "tau_m": "kft*lbf"}``;
        default SI. CSV puts them in the header (``TD_RPM [rpm]``) unless
        ``units_in_header`` is False; LAS in the curve's unit, Parquet in the field's ``unit``
        metadata.
    time_origin : float or datetime
        Added to the record's time: seconds (a number), or a datetime, written as ISO 8601
        timestamps (CSV) or a timestamp column (Parquet; LAS needs a number).
    omit : sequence of (t0, t1)
        Leave out the samples with t0 <= time < t1 (record time [s]): gaps.
    digits : int, optional
        Significant digits of the numbers (CSV and LAS); default all (exact round trip).

    The record's channels are written, the depth channels (``bit_depth``, ``hole_depth``)
    too when it has them.
    """
    p = Path(path)
    fmt = FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise ValueError(f"{p}: unknown rig-file suffix; use one of {sorted(FORMATS)}")
    columns, units = dict(columns or {}), dict(units or {})
    keep = np.ones(record.time.size, dtype=bool)
    for a, b in omit:
        keep &= ~((record.time >= a) & (record.time < b))
    chans = [c for c in CHANNELS[1:] if getattr(record, c) is not None]
    data = {c: np.asarray(getattr(record, c), float)[keep]
            / si_factor(units.get(c, si_unit(c)), si_unit(c), c) for c in chans}
    t_rel = np.asarray(record.time, float)[keep]
    t_unit = units.get("time", "s")
    if isinstance(time_origin, datetime) and "time" in units:
        raise ValueError("a datetime time_origin writes timestamps, which take no unit")
    t_num = (None if isinstance(time_origin, datetime)
             else (t_rel + float(time_origin)) / si_factor(t_unit, "s", "time"))
    ex = _Export(chans, data, t_rel, t_num, time_origin, t_unit, columns, units)
    p.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "csv":
        num = (lambda x: repr(float(x))) if digits is None else (lambda x: f"{x:.{digits}g}")
        _write_csv(p, ex, num, delimiter, units_in_header)
    elif fmt == "las":
        _write_las(p, ex, record, digits)
    else:
        _write_parquet(p, ex)
    return p


__all__ = ["write_rig_data"]
