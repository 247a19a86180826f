"""A drilling log written as a rig's EDR export: a CSV in field units and its truth as JSON.

:func:`write_log_csv` writes a :class:`~harness.log_simulation.DrillingLog` with pyarrow's CSV
writer (a 6-hour log at 10 Hz, 216 000 rows, in well under a second):

======================  ============  ===================================================
column                  unit          values
======================  ============  ===================================================
``Time``                              ISO 8601 without a zone, milliseconds
                                      (``2026-03-14T06:00:00.100``), or with
                                      ``time_format="edr"`` the common EDR form without zero
                                      padding of month, day and hour
                                      (``2026-3-14 6:00:00.1``)
``Bit Depth [ft]``      ft            0.1 ft steps (as EDRs write depth)
``Hole Depth [ft]``     ft            0.1 ft steps
``Surface RPM [rpm]``   rpm           2 decimals
``TD Torque [kft*lbf]`` kft*lbf       3 decimals (1.36 N*m); the top drive's torque (no sub)
======================  ============  ===================================================

The truth goes beside it (:func:`truth_path`: ``drilling_log.csv`` ->
``drilling_log.truth.json``): the format name, what the CSV holds (columns, units, time
format, first timestamp) and :meth:`harness.log_simulation.LogTruth.to_dict` with the well
file's path relative to the CSV's folder; :func:`read_log_truth` reads it back (the path made
absolute again).
"""

from __future__ import annotations

import json
import os
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from .log_simulation import DrillingLog, LogTruth
from .units import si_factor

#: Channel -> CSV header (the unit is appended in brackets).
CSV_COLUMNS = {"time": "Time", "bit_depth": "Bit Depth", "hole_depth": "Hole Depth",
               "omega_td": "Surface RPM", "tau_m": "TD Torque"}
#: Channel -> the field unit written.
CSV_UNITS = {"bit_depth": "ft", "hole_depth": "ft", "omega_td": "rpm", "tau_m": "kft*lbf"}
#: Channel -> decimals written (in the field unit).
CSV_DECIMALS = {"bit_depth": 1, "hole_depth": 1, "omega_td": 2, "tau_m": 3}
#: The SI unit of each channel of a DrillingLog.
SI_UNITS = {"bit_depth": "m", "hole_depth": "m", "omega_td": "rad/s", "tau_m": "N*m"}
TIME_FORMATS = ("iso", "edr")
TRUTH_FORMAT = "drillstring-log-truth/1"


def truth_path(csv_path: str | os.PathLike) -> Path:
    """Where the truth of a log CSV goes: the same name with ``.truth.json``."""
    p = Path(csv_path)
    return p.with_name(p.stem + ".truth.json")


def header(channel: str) -> str:
    """The CSV header of a channel (``Bit Depth [ft]``; ``Time`` has no unit)."""
    unit = CSV_UNITS.get(channel)
    return f"{CSV_COLUMNS[channel]} [{unit}]" if unit else CSV_COLUMNS[channel]


def _milliseconds(start: datetime, seconds: np.ndarray) -> np.ndarray:
    base = np.datetime64(start.replace(tzinfo=None), "ms")
    return base + np.rint(np.asarray(seconds) * 1e3).astype("timedelta64[ms]")


