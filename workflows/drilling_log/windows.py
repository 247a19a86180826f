"""The windows of a drilling log where the string rotates off bottom, and what kind each is.

A rig's log alternates drilling on bottom (bit depth = hole depth), connections (rotation
stopped) and rotation off bottom after a connection (a start-up from rest) or before one.
:func:`find_windows` finds, in one continuous piece of the log:

- off bottom: the bit more than ``off_bottom`` [m] above the hole bottom (hole depth minus
  bit depth; :data:`OFF_BOTTOM_M` by default, a pick-up is a few metres, the depth channels'
  resolution a few centimetres);
- rotating: the top-drive speed (1 s moving median) above :data:`MOVING_RPM`; at rest below
  :data:`REST_RPM`;
- each run of rotation off bottom is a window where the bit stays within :data:`STILL_M`
  of one depth, at most :data:`MAX_WINDOW_S` long. A run that
  starts from rest (at least :data:`MIN_REST_S` at rest just before it, off bottom) is a
  ``startup``: its window begins :data:`LEAD_S` before the motion, at rest. The others are
  ``steady`` or ``stickslip`` by the motor torque's largest oscillation
  (:func:`estimators.regime.torque_oscillation`, 5% of the mean).

Every window is kept, with why it cannot be used when it cannot (shorter than
:data:`MIN_WINDOW_S`, the bit moving by more than :data:`MAX_DEPTH_CHANGE_M`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from estimators.regime import torque_oscillation
from harness.record import Record
from harness.units import RPM

#: The bit is off bottom when it is this far above the hole bottom [m].
OFF_BOTTOM_M = 1.0
#: Rotating above, at rest below these top-drive speeds [rpm].
MOVING_RPM = 10.0
REST_RPM = 3.0
#: A start-up: at least this long at rest before the motion [s]; its window starts this much
#: before the motion [s].
MIN_REST_S = 3.0
LEAD_S = 5.0
#: The acceleration from rest to rotation takes at most this long [s].
RAMP_S = 3.0
#: A window ends END_MARGIN_S [s] before the speed (1 s median) last lies within this share
#: of its median level [-].
SPEED_BAND = 0.05
END_MARGIN_S = 1.0
#: Window lengths [s].
MIN_WINDOW_S = 40.0
MAX_WINDOW_S = 180.0
#: The bit may move this much in a window [m].
MAX_DEPTH_CHANGE_M = 1.0
#: A window keeps to where the bit is within this of its depth (the pick-up before it, the
#: lowering to tag bottom after it are left out) [m].
STILL_M = 0.25


@dataclass
class LogWindow:
    """One window of rotation off bottom.

    Attributes
    ----------
    piece : int
        The continuous piece of the log it lies in.
    t_start, t_end : float
        Seconds from the log's first sample.
    kind : str
        ``"startup"``, ``"steady"`` or ``"stickslip"``.
    bit_depth : float
        Median bit depth over the window [m].
    set_point : float
        Median top-drive speed over its second half [rad/s].
    problem : str
        Why it cannot be used ("" when it can).
    record : Record or None
        The window as a record (time from 0; the log's metadata), when it can be used.
    """

    piece: int
    t_start: float
    t_end: float
    kind: str
    bit_depth: float
    set_point: float
    problem: str = ""
    record: Record | None = None

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start


def _moving_median(x: np.ndarray, n: int) -> np.ndarray:
    from scipy.ndimage import median_filter

    return median_filter(np.asarray(x, dtype=float), size=max(1, n), mode="nearest")


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of every run of True."""
    edges = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def cut(record: Record, i0: int, i1: int) -> Record:
    """Samples i0..i1 of a record, its time from 0 (metadata as it is)."""
    from dataclasses import replace

    sl = slice(i0, i1 + 1)
    fields = {c: getattr(record, c)[sl] if getattr(record, c) is not None else None
              for c in ("tau_m", "omega_td", "tau_surface", "bit_depth", "hole_depth")}
    return replace(record, time=record.time[sl] - record.time[i0], **fields)


def _kind(record: Record, i0: int, i1: int, startup: bool) -> str:
    if startup:
        return "startup"
    part = cut(record, i0, i1)
    osc = torque_oscillation(part.time, part.tau_m, min(10.0, 0.25 * part.duration))
    return "steady" if osc.steady else "stickslip"


def _window(record: Record, piece: int, offset: float, i0: int, i1: int, startup: bool,
            bit: np.ndarray) -> LogWindow:
    t = record.time
    depth = float(np.nanmedian(bit[i0:i1 + 1]))
    w = record.omega_td[i0:i1 + 1]
    w_late = float(np.median(w[w.size // 2:])) if w.size else 0.0
    win = LogWindow(piece, offset + float(t[i0]), offset + float(t[i1]),
                    _kind(record, i0, i1, startup), depth, w_late)
    moved = float(np.nanmax(bit[i0:i1 + 1]) - np.nanmin(bit[i0:i1 + 1]))
    if win.duration < MIN_WINDOW_S:
        win.problem = (f"too short: {win.duration:.0f} s off bottom rotating; the estimators need "
                       f"{MIN_WINDOW_S:g} s")
    elif moved > MAX_DEPTH_CHANGE_M:
        win.problem = (f"the bit moves by {moved:.1f} m in the window (at most "
                       f"{MAX_DEPTH_CHANGE_M:g} m: one depth per window)")
    else:
        win.record = cut(record, i0, i1)
    return win


def find_windows(record: Record, piece: int = 0, offset: float = 0.0,
                 off_bottom: float = OFF_BOTTOM_M, bit_depth: float | None = None
                 ) -> list[LogWindow]:
    """The windows of rotation off bottom in one continuous piece of a log (module docstring).

    Parameters
    ----------
    record : Record
        The piece: omega_td, tau_m, and bit_depth and hole_depth [m] unless ``bit_depth`` is
        given.
    piece : int
        Its index in the log (reported).
    offset : float
        Its first sample's time from the log's first sample [s].
    off_bottom : float
        The bit is off bottom when hole depth - bit depth exceeds this [m].
    bit_depth : float, optional
        A constant bit depth [m] for a log known to be at one depth without depth channels;
        every rotation is then taken as off bottom (the log says nothing of the hole).
    """
    fs = float(record.sample_rate)
    speed = _moving_median(record.omega_td, int(round(fs)))
    n = record.time.size
    if bit_depth is not None:
        bit = np.full(n, float(bit_depth))
        off = np.ones(n, dtype=bool)
    else:
        assert record.bit_depth is not None and record.hole_depth is not None
        bit = np.asarray(record.bit_depth, dtype=float)
        off = np.asarray(record.hole_depth, dtype=float) - bit > off_bottom
    # at rest: the 1 s median below REST_RPM (the speed channel's noise at rest stays in it,
    # a sample's now and then above it does not make rotation)
    rest = _moving_median(record.omega_td, int(round(3 * fs))) < REST_RPM * RPM
    out: list[LogWindow] = []
    for a, b in _runs(off & (speed > MOVING_RPM * RPM)):
        lead = int(round(LEAD_S * fs))
        need = int(round(MIN_REST_S * fs))
        # the last sample at rest before the run (the acceleration from rest to the moving
        # threshold takes up to RAMP_S) and enough rest, off bottom, before it
        still = np.flatnonzero(rest[:a])
        j = int(still[-1]) if still.size else -1
        before = slice(max(0, j - need + 1), j + 1)
        startup = (j >= need - 1 and a - j <= RAMP_S * fs
                   and bool(np.all(rest[before] & off[before])))
        i0 = max(0, j - lead) if startup else a
        while startup and i0 < j and not (rest[i0] and off[i0]):
            i0 += 1
        i0, i1 = _still_bit(bit, i0, b, startup)
        i1 = _steady_end(speed, i0, i1, fs)
        i1 = min(i1, i0 + int(round(MAX_WINDOW_S * fs)))
        out.append(_window(record, piece, offset, i0, i1, startup, bit))
    return out


def _steady_end(speed: np.ndarray, i0: int, i1: int, fs: float) -> int:
    """The window's end: :data:`END_MARGIN_S` before the speed last lies within
    :data:`SPEED_BAND` of its level (a stop or a new set-point: the motor torque holds the top
    drive's J*d(omega)/dt from the first moment the speed starts to change)."""
    level = float(np.median(speed[i0:i1 + 1]))
    inside = np.flatnonzero(np.abs(speed[i0:i1 + 1] - level) <= SPEED_BAND * level)
    if not inside.size:
        return i1
    return max(i0, i0 + int(inside[-1]) - int(round(END_MARGIN_S * fs)))


def _still_bit(bit: np.ndarray, i0: int, i1: int, startup: bool) -> tuple[int, int]:
    """The part of a run where the bit stays at one depth: a start-up keeps the depth it
    starts at (the bit lowered to tag bottom ends it); other rotation starts once a pick-up
    has lifted the bit to where it stays (the run's median depth)."""
    ref = float(bit[i0]) if startup else float(np.nanmedian(bit[i0:i1 + 1]))
    near = np.abs(bit[i0:i1 + 1] - ref) <= STILL_M
    if not startup:
        first = int(np.argmax(near))
        i0 += first
        near = near[first:]
    far = np.flatnonzero(~near)
    return i0, (i0 + int(far[0]) - 1 if far.size else i1)


def depth_channels_missing(records: Sequence[Record]) -> list[str]:
    """The depth channels a log lacks (every piece carries the same channels)."""
    rec = records[0]
    return [c for c in ("bit_depth", "hole_depth") if getattr(rec, c, None) is None]


__all__ = ["LEAD_S", "LogWindow", "MAX_WINDOW_S", "MIN_WINDOW_S", "MOVING_RPM", "OFF_BOTTOM_M",
           "REST_RPM", "cut", "depth_channels_missing", "find_windows"]
