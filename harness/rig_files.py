"""Rig files in: a CSV, LAS 2.0 or Parquet file as a :class:`Table` of columns.

The reader (:mod:`harness.rig_data`) takes a :class:`Table` from here: its columns as read
(float64 arrays, :class:`Timestamps`, or arrow string arrays for text that is neither), the
units the file declares, how to name a row in messages, and notes for the report.

CSV goes through pyarrow's columnar reader (:mod:`harness.rig_csv`); ISO 8601 timestamps are
read by arrow or, when arrow cannot (no zero padding, ``2009-7-3 18:04:32``), by
:func:`parse_timestamps`.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .model_variables import plant_variable

#: The channels a rig file may hold, and those it must.
CHANNELS = ("time", "omega_td", "tau_m", "tau_surface", "bit_depth", "hole_depth")
REQUIRED_CHANNELS = ("time", "omega_td", "tau_m")
#: Channels of length (depths), in metres.
LENGTH_CHANNELS = ("bit_depth", "hole_depth")
#: File formats by suffix.
FORMATS = {".csv": "csv", ".txt": "csv", ".tsv": "csv", ".las": "las", ".parquet": "parquet",
           ".pq": "parquet"}
#: Cells that mean "no value".
NULL_SPELLINGS = {"", "nan", "NaN", "NAN", "NA", "N/A", "null", "NULL", "None", "-"}
#: The bytes read to find the header, the delimiter and the decimal mark.
SAMPLE_BYTES = 1 << 16


class RigDataError(ValueError):
    """Rig data that cannot be used; the message is one line naming the file and the problem."""


# ---------------------------------------------------------------------------------- messages
def mention(name: str, key: str | None = None, value: Any = None) -> str:
    """A parameter of :func:`harness.rig_data.read_rig_segments` as the messages name it:
    ``sample_rate = 0.5``, ``columns["time"]``, ``units["tau_m"] = "kft*lbf"`` (strings as JSON)."""
    text = name if key is None else f"{name}[{json.dumps(key)}]"
    if value is None:
        return text
    return f"{text} = {json.dumps(value) if isinstance(value, str) else value}"


_JSON_STRING = r'"((?:[^"\\]|\\.)*)"'
#: The reader's parameters that take one number.
SCALAR_PARAMETERS = ("sample_rate", "max_bridge", "max_frozen")
_MENTION = re.compile(rf"\b(columns|units)\[{_JSON_STRING}\](?: = {_JSON_STRING})?"
                      rf"|\b({'|'.join(SCALAR_PARAMETERS)})\b(?: = ([^\s:;,]+))?")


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


def si_unit(channel: str) -> str:
    """The SI unit of a channel (the FMU's declared unit; seconds for time, metres for the
    depths)."""
    if channel == "time":
        return "s"
    if channel in LENGTH_CHANNELS:
        return "m"
    return str(plant_variable(channel).unit)


@dataclass
class Timestamps:
    """Absolute times: ns since the epoch (UTC when ``tz`` is set), ``missing`` where none."""

    ns: np.ndarray
    missing: np.ndarray
    tz: str | None

    def __len__(self) -> int:
        return int(self.ns.size)


@dataclass
class Table:
    """A file's columns as read.

    Attributes
    ----------
    columns : dict
        Header -> float64 array (LAS), :class:`Timestamps`, or a pyarrow array of numbers
        or of text (what arrow could not read as numbers or timestamps), converted when a
        channel reads it (:func:`column_numbers`). A header that appears more than once holds
        its first column; :attr:`duplicated` counts them.
    units : dict
        Header -> the unit the file declares (LAS curve unit, Parquet ``unit`` metadata).
    format : str
        ``csv``, ``las`` or ``parquet``.
    row_label, first_row : str, int
        How messages name data row 0 (``line 2``, ``data row 1``, ``row 1``).
    rows : int
        Data rows.
    duplicated : dict
        Header -> how many columns carry it, for headers on more than one column.
    null_value : float or None
        The file's own null value (LAS ``NULL``), None when it declares none.
    nan_is_null : bool
        Whether the NaN cells were the file's null value (LAS: lasio reads NULL as NaN).
    notes : dict
        Format details for the report (``delimiter``, ``decimal_point``, ``index_curve``).
    """

    columns: dict[str, Any]
    units: dict[str, str]
    format: str
    row_label: str
    first_row: int
    rows: int
    duplicated: dict[str, int] = field(default_factory=dict)
    null_value: float | None = None
    nan_is_null: bool = False
    notes: dict[str, Any] = field(default_factory=dict)

    def where(self, i: int) -> str:
        """Data row ``i`` (0-based) as the file numbers it, e.g. ``line 12``."""
        return f"{self.row_label} {self.first_row + i}"

    def release(self) -> None:
        """Forget the columns (their memory), once the channels are read from them."""
        self.columns = {h: None for h in self.columns}


# ---------------------------------------------------------------------------------- arrow
def arrow_columns(table: Any) -> tuple[dict[str, Any], dict[str, int]]:
    """An arrow table's columns as :class:`Table` columns, and the duplicated headers."""
    import pyarrow as pa
    import pyarrow.compute as pc

    columns: dict[str, Any] = {}
    counts: dict[str, int] = {}
    for name, col in zip(table.column_names, table.columns):
        counts[name] = counts.get(name, 0) + 1
        if name in columns:
            continue
        t = col.type
        if pa.types.is_timestamp(t):
            ns = col.cast(pa.timestamp("ns", tz=t.tz)).cast(pa.int64())
            columns[name] = Timestamps(ns.fill_null(0).to_numpy().astype(np.int64),
                                       col.is_null().to_numpy(zero_copy_only=False), t.tz)
        elif (pa.types.is_integer(t) or pa.types.is_floating(t) or pa.types.is_null(t)
              or pa.types.is_string(t) or pa.types.is_large_string(t)):
            columns[name] = col  # numbers are converted when a channel reads them
        else:  # dates, times of day, booleans: as the text they were
            columns[name] = pc.cast(col, pa.string())
    return columns, {h: n for h, n in counts.items() if n > 1}