def timestamps(start: datetime, seconds: np.ndarray, time_format: str = "iso") -> Any:
    """Text timestamps of ``start`` plus ``seconds`` [s] (module docstring's two forms), as a
    pyarrow string array.

    ``"edr"`` writes tenths when every sample falls on a tenth, else milliseconds.
    """
    import pyarrow as pa
    import pyarrow.compute as pc

    if time_format not in TIME_FORMATS:
        raise ValueError(f"time_format = {time_format!r}: choose from {TIME_FORMATS}")
    ms = _milliseconds(start, seconds)
    if time_format == "iso":
        return pa.array(np.datetime_as_string(ms, unit="ms"))
    day = ms.astype("datetime64[D]")
    month = ms.astype("datetime64[M]")
    of_day = (ms - day).astype(np.int64)  # ms since midnight
    tenths = bool(np.all(of_day % 100 == 0))

    def text(values: np.ndarray, width: int = 0) -> Any:
        out = pc.cast(pa.array(values.astype(np.int64)), pa.string())
        return pc.utf8_lpad(out, width, "0") if width else out

    fraction = text(of_day % 1000 // 100) if tenths else text(of_day % 1000, 3)
    date = pc.binary_join_element_wise(
        text(ms.astype("datetime64[Y]").astype(np.int64) + 1970),
        text(month.astype(np.int64) % 12 + 1),
        text((day - month.astype("datetime64[D]")).astype(np.int64) + 1), "-")
    clock = pc.binary_join_element_wise(text(of_day // 3_600_000),
                                        text(of_day // 60_000 % 60, 2),
                                        text(of_day // 1000 % 60, 2), ":")
    return pc.binary_join_element_wise(
        pc.binary_join_element_wise(date, clock, " "), fraction, ".")


def field_values(log: DrillingLog, channel: str) -> np.ndarray:
    """A channel in its field unit, rounded to :data:`CSV_DECIMALS` (-0.0 written as 0)."""
    factor = si_factor(CSV_UNITS[channel], SI_UNITS[channel], channel)
    return np.round(log.channel(channel) / factor, CSV_DECIMALS[channel]) + 0.0


def truth_document(log: DrillingLog, csv_path: Path, time_format: str) -> dict[str, Any]:
    """The truth JSON of a log written to ``csv_path``; the well file's path is relative to
    the folder of the CSV (so a committed log does not name the machine that made it)."""
    truth = log.truth.to_dict()
    well_file = truth["plan"]["well_file"]
    truth["plan"] = {**truth["plan"],
                     "well_file": os.path.relpath(well_file, csv_path.resolve().parent)}
    return {"format": TRUTH_FORMAT,
            "csv": {"file": csv_path.name, "columns": {c: header(c) for c in CSV_COLUMNS},
                    "units": CSV_UNITS, "time_format": time_format,
                    "first_timestamp": log.start_time.isoformat(),
                    "rows": int(log.time.size)},
            **truth}


def write_log_csv(log: DrillingLog, path: str | os.PathLike, *,
                  time_format: str = "iso") -> tuple[Path, Path]:
    """Write ``log`` as an EDR-like CSV and its truth beside it; returns (csv, truth) paths."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    columns = {header("time"): timestamps(log.start_time, log.time, time_format)}
    columns.update({header(c): pa.array(field_values(log, c)) for c in CSV_UNITS})
    pacsv.write_csv(pa.table(columns), str(p),
                    pacsv.WriteOptions(quoting_style="none", quoting_header="none"))
    t = truth_path(p)
    t.write_text(json.dumps(truth_document(log, p, time_format), indent=1) + "\n")
    return p, t


def read_log_truth(path: str | os.PathLike) -> LogTruth:
    """The :class:`~harness.log_simulation.LogTruth` of a truth JSON (or of its CSV's path)."""
    p = Path(path)
    if p.suffix.lower() == ".csv":
        p = truth_path(p)
    data = json.loads(p.read_text())
    if data.get("format") != TRUTH_FORMAT:
        raise ValueError(f"{p}: not a drilling-log truth file (format {data.get('format')!r}, "
                         f"expected {TRUTH_FORMAT!r})")
    plan = data["plan"]
    data["plan"] = {**plan, "well_file": str((p.resolve().parent / plan["well_file"]).resolve())}
    return LogTruth.from_dict(data)


__all__ = ["CSV_COLUMNS", "CSV_DECIMALS", "CSV_UNITS", "SI_UNITS", "TIME_FORMATS",
           "TRUTH_FORMAT", "field_values", "header", "read_log_truth", "timestamps",
           "truth_document", "truth_path", "write_log_csv"]
