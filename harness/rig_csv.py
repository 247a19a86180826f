"""CSV rig files (:mod:`harness.rig_files`), through pyarrow's columnar reader.

The delimiter (``,`` ``;`` tab ``|`` or blanks) and the decimal mark are found from the first
64 KiB (:data:`harness.rig_files.SAMPLE_BYTES`); ``#`` comment lines and blank lines above the
header are skipped; a UTF-8 byte-order mark and CRLF line ends are read as they are meant.

What a file holds is checked before it is parsed, from its first bytes (not its name):

- gzip-compressed (``.csv.gz``, or a ``.csv`` that is one): read through gzip, reported;
- a ZIP archive (an Excel ``.xlsx`` workbook), a Parquet file: refused, saying what it is;
- binary data (a NUL byte, or more than :data:`BINARY_SHARE` of control characters among
  the first 64 KiB): refused.
"""

from __future__ import annotations

import csv
import gzip
import io
import re
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from .rig_files import NULL_SPELLINGS, SAMPLE_BYTES, RigDataError, Table, arrow_columns

#: Above this share of control characters (other than tab, CR, LF, FF) the sample is binary.
BINARY_SHARE = 0.05
_MAGIC = {b"PK\x03\x04": "a ZIP archive (an Excel .xlsx workbook?), not CSV text: export the sheet "
                          "as CSV",
          b"PAR1": "a Parquet file, not CSV text: name it .parquet"}


_CANDIDATE_DELIMITERS = (",", ";", "\t", "|")


def _fields(line: str, delimiter: str) -> int:
    if delimiter == " ":
        return len(line.split())
    return len(next(csv.reader([line], delimiter=delimiter)))


def _delimiter(header: str, sample: list[str]) -> str:
    """The delimiter that gives the header more than one field and every sample line as many
    (the most fields wins); whitespace when only that works; else a comma."""
    best, best_n = None, 1
    for d in _CANDIDATE_DELIMITERS:
        n = _fields(header, d)
        if n > best_n and all(_fields(line, d) == n for line in sample):
            best, best_n = d, n
    if best is not None:
        return best
    n = _fields(header, " ")
    if n > 1 and all(_fields(line, " ") == n for line in sample):
        return " "
    return ","


_DECIMAL_COMMA_CELL = r"^\s*[-+]?\d+,\d+(?:[eE][-+]?\d+)?\s*$"
_DECIMAL_POINT_CELL = r"^\s*[-+]?(?:\d+\.\d*|\.\d+)(?:[eE][-+]?\d+)?\s*$"


def _decimal_point(delimiter: str, sample: list[str]) -> str:
    """``,`` when the cells of a file not delimited by commas write numbers as ``1,5`` and
    none as ``1.5``; else ``.``."""
    if delimiter == ",":
        return "."
    cells = [c for line in sample for c in (line.split() if delimiter == " "
                                            else next(csv.reader([line], delimiter=delimiter)))]
    comma = any(re.match(_DECIMAL_COMMA_CELL, c) for c in cells)
    point = any(re.match(_DECIMAL_POINT_CELL, c) for c in cells)
    return "," if comma and not point else "."


@dataclass
class _CsvLayout:
    """Where a CSV's data start (byte offset, line number), its header and dialect."""

    offset: int
    first_line: int
    header: list[str]
    delimiter: str
    decimal_point: str


def _csv_layout(head: bytes, path: Path, whole: bool) -> _CsvLayout:
    """The layout from the file's first bytes (``whole``: they are the whole file)."""
    lines = head.splitlines(keepends=True)
    if not whole and lines:
        lines = lines[:-1]  # the last may be cut off
    texts = [ln.decode("utf-8", errors="replace") for ln in lines]
    if texts and texts[0].startswith("\ufeff"):
        texts[0] = texts[0][1:]  # a UTF-8 byte-order mark
    skip = 0
    while skip < len(texts) and (not texts[skip].strip() or texts[skip].lstrip().startswith("#")):
        skip += 1
    if skip == len(texts):
        raise RigDataError(f"{path}: no header row (the file is empty or all comments)")
    header_line = texts[skip].rstrip("\r\n")
    sample = [t.rstrip("\r\n") for t in texts[skip + 1:skip + 21] if t.strip()]
    delimiter = _delimiter(header_line, sample)
    header = (header_line.split() if delimiter == " "
              else [h.strip() for h in next(csv.reader([header_line], delimiter=delimiter))])
    return _CsvLayout(sum(len(ln) for ln in lines[:skip + 1]), skip + 2, header, delimiter,
                      _decimal_point(delimiter, sample))


