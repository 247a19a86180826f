"""Checks of rig data's values (:mod:`harness.rig_data`): null values, frozen channels, dead
channels, the sampling rate, the grid's size.

- **Null values**: a LAS file's ``NULL`` (typically -999.25) and the -999.25 and -9999 that
  exports write for "no reading" (:data:`NULL_NUMBERS`) are missing values, not numbers.
- **Frozen channels**: a logger that stops reading a channel often repeats its last value. A
  run of one exact value in ``omega_td``, ``tau_m`` or ``tau_surface`` that lasts longer than
  ``max_frozen`` seconds while another channel moves is read as missing after its first
  sample, unless the run is at exactly 0 (a stopped top drive reads 0), or the channel repeats
  its value in more than a tenth of its other steps (:data:`FROZEN_CHANGING_SHARE`: a coarse or
  held channel, whose repeats are its nature, not a fault).
- **Dead channels**: ``omega_td``, ``tau_m`` or ``tau_surface`` holding one value in all its
  samples is refused (a dead sensor, or the wrong column).
- **Sampling rate**: the data's (1 / the median step) and ``sample_rate`` must lie within
  [:data:`MIN_SAMPLE_RATE`, :data:`MAX_SAMPLE_RATE`], the rates rig logs have; outside, the
  time is in the wrong unit (ms read as s gives a 0.05 Hz record; Excel's serial days, read as
  seconds, megahertz).
- **Grid size**: the uniform grid's arrays may take at most :data:`GRID_MEMORY_SHARE` of the
  machine's physical memory (:func:`grid_bytes_limit`), checked before they are allocated
  (one timestamp 36 years late asked for 423 GiB).
"""

from __future__ import annotations

import math
import os
from typing import Callable, Mapping

import numpy as np

from .rig_files import RigDataError, mention, si_unit
from .rig_report import UNIT_DEFAULT, ChannelColumn, FrozenRun, TimeAxis

#: Values that mean "no reading" in rig exports (besides a LAS file's own NULL).
NULL_NUMBERS = (-999.25, -9999.0)
#: Default longest run of one exact value taken as data [s].
MAX_FROZEN = 5.0
#: The channels whose long repeats are faults (depths stand still legitimately).
FROZEN_CHANNELS = ("omega_td", "tau_m", "tau_surface")
#: A channel is judged only if it changes in at least this share of its steps outside its runs.
FROZEN_CHANGING_SHARE = 0.9

#: Why a sample is missing (codes in the reader's per-channel reason arrays).
OK, NAN, NULL, FROZEN = 0, 1, 2, 3


def null_mask(raw: np.ndarray, file_null: float | None) -> np.ndarray:
    """Where a column (as the file has it, before unit conversion) holds a null value."""
    nulls = NULL_NUMBERS if file_null is None else NULL_NUMBERS + (float(file_null),)
    return np.isin(raw, np.array(nulls))