# ---------------------------------------------------------------------------------- LAS, Parquet
def _read_las(path: Path) -> Table:
    import lasio

    try:  # lasio reads the NULL value as NaN (null_policy "strict", its fast engine)
        las = lasio.read(str(path), engine="numpy", null_policy="strict")
    except Exception as exc:  # lasio raises many kinds for a malformed file
        raise RigDataError(f"{path}: not a readable LAS file ({exc})") from None
    columns: dict[str, Any] = {}
    counts: dict[str, int] = {}
    for c in las.curves:
        counts[c.mnemonic] = counts.get(c.mnemonic, 0) + 1
        columns.setdefault(c.mnemonic, np.asarray(c.data, dtype=float))
    units = {c.mnemonic: c.unit for c in las.curves if c.unit}
    null = las.well["NULL"].value if "NULL" in las.well else None
    try:
        null_value = None if null in (None, "") else float(null)
    except (TypeError, ValueError):
        raise RigDataError(f"{path}: the LAS NULL value {null!r} is not a number") from None
    rows = len(las.curves[0].data) if las.curves else 0
    return Table(columns, units, "las", "data row", 1, rows,
                 {h: n for h, n in counts.items() if n > 1}, null_value, null_value is not None,
                 {"index_curve": las.curves[0].mnemonic if las.curves else None})


def _read_parquet(path: Path) -> Table:
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(str(path))
    except Exception as exc:  # pyarrow.ArrowInvalid and friends
        raise RigDataError(f"{path}: not a readable Parquet file ({exc})") from None
    columns, duplicated = arrow_columns(table)
    units = {f.name: f.metadata[b"unit"].decode() for f in table.schema
             if f.metadata and b"unit" in f.metadata}
    return Table(columns, units, "parquet", "row", 1, table.num_rows, duplicated)


def file_format(path: Path) -> tuple[str | None, bool]:
    """(the format its name says, whether the name says gzip): ``.csv.gz`` is a gzipped CSV."""
    suffixes = [x.lower() for x in path.suffixes]
    if len(suffixes) > 1 and suffixes[-1] == ".gz" and FORMATS.get(suffixes[-2]) == "csv":
        return "csv", True
    return FORMATS.get(path.suffix.lower()), False