def _open(path: Path, gz: bool) -> IO[bytes]:
    return gzip.open(path, "rb") if gz else open(path, "rb")  # type: ignore[return-value]


def _content(path: Path, head: bytes) -> None:
    """RigDataError when the first bytes are not CSV text (module docstring)."""
    for magic, what in _MAGIC.items():
        if head.startswith(magic):
            raise RigDataError(f"{path}: {what}")
    nul = head.find(b"\x00")
    if nul >= 0:
        raise RigDataError(f"{path}: binary data, not CSV text (a NUL byte at byte {nul})")
    control = sum(head.count(bytes([c])) for c in range(32) if c not in (9, 10, 12, 13))
    if head and control > BINARY_SHARE * len(head):
        raise RigDataError(f"{path}: binary data, not CSV text ({control} control characters in "
                           f"its first {len(head)} bytes)")


def _first_bad_row(path: Path, lay: _CsvLayout, gz: bool) -> tuple[int, int]:
    """(line number, fields) of the first data row whose fields do not match the header."""
    with _open(path, gz) as f:
        f.read(lay.offset)
        for k, raw in enumerate(f):
            line = raw.decode("utf-8", errors="replace").rstrip("\r\n")
            if line.strip() and _fields(line, lay.delimiter) != len(lay.header):
                return lay.first_line + k, _fields(line, lay.delimiter)
    return lay.first_line, len(lay.header)  # arrow saw one; unreachable in practice


def _source(path: Path, lay: _CsvLayout, gz: bool) -> Any:
    """The data after the header, as arrow reads them (runs of blanks made one comma)."""
    import pyarrow as pa

    if lay.delimiter == " ":  # arrow splits at one character
        with _open(path, gz) as f:
            f.read(lay.offset)
            text = "\n".join(",".join(ln.split()) for ln in io.TextIOWrapper(f, "utf-8"))
        return io.BytesIO(text.encode())
    source = pa.input_stream(str(path), compression="gzip" if gz else None)
    source.read(lay.offset)
    return source


def read_csv(path: Path) -> Table:
    """A CSV file (gzip-compressed or not) as a :class:`~harness.rig_files.Table`."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    with open(path, "rb") as f:
        gz = f.read(2) == b"\x1f\x8b"
    try:
        with _open(path, gz) as f:
            head = f.read(SAMPLE_BYTES + 1)
    except (OSError, EOFError) as exc:  # a broken gzip stream
        raise RigDataError(f"{path}: not a readable gzip file ({exc})") from None
    _content(path, head[:SAMPLE_BYTES])
    lay = _csv_layout(head[:SAMPLE_BYTES], path, whole=len(head) <= SAMPLE_BYTES)
    bad: list[Any] = []

    def invalid(row: Any) -> str:
        bad.append(row)
        return "skip"

    try:
        table = pacsv.read_csv(
            _source(path, lay, gz), read_options=pacsv.ReadOptions(column_names=lay.header),
            parse_options=pacsv.ParseOptions(
                delimiter="," if lay.delimiter == " " else lay.delimiter,
                invalid_row_handler=invalid),
            convert_options=pacsv.ConvertOptions(
                null_values=sorted(NULL_SPELLINGS), strings_can_be_null=True,
                quoted_strings_can_be_null=True, decimal_point=lay.decimal_point,
                check_utf8=False))
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError, OSError, EOFError) as exc:
        raise RigDataError(f"{path}: not a readable CSV file ({' '.join(str(exc).split())})"
                           ) from None
    if bad:
        line, n = _first_bad_row(path, lay, gz)
        raise RigDataError(f"{path}: line {line} has {n} fields, the header {len(lay.header)} "
                           f"(delimiter {lay.delimiter!r})")
    columns, duplicated = arrow_columns(table)
    return Table(columns, {}, "csv", "line", lay.first_line, table.num_rows, duplicated,
                 notes={"delimiter": lay.delimiter, "decimal_point": lay.decimal_point,
                        "compression": "gzip" if gz else None})

__all__ = ["BINARY_SHARE", "read_csv"]