def _runs(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last index of every run of at least two equal (finite) consecutive values."""
    same = np.concatenate([[False], v[1:] == v[:-1], [False]])
    edges = np.flatnonzero(np.diff(same.astype(np.int8)))
    return edges[::2], edges[1::2]


def _moves(x: np.ndarray) -> bool:
    finite = x[np.isfinite(x)]
    return finite.size > 1 and bool(np.any(finite != finite[0]))


def frozen_runs(t: np.ndarray, values: dict[str, np.ndarray], units: dict[str, str],
                max_frozen: float) -> list[FrozenRun]:
    """The runs of one channel's value longer than ``max_frozen`` [s] while another channel
    moves (module docstring), in time order.

    Parameters
    ----------
    t : ndarray
        Sample times [s], increasing.
    values : dict
        Channel -> samples (SI; NaN where missing).
    units : dict
        Channel -> its SI unit (for the report).
    """
    out = []
    for c in FROZEN_CHANNELS:
        if c not in values:
            continue
        v = values[c]
        first, last = _runs(v)
        long = (t[last] - t[first] > max_frozen) & (v[first] != 0.0)
        if not long.any():
            continue
        inside = np.zeros(v.size, dtype=bool)
        for a, b in zip(first[long], last[long]):
            inside[a + 1:b + 1] = True
        steps = np.isfinite(v[1:]) & np.isfinite(v[:-1]) & ~inside[1:]
        if steps.any() and np.mean(v[1:][steps] != v[:-1][steps]) < FROZEN_CHANGING_SHARE:
            continue
        for a, b in zip(first[long], last[long]):
            if any(_moves(x[a:b + 1]) for o, x in values.items() if o != c):
                out.append(FrozenRun(c, float(t[a]), float(t[b]), float(v[a]), units[c],
                                     int(b - a)))
    return sorted(out, key=lambda f: (f.start_s, f.channel))


# ---------------------------------------------------------------------------------- limits
#: The slowest rig time logs sample every 10 s [Hz]; slower is a time in the wrong unit.
MIN_SAMPLE_RATE = 0.1
#: No rig logs surface data faster [Hz]; faster is a time in the wrong unit.
MAX_SAMPLE_RATE = 1e4
#: A unitless time in this range whose steps are too short is Excel serial days (1954-2119).
EXCEL_DAYS = (20000.0, 80000.0)
#: The uniform grid's arrays may take at most this share of the machine's physical memory.
GRID_MEMORY_SHARE = 0.25
#: The channels that must move somewhere in the file.
MOVING_CHANNELS = FROZEN_CHANNELS


def physical_memory() -> int | None:
    """The machine's physical memory [bytes] (None where the OS does not say)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def grid_bytes_limit() -> int:
    """The most the grid's arrays may take [bytes]: GRID_MEMORY_SHARE of physical memory
    (4 GiB where the OS does not say how much there is)."""
    total = physical_memory()
    return int(GRID_MEMORY_SHARE * total) if total else 4 << 30


def _size(n: float) -> str:
    for unit, k in (("TiB", 2 ** 40), ("GiB", 2 ** 30), ("MiB", 2 ** 20)):
        if n >= k:
            return f"{n / k:.3g} {unit}"
    return f"{n:.0f} bytes"


def _span(s: float) -> str:
    for unit, k in (("years", 365.25 * 86400), ("days", 86400), ("hours", 3600)):
        if s >= k:
            return f"{s:.3g} s, {s / k:.3g} {unit}"
    return f"{s:.3g} s"


def check_sample_rate(sample_rate: float) -> None:
    """RigDataError when the ``sample_rate`` asked for lies outside the rates of rig logs."""
    if not MIN_SAMPLE_RATE <= sample_rate <= MAX_SAMPLE_RATE:
        raise RigDataError(f"{mention('sample_rate', value=sample_rate)}: outside "
                           f"[{MIN_SAMPLE_RATE:g} Hz, {MAX_SAMPLE_RATE:g} Hz], the rates rig "
                           f"data are logged at")


def check_data_rate(t: np.ndarray, axis: TimeAxis, path: object) -> float:
    """The data's rate, 1 / the median step [Hz]; RigDataError when it lies outside
    [MIN_SAMPLE_RATE, MAX_SAMPLE_RATE], saying what the time column was read as."""
    step = float(np.median(np.diff(t)))
    rate = 1.0 / step
    if MIN_SAMPLE_RATE <= rate <= MAX_SAMPLE_RATE:
        return rate
    read = (f"time column '{axis.header}' read in {axis.unit} ({axis.unit_source})"
            if axis.kind == "numbers" else f"timestamps in '{axis.header}'")
    if rate < MIN_SAMPLE_RATE:
        raise RigDataError(f"{path}: the samples are {step:.3g} s apart ({rate:.3g} Hz), slower "
                           f"than the {MIN_SAMPLE_RATE:g} Hz minimum of rig logs ({read}): is "
                           f"the time in ms? give {mention('units', 'time', 'ms')}")
    excel = (axis.kind == "numbers" and axis.unit_source == UNIT_DEFAULT
             and EXCEL_DAYS[0] <= (axis.origin_s or 0.0) <= EXCEL_DAYS[1])
    if excel:
        day = np.datetime64("1899-12-30") + np.timedelta64(int(axis.origin_s), "D")
        raise RigDataError(f"{path}: time column '{axis.header}' holds Excel serial dates "
                           f"(days since 1899-12-30: {axis.origin_s:g} is {day}); read as "
                           f"seconds its samples are {rate:.3g} Hz apart, above the "
                           f"{MAX_SAMPLE_RATE:g} Hz maximum: export the time as ISO 8601 text, "
                           f"or give {mention('units', 'time', 'day')}")
    raise RigDataError(f"{path}: the samples are {step:.3g} s apart ({rate:.3g} Hz), faster "
                       f"than the {MAX_SAMPLE_RATE:g} Hz maximum of rig logs ({read}): is the "
                       f"time in another unit? give {mention('units', 'time', 'UNIT')}")


def check_grid(t: np.ndarray, rate: float, channels: int, path: object,
               where: Callable[[int], str], sample_rate: float | None) -> None:
    """RigDataError, before anything is allocated, when the uniform grid at ``rate`` [Hz] over
    the times ``t`` [s] would take more than :func:`grid_bytes_limit`, naming why: the time
    jump that makes it long, or ``sample_rate``.

    The grid takes 8 bytes a sample for its time, each of ``channels`` and the records' time.
    """
    n = math.floor(float(t[-1]) * rate) + 1
    need, limit = 8.0 * n * (channels + 2), grid_bytes_limit()
    if need <= limit:
        return
    total = physical_memory()
    of = (f"{GRID_MEMORY_SHARE:g} of this machine's {_size(total)}" if total
          else "the default when the memory is unknown")
    steps = np.diff(t)
    i = int(np.argmax(steps))
    if steps[i] > 0.5 * float(t[-1]):
        cause = (f"the time jumps by {_span(float(steps[i]))} at {where(i + 1)}: a timestamp far "
                 f"off? fix or remove that row")
    elif sample_rate is not None:
        cause = (f"{mention('sample_rate', value=sample_rate)} over the data's "
                 f"{_span(float(t[-1]))}: ask for a lower rate")
    else:
        cause = f"the data last {_span(float(t[-1]))}: cut the file into shorter ones"
    raise RigDataError(f"{path}: the uniform grid at {rate:.6g} Hz would hold {n:.3g} samples "
                       f"({_size(need)}), more than the limit {_size(limit)} ({of}); {cause}")


def check_moving(values: Mapping[str, np.ndarray], columns: Mapping[str, ChannelColumn],
                 path: object) -> None:
    """RigDataError for a channel that must move and holds one value in all its samples."""
    for c in MOVING_CHANNELS:
        if c not in values:
            continue
        v = values[c][np.isfinite(values[c])]
        if v.size > 1 and v.min() == v.max():
            raise RigDataError(
                f"{path}: channel {c} (column '{columns[c].header}') holds one value, "
                f"{v[0]:.6g} {si_unit(c)}, in all its {v.size} samples: a dead sensor or the wrong "
                f"column? map another with {mention('columns', c, 'HEADER')}")


__all__ = ["EXCEL_DAYS", "FROZEN", "FROZEN_CHANGING_SHARE", "FROZEN_CHANNELS", "GRID_MEMORY_SHARE",
           "MAX_FROZEN", "MAX_SAMPLE_RATE", "MIN_SAMPLE_RATE", "MOVING_CHANNELS", "NAN", "NULL",
           "NULL_NUMBERS", "OK", "check_data_rate", "check_grid", "check_moving",
           "check_sample_rate", "frozen_runs", "grid_bytes_limit", "null_mask", "physical_memory"]