def read_table(path: Path) -> Table:
    """The file's columns (its suffix says the format); RigDataError for an unknown suffix,
    a missing or unreadable file."""
    fmt, _ = file_format(path)
    if fmt is None:
        raise RigDataError(f"{path}: unknown file type '{path.suffix}'; give a CSV (.csv, .txt, "
                           f".tsv, or one of those gzipped: .csv.gz), LAS (.las) or Parquet "
                           f"(.parquet) file")
    if not path.is_file():
        raise RigDataError(f"{path}: no such file")
    if fmt == "csv":
        from .rig_csv import read_csv  # it builds on this module

        return read_csv(path)
    return {"las": _read_las, "parquet": _read_parquet}[fmt](path)


# ---------------------------------------------------------------------------------- cells
def is_text(values: Any) -> bool:
    """Whether a column is text (an arrow string array), neither numbers nor timestamps."""
    import pyarrow as pa

    return not isinstance(values, (np.ndarray, Timestamps)) and pa.types.is_string(values.type)


def first_text(values: Any) -> str | None:
    """The first cell of a text column that is not a null spelling (None when there is none)."""
    import pyarrow.compute as pc

    valid = values.drop_null()
    if len(valid) == 0:
        return None
    trimmed = pc.utf8_trim_whitespace(valid)
    real = trimmed.filter(pc.invert(pc.is_in(trimmed, value_set=_null_set())))
    return None if len(real) == 0 else str(real[0])


def _null_set() -> Any:
    import pyarrow as pa

    return pa.array(sorted(NULL_SPELLINGS))


def column_numbers(values: Any, table: Table, column: str, path: Path) -> np.ndarray:
    """A column as float64 (NaN for empty cells and the null spellings); RigDataError naming
    the first cell that is not a number."""
    if isinstance(values, np.ndarray):
        return values.astype(float)
    if isinstance(values, Timestamps):
        raise RigDataError(f"{path}: column '{column}' holds timestamps, not numbers")
    import pyarrow as pa
    import pyarrow.compute as pc

    if not is_text(values):  # arrow's numbers; nulls become NaN
        return np.require(values.cast(pa.float64()).to_numpy(), requirements="W")
    cells = pc.utf8_trim_whitespace(values)
    cells = pc.if_else(pc.is_in(cells, value_set=_null_set()), pa.scalar(None, pa.string()),
                       cells)
    if table.notes.get("decimal_point") == ",":
        cells = pc.replace_substring(cells, ",", ".")
    try:
        return np.array(cells.cast(pa.float64()).fill_null(np.nan).to_numpy(), dtype=float)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        pass
    for i, v in enumerate(values.to_pylist()):  # only to name the cell
        try:
            if v is not None and v.strip() not in NULL_SPELLINGS:
                float(v.strip().replace(",", ".") if table.notes.get("decimal_point") == ","
                      else v)
        except ValueError:
            raise RigDataError(f"{path}: column '{column}' {table.where(i)}: {v!r} is not a "
                               f"number") from None
    raise RigDataError(f"{path}: column '{column}' is not numbers")  # arrow and Python disagree


# ISO 8601 date, optional time (1-2 digit fields: rigs write 2009-7-3 18:04:32), fraction, zone
_ISO = (r"^\s*(?P<y>\d{4})-(?P<mo>\d{1,2})-(?P<d>\d{1,2})"
        r"(?:[T ](?P<h>\d{1,2}):(?P<mi>\d{1,2})(?::(?P<s>\d{1,2})(?:[.,](?P<f>\d{1,9}))?)?)?"
        r"\s*(?P<z>Z|[+-]\d{2}(?::?\d{2})?)?\s*$")


