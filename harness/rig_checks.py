"""Checks of rig data's values (:mod:`harness.rig_data`): null values, frozen channels.

- **Null values**: a LAS file's ``NULL`` (typically -999.25) and the -999.25 and -9999 that
  exports write for "no reading" (:data:`NULL_NUMBERS`) are missing values, not numbers.
- **Frozen channels**: a logger that stops reading a channel often repeats its last value. A
  run of one exact value in ``omega_td``, ``tau_m`` or ``tau_surface`` that lasts longer than
  ``max_frozen`` seconds while another channel moves is read as missing after its first
  sample, unless the run is at exactly 0 (a stopped top drive reads 0), or the channel repeats
  its value in more than a tenth of its other steps (:data:`FROZEN_CHANGING_SHARE`: a coarse or
  held channel, whose repeats are its nature, not a fault).
"""

from __future__ import annotations

import numpy as np

from .rig_report import FrozenRun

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


__all__ = ["FROZEN", "FROZEN_CHANGING_SHARE", "FROZEN_CHANNELS", "MAX_FROZEN", "NAN", "NULL",
           "NULL_NUMBERS", "OK", "frozen_runs", "null_mask"]
