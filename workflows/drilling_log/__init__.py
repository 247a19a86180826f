"""A friction log from a rig's drilling log (``python -m harness log DATA --well WELL.toml``).

:func:`run_log` reads the log (:func:`harness.rig_data.read_rig_segments`, bridging dropouts up
to :data:`LOG_BRIDGE_S`), finds the windows of rotation off bottom (:mod:`.windows`), fits
the speed-dependent drag where two speeds meet at one depth (:mod:`.drag`), estimates each
window at its own bit depth with the methods of its kind (:mod:`.estimate`), fits the trend
of mu_k and mu_s with depth (:mod:`.trend`) and writes the friction log, its JSON and its
figures (:mod:`.outputs`). How it works and what it achieves: docs/drilling-log.md.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from datetime import datetime, timedelta
from pathlib import Path
from typing import Callable, Mapping

from harness.cluster import ComputeOptions
from harness.rig_data import RigData, RigDataError, read_rig_segments
from harness.well_file import WellFile

from .drag import DragFit, fit_drag
from .estimate import WindowResult, estimate_windows
from .trend import Trend, fit_trend
from .windows import OFF_BOTTOM_M, LogWindow, depth_channels_missing, find_windows

#: Dropouts bridged by linear interpolation inside a log [s] (longer ones split it).
LOG_BRIDGE_S = 5.0
#: Fewer windows than this are estimated in this process (a dask cluster costs seconds).
SERIAL_BELOW = 4


@dataclass(frozen=True)
class LogConfig:
    """How :func:`run_log` reads and cuts the log.

    Attributes
    ----------
    off_bottom : float
        The bit is off bottom when it is this far above the hole bottom [m].
    bit_depth : float or None
        A constant bit depth [m] for a log without depth channels (every rotation is then
        taken as off bottom).
    max_bridge : float
        Longest dropout bridged [s].
    sample_rate : float or None
        Resample the log to this rate [Hz].
    """

    off_bottom: float = OFF_BOTTOM_M
    bit_depth: float | None = None
    max_bridge: float = LOG_BRIDGE_S
    sample_rate: float | None = None


@dataclass
class FrictionLog:
    """What :func:`run_log` found and estimated.

    Attributes
    ----------
    rig : RigData
        The log as read.
    windows : list of LogWindow
    results : list of WindowResult
        One per window, in time order.
    drag : list of DragFit
        The groups where the damping could be fitted, used or not.
    trends : dict
        ``mu_k``/``mu_s`` -> :class:`Trend` (absent with too few windows).
    origin : datetime or None
        The log's first sample as a time stamp, when the log has one.
    """

    rig: RigData
    windows: list[LogWindow]
    results: list[WindowResult]
    drag: list[DragFit] = field(default_factory=list)
    trends: dict[str, Trend] = field(default_factory=dict)
    origin: datetime | None = None

    def start_time(self, t: float) -> str:
        """ISO 8601 of ``t`` seconds after the log's first sample ("" without a time stamp)."""
        if self.origin is None:
            return ""
        return (self.origin + timedelta(seconds=t)).isoformat(timespec="milliseconds")

    def damping_sentence(self) -> str:
        used = [f.note for f in self.drag if f.used]
        why = "; ".join(f.note for f in self.drag if not f.used)
        assumed = f"the damping is assumed (k_t {self.rig.well.k_t:g} 1/s, the well file's)"
        if used:
            return "; ".join(used) + (f"; elsewhere {assumed}: {why}" if why else
                                      f"; elsewhere {assumed}")
        return f"{assumed}: " + (why or "the log has no settled off-bottom rotation at two "
                                        "speeds at one depth")


def _origin(rig: RigData) -> datetime | None:
    stamp = getattr(rig.report.time, "origin", None)
    if not stamp:
        return None
    try:
        return datetime.fromisoformat(str(stamp).replace("Z", "+00:00"))
    except ValueError:
        return None


def _windows(rig: RigData, cfg: LogConfig) -> list[LogWindow]:
    missing = depth_channels_missing(rig.segments)
    if missing and cfg.bit_depth is None:
        raise RigDataError(
            f"{rig.report.file}: the log has no {' and no '.join(missing)} column; the friction "
            "log finds the windows off bottom from the bit and hole depths (give their "
            "columns with columns['bit_depth'] and columns['hole_depth'], or a constant "
            "bit_depth for a log known to be at one depth)")
    out: list[LogWindow] = []
    for k, rec in enumerate(rig.segments):
        offset = float(rec.meta.get("segment", {}).get("start_s", 0.0))
        out += find_windows(rec, k, offset, cfg.off_bottom, cfg.bit_depth)
    return out


def _trends(results: list[WindowResult]) -> dict[str, Trend]:
    out = {}
    for p in ("mu_k", "mu_s"):
        got = [r for r in results if r.values.get(p) is not None]
        trend = fit_trend(p, [r.window.bit_depth for r in got], [r.values[p] for r in got],
                          [r.intervals[p] for r in got])
        if trend is not None:
            out[p] = trend
    return out


def run_log(path: str | os.PathLike, well: WellFile, columns: Mapping[str, str] | None = None,
            units: Mapping[str, str] | None = None, cfg: LogConfig = LogConfig(), *,
            compute: ComputeOptions = ComputeOptions(workers=0),
            progress: Callable[[int], Callable[[int], None] | None] | None = None) -> FrictionLog:
    """Read a drilling log and estimate every window (module docstring).

    ``progress(n_windows)`` returns a callback called once per window estimated (or None).
    ``compute``: where the windows are estimated; without workers or a scheduler given, in
    this process below :data:`SERIAL_BELOW` windows, else on a local dask cluster.

    Raises
    ------
    RigDataError
        The log cannot be read, or has neither depth channels nor ``cfg.bit_depth``.
    """
    rig = read_rig_segments(path, well, columns, units, sample_rate=cfg.sample_rate,
                            max_bridge=cfg.max_bridge)
    windows = _windows(rig, cfg)
    fits, damping = fit_drag(windows, well)
    usable = sum(1 for w in windows if w.record is not None)
    if compute.workers is None and compute.scheduler is None and usable < SERIAL_BELOW:
        compute = replace(compute, workers=0)
    tick = progress(usable) if progress else None
    results = estimate_windows(windows, well, damping, compute, tick)
    return FrictionLog(rig, windows, results, fits, _trends(results), _origin(rig))


__all__ = ["FrictionLog", "LOG_BRIDGE_S", "LogConfig", "run_log"]