def _days_from_civil(y: np.ndarray, m: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Days since 1970-01-01 of proleptic Gregorian dates (H. Hinnant's algorithm)."""
    y = y - (m <= 2)
    era = np.floor_divide(y, 400)
    yoe = y - era * 400
    doy = (153 * (m + np.where(m > 2, -3, 9)) + 2) // 5 + d - 1
    doe = yoe * 365 + yoe // 4 - yoe // 100 + doy
    return era * 146097 + doe - 719468


def _iso_fields(values: Any) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """The ISO 8601 fields of every cell as int64 arrays (0 where absent), which cells match,
    which carry a zone."""
    import pyarrow as pa
    import pyarrow.compute as pc

    parts = pc.extract_regex(pc.fill_null(values, ""), _ISO)
    ok = parts.is_valid().to_numpy(zero_copy_only=False)
    out = {}
    for name in ("y", "mo", "d", "h", "mi", "s"):
        text = pc.struct_field(parts, name)
        text = pc.if_else(pc.equal(text, ""), "0", text)
        out[name] = pc.cast(text, pa.int64()).fill_null(0).to_numpy()
    frac = pc.utf8_rpad(pc.struct_field(parts, "f"), width=9, padding="0")
    out["ns"] = pc.cast(frac, pa.int64()).fill_null(0).to_numpy()
    zone = pc.struct_field(parts, "z").fill_null("")
    sign = pc.if_else(pc.starts_with(zone, "-"), -1, 1).to_numpy(zero_copy_only=False)
    digits = pc.replace_substring_regex(zone, r"[^0-9]", "")
    hh = pc.utf8_slice_codeunits(digits, 0, 2)
    mm = pc.utf8_slice_codeunits(digits, 2, 4)
    to_int = (lambda a: pc.cast(pc.if_else(pc.equal(a, ""), "0", a), pa.int64())
              .fill_null(0).to_numpy())
    out["offset_min"] = sign * (to_int(hh) * 60 + to_int(mm))
    aware = pc.not_equal(zone, "").to_numpy(zero_copy_only=False)
    return out, ok, aware


def parse_timestamps(values: Any, table: Table, column: str, path: Path) -> Timestamps:
    """ISO 8601 text (``2026-03-14T08:00:00.020``, ``2009-7-3 18:04:32``, a ``Z`` or
    ``+01:00`` zone, a date alone) as :class:`Timestamps`, UTC when they carry a zone;
    RigDataError naming the first cell that is none (or an impossible date), or where zoned
    and zone-less timestamps mix."""
    import pyarrow.compute as pc

    missing = pc.is_in(pc.utf8_trim_whitespace(pc.fill_null(values, "")),
                       value_set=_null_set()).to_numpy(zero_copy_only=False)
    f, ok, aware = _iso_fields(values)
    month_days = np.array([31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31])
    valid = (ok & (f["mo"] >= 1) & (f["mo"] <= 12) & (f["d"] >= 1)
             & (f["d"] <= month_days[np.clip(f["mo"], 1, 12) - 1]) & (f["h"] < 24)
             & (f["mi"] < 60) & (f["s"] < 60))
    days = _days_from_civil(f["y"], f["mo"], f["d"])
    leap = (f["y"] % 4 == 0) & ((f["y"] % 100 != 0) | (f["y"] % 400 == 0))
    valid &= ~((f["mo"] == 2) & (f["d"] == 29) & ~leap)
    bad = np.flatnonzero(~valid & ~missing)
    if bad.size:
        i = int(bad[0])
        raise RigDataError(f"{path}: time column '{column}' {table.where(i)}: "
                           f"{values[i].as_py()!r} is neither a number nor an ISO 8601 timestamp")
    kinds = aware[~missing]
    if kinds.size and kinds.min() != kinds.max():
        i = int(np.flatnonzero(~missing & (aware != kinds[0]))[0])
        raise RigDataError(f"{path}: time column '{column}' {table.where(i)}: "
                           f"{values[i].as_py()!r} mixes timestamps with and without a time zone")
    seconds = days * 86400 + f["h"] * 3600 + f["mi"] * 60 + f["s"] - f["offset_min"] * 60
    ns = np.where(missing, 0, seconds * 1_000_000_000 + f["ns"])
    return Timestamps(ns.astype(np.int64), missing, "UTC" if kinds.size and kinds[0] else None)


__all__ = ["CHANNELS", "FORMATS", "LENGTH_CHANNELS", "NULL_SPELLINGS", "REQUIRED_CHANNELS",
           "RigDataError", "SAMPLE_BYTES", "SCALAR_PARAMETERS", "Table", "Timestamps",
           "arrow_columns", "column_numbers", "file_format", "first_text", "is_text", "mention",
           "parse_timestamps", "read_table", "rename_parameters", "si_unit"]
