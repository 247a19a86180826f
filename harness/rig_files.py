"""Rig files both ways: a CSV, LAS 2.0 or Parquet file as a :class:`Table` of columns, and a
:class:`~harness.record.Record` written as such a file (:func:`write_rig_data`).

The reader (:mod:`harness.rig_data`) takes a :class:`Table` from here: its columns as read
(strings from a CSV, numbers from LAS and Parquet, :class:`Timestamps` from a Parquet
timestamp column), the units the file declares and how to name a row in messages.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .model_variables import plant_variable
from .record import Record
from .units import si_factor

#: The channels a rig file may hold, and those it must.
CHANNELS = ("time", "omega_td", "tau_m", "tau_surface")
REQUIRED_CHANNELS = ("time", "omega_td", "tau_m")
#: File formats by suffix.
FORMATS = {".csv": "csv", ".txt": "csv", ".tsv": "csv", ".las": "las", ".parquet": "parquet",
           ".pq": "parquet"}
#: Cells that mean "no value".
NULL_SPELLINGS = {"", "nan", "NaN", "NAN", "NA", "N/A", "null", "NULL", "None", "-"}


class RigDataError(ValueError):
    """Rig data that cannot be used; the message is one line naming the file and the problem."""


def si_unit(channel: str) -> str:
    """The SI unit of a channel (the FMU's declared unit; seconds for time)."""
    return "s" if channel == "time" else str(plant_variable(channel).unit)


# ---------------------------------------------------------------------------------- the files
@dataclass
class Table:
    """A file's columns as read: header -> strings (CSV), numbers (LAS, Parquet) or
    :class:`Timestamps`; the units the file declares per header; how to name a row in messages
    (``row_label`` and the number of the first data row); format notes for the report."""

    columns: dict[str, Any]
    units: dict[str, str]
    format: str
    row_label: str
    first_row: int
    notes: dict[str, Any] = field(default_factory=dict)

    def where(self, i: int) -> str:
        """Data row ``i`` (0-based) as the file numbers it, e.g. ``line 12``."""
        return f"{self.row_label} {self.first_row + i}"


@dataclass
class Timestamps:
    """Absolute times: ns since the epoch (UTC when ``tz`` is set), ``missing`` where none."""

    ns: np.ndarray
    missing: np.ndarray
    tz: str | None

    def __len__(self) -> int:
        return int(self.ns.size)


def _read_csv(path: Path) -> Table:
    text = path.read_text(errors="replace")
    lines = text.splitlines()
    skip = 0
    while skip < len(lines) and (not lines[skip].strip() or lines[skip].lstrip().startswith("#")):
        skip += 1
    if skip == len(lines):
        raise RigDataError(f"{path}: no header row (the file is empty or all comments)")
    sample = "\n".join(lines[skip:skip + 20])
    try:
        dialect = csv.Sniffer().sniff(sample, delimiters=",;\t| ")
        delimiter = dialect.delimiter
    except csv.Error:
        delimiter = ","
    rows = list(csv.reader(lines[skip:], delimiter=delimiter,
                           skipinitialspace=delimiter == " "))
    header = [h.strip() for h in rows[0]]
    data = [r for r in rows[1:] if any(c.strip() for c in r)]
    columns: dict[str, Any] = {h: [] for h in header}
    for n, r in enumerate(data):
        if len(r) != len(header):
            raise RigDataError(f"{path}: line {skip + 2 + n} has {len(r)} fields, the header "
                               f"{len(header)} (delimiter {delimiter!r})")
        for h, v in zip(header, r):
            columns[h].append(v.strip())
    return Table(columns, {}, "csv", "line", skip + 2, {"delimiter": delimiter})


def _read_las(path: Path) -> Table:
    import lasio

    try:
        las = lasio.read(str(path))
    except Exception as exc:  # lasio raises many kinds for a malformed file
        raise RigDataError(f"{path}: not a readable LAS file ({exc})") from None
    columns = {c.mnemonic: np.asarray(c.data, dtype=float) for c in las.curves}
    units = {c.mnemonic: c.unit for c in las.curves if c.unit}
    return Table(columns, units, "las", "data row", 1,
                 {"index_curve": las.curves[0].mnemonic if las.curves else None})


def _read_parquet(path: Path) -> Table:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(str(path))
    except Exception as exc:  # pyarrow.ArrowInvalid and friends
        raise RigDataError(f"{path}: not a readable Parquet file ({exc})") from None
    columns: dict[str, Any] = {}
    units: dict[str, str] = {}
    for f in table.schema:
        col = table.column(f.name)
        if pa.types.is_timestamp(f.type):
            tz = f.type.tz
            ns = col.cast(pa.timestamp("ns", tz=tz)).cast(pa.int64()).to_numpy(zero_copy_only=False)
            mask = col.is_null().to_numpy(zero_copy_only=False)
            columns[f.name] = Timestamps(ns.astype(np.int64), mask, tz)
        elif pa.types.is_integer(f.type) or pa.types.is_floating(f.type):
            columns[f.name] = col.cast(pa.float64()).fill_null(float("nan")).to_numpy(
                zero_copy_only=False)
        else:
            columns[f.name] = [None if v is None else str(v) for v in col.to_pylist()]
        if f.metadata and b"unit" in f.metadata:
            units[f.name] = f.metadata[b"unit"].decode()
    return Table(columns, units, "parquet", "row", 1)


def read_table(path: Path) -> Table:
    """The file's columns (its suffix says the format); RigDataError for an unknown suffix,
    a missing or unreadable file."""
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise RigDataError(f"{path}: unknown file type '{path.suffix}'; give a CSV (.csv, .txt, "
                           f".tsv), LAS (.las) or Parquet (.parquet) file")
    if not path.is_file():
        raise RigDataError(f"{path}: no such file")
    return {"csv": _read_csv, "las": _read_las, "parquet": _read_parquet}[fmt](path)


def column_numbers(values: Any, table: Table, column: str, path: Path) -> np.ndarray:
    """A column as float64 (NaN for the null spellings); RigDataError naming the first cell
    that is not a number."""
    if isinstance(values, np.ndarray):
        return values.astype(float)
    if isinstance(values, Timestamps):
        raise RigDataError(f"{path}: column '{column}' holds timestamps, not numbers")
    out = np.empty(len(values))
    for i, v in enumerate(values):
        if v is None or v in NULL_SPELLINGS:
            out[i] = np.nan
            continue
        try:
            out[i] = float(v)
        except ValueError:
            raise RigDataError(f"{path}: column '{column}' {table.where(i)}: {v!r} is not a "
                               f"number") from None
    return out


def parse_timestamps(values: Sequence[Any], table: Table, column: str,
                     path: Path) -> Timestamps:
    """ISO 8601 strings as :class:`Timestamps` (UTC when they carry a zone); RigDataError
    naming the first that is none, or where zoned and zone-less timestamps mix."""
    ns = np.zeros(len(values), dtype=np.int64)
    missing = np.zeros(len(values), dtype=bool)
    aware: set[bool] = set()
    for i, v in enumerate(values):
        if v is None or v in NULL_SPELLINGS:
            missing[i] = True
            continue
        try:
            d = datetime.fromisoformat(str(v))
        except ValueError:
            raise RigDataError(f"{path}: time column '{column}' {table.where(i)}: {v!r} is "
                               f"neither a number nor an ISO 8601 timestamp") from None
        aware.add(d.tzinfo is not None)
        if len(aware) > 1:
            raise RigDataError(f"{path}: time column '{column}' {table.where(i)}: {v!r} mixes "
                               f"timestamps with and without a time zone")
        if d.tzinfo is not None:
            d = d.astimezone(timezone.utc).replace(tzinfo=None)
        delta = d - datetime(1970, 1, 1)
        ns[i] = (delta.days * 86400 + delta.seconds) * 1_000_000_000 + delta.microseconds * 1000
    return Timestamps(ns, missing, "UTC" if True in aware else None)



# ---------------------------------------------------------------------------------- writing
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
    stamped = isinstance(time_origin, datetime)
    t_unit = units.get("time", "s")
    if stamped and "time" in units:
        raise ValueError("a datetime time_origin writes timestamps, which take no unit")
    t_num = None if stamped else (t_rel + float(time_origin)) / si_factor(t_unit, "s", "time")
    num = (lambda x: repr(float(x))) if digits is None else (lambda x: f"{x:.{digits}g}")
    p.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "csv":
        def head(c: str) -> str:
            h = columns.get(c, c)
            unit = None if (c == "time" and stamped) else units.get(c)
            return f"{h} [{unit}]" if unit and units_in_header else h

        if stamped:
            base = np.datetime64(time_origin.replace(tzinfo=None), "ns")
            ns = base + np.rint(t_rel * 1e9).astype("timedelta64[ns]")
            suffix = "Z" if time_origin.tzinfo is not None else ""
            whole_ms = bool(np.all(ns.astype(np.int64) % 1_000_000 == 0))
            t_text = [s + suffix for s in np.datetime_as_string(ns, unit="ms" if whole_ms else "us")]
        else:
            t_text = [num(x) for x in t_num]
        with p.open("w", newline="") as f:
            w = csv.writer(f, delimiter=delimiter)
            w.writerow([head("time")] + [head(c) for c in chans])
            cols = [data[c] for c in chans]
            for i in range(t_rel.size):
                w.writerow([t_text[i]] + [num(col[i]) for col in cols])
    elif fmt == "las":
        import lasio

        if stamped:
            raise ValueError("LAS needs a numeric time index: give time_origin in seconds")
        las = lasio.LASFile()
        las.well["WELL"].value = str(record.meta.get("well", {}).get("name", ""))
        las.append_curve(columns.get("time", "TIME"), t_num, unit=t_unit, descr="time")
        for c in chans:
            las.append_curve(columns.get(c, c.upper()), data[c], unit=units.get(c, si_unit(c)),
                             descr=c)
        with p.open("w") as f:
            las.write(f, version=2.0, fmt="%.17g" if digits is None else f"%.{digits}g")
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq

        fields, arrays = [], []
        if stamped:
            base = np.datetime64(time_origin.replace(tzinfo=None), "ns")
            ns = base + np.rint(t_rel * 1e9).astype("timedelta64[ns]")
            tz = "UTC" if time_origin.tzinfo is not None else None
            fields.append(pa.field(columns.get("time", "time"), pa.timestamp("ns", tz=tz)))
            arrays.append(pa.array(ns.astype(np.int64), type=pa.timestamp("ns", tz=tz)))
        else:
            fields.append(pa.field(columns.get("time", "time"), pa.float64(),
                                   metadata={"unit": t_unit}))
            arrays.append(pa.array(t_num))
        for c in chans:
            fields.append(pa.field(columns.get(c, c), pa.float64(),
                                   metadata={"unit": units.get(c, si_unit(c))}))
            arrays.append(pa.array(data[c]))
        pq.write_table(pa.Table.from_arrays(arrays, schema=pa.schema(fields)), str(p))
    return p




__all__ = ["CHANNELS", "FORMATS", "NULL_SPELLINGS", "REQUIRED_CHANNELS", "RigDataError", "Table",
           "Timestamps", "column_numbers", "parse_timestamps", "read_table", "si_unit",
           "write_rig_data"]
