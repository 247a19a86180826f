"""Rig data onto a uniform time grid, and the grid cut at its holes (:mod:`harness.rig_data`).

:func:`to_grid` puts samples at times ``t`` [s] on a uniform grid (kept and snapped when the
data are regular, else linearly interpolated); :func:`split_at_holes` bridges the short holes
and finds the continuous pieces between the long ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .rig_checks import FROZEN, NAN, NULL, OK
from .rig_report import Hole, Sampling

#: Steps within this fraction of the median step are regular.
JITTER_TOLERANCE = 0.01
#: A step longer than this many median steps is a hole.
GAP_STEPS = 1.5


@dataclass
class Grid:
    """Channels on a uniform grid.

    Attributes
    ----------
    time : ndarray
        The grid [s after the file's first sample], ``k / sample_rate``.
    values : dict
        Channel -> values on the grid (SI; NaN where the channel has no sample).
    sampling : Sampling
        The data's step and how they came onto the grid.
    """

    time: np.ndarray
    values: dict[str, np.ndarray]
    sampling: Sampling


@dataclass
class Pieces:
    """The grid's continuous pieces: ``[start, stop)`` grid indices, and every hole."""

    bounds: list[tuple[int, int]]
    holes: list[Hole]


def _nice_rate(step: float, span: float, resolution: float) -> float:
    """1/step to the digits the times allow: 9 significant, fewer when the times' resolution
    [s] over their span [s] leaves the mean step less precise (epoch seconds)."""
    digits = 9 if resolution <= 0 else int(np.clip(np.floor(-np.log10(2 * resolution / span)),
                                                   3, 9))
    return float(f"{1.0 / step:.{digits}g}")


def to_grid(t: np.ndarray, values: dict[str, np.ndarray], sample_rate: float | None,
            resolution: float = 0.0) -> Grid:
    """The uniform grid [s] and every channel on it (NaN where a channel has no sample).

    Data whose samples all lie on the grid are not copied: the grid's values are the arrays
    of ``values`` (bridging holes then fills them in place).

    Parameters
    ----------
    t : ndarray
        Strictly increasing sample times [s], ``t[0] == 0``.
    values : dict
        Channel -> samples at ``t`` (NaN where missing).
    sample_rate : float or None
        The grid's rate [Hz]; None: the data's own.
    resolution : float
        How finely the times tell instants apart [s] (:attr:`TimeAxis.resolution_s`).
    """
    steps = np.diff(t)
    regular = steps[steps <= GAP_STEPS * float(np.median(steps))]
    step = float(np.mean(regular))  # the nominal step: the mean of the steps that are no gaps
    jitter = float(np.max(np.abs(regular - step)) / step)
    rate_in = _nice_rate(step, float(t[-1] - t[0]), resolution)
    uniform = jitter <= JITTER_TOLERANCE
    if uniform and (sample_rate is None or math.isclose(sample_rate, rate_in, rel_tol=1e-9)):
        step_out = 1.0 / rate_in
        k = np.rint(t / step_out).astype(np.int64)
        grid = np.arange(int(k[-1]) + 1) * step_out
        out = {}
        for c, v in values.items():
            if k.size == grid.size:  # no sample missing: the samples are the grid's values
                out[c] = v
                continue
            g = np.full(grid.size, np.nan)
            g[k] = v
            out[c] = g
        return Grid(grid, out, Sampling(step, rate_in, jitter, uniform, rate_in, None,
                                        float(np.max(np.abs(t - k * step_out)))))
    rate = float(sample_rate) if sample_rate is not None else rate_in
    why = "uneven sampling" if not uniform else f"{rate_in:g} Hz data"
    lo, hi = (float(np.min(regular)), float(np.max(regular))) if regular.size else (step, step)
    grid = np.arange(int(math.floor(t[-1] * rate + 1e-9)) + 1) / rate
    out = {}
    for c, v in values.items():
        ok = np.isfinite(v)
        out[c] = np.interp(grid, t[ok], v[ok], left=np.nan, right=np.nan)
    how = (f"resampled from {why} (steps {lo * 1e3:.4g}-{hi * 1e3:.4g} ms, mean "
           f"{step * 1e3:.4g} ms) to {rate:g} Hz by linear interpolation")
    return Grid(grid, out, Sampling(step, rate_in, jitter, uniform, rate, how))


def _holes_of(times: np.ndarray, step: float) -> list[tuple[float, float]]:
    """(last sample before, first sample after) of every step longer than GAP_STEPS*step."""
    d = np.diff(times)
    i = np.flatnonzero(d > GAP_STEPS * step)
    return [(float(times[j]), float(times[j + 1])) for j in i]


#: A hole's cause, by the reason its samples are missing (harness.rig_checks codes).
_CAUSES = {NAN: "NaN in {}", NULL: "null value in {}", FROZEN: "{} frozen"}


def _cause(channel: str, reasons: np.ndarray | None, i0: int, i1: int) -> str:
    """Why ``channel`` misses its samples ``i0:i1``, in words."""
    codes = [NAN] if reasons is None else sorted(set(np.unique(reasons[i0:i1]).tolist()) - {OK})
    return " and ".join(_CAUSES[k].format(channel) for k in (codes or [NAN]))


def _find_holes(t: np.ndarray, values: dict[str, np.ndarray], step_in: float,
                reasons: dict[str, np.ndarray] | None = None
                ) -> dict[tuple[float, float], set[str]]:
    """(last sample before, first sample after) [s] -> causes, of every hole in the data:
    time jumps, and runs of missing samples in a channel (at the ends: one step beyond the
    data); ``reasons`` (channel -> code per sample, harness.rig_checks) name why."""
    holes: dict[tuple[float, float], set[str]] = {}
    for a, b in _holes_of(t, step_in):
        holes.setdefault((a, b), set()).add("time jump")
    for c, v in values.items():
        ok = np.isfinite(v)
        if not ok.any():
            continue
        why = None if reasons is None else reasons.get(c)
        spans = _holes_of(t[ok], step_in)
        if t[ok][0] > t[0]:
            spans.append((float(t[0]) - step_in, float(t[ok][0])))
        if t[ok][-1] < t[-1]:
            spans.append((float(t[ok][-1]), float(t[-1]) + step_in))
        for a, b in spans:
            if "time jump" in holes.get((a, b), ()):
                continue  # the time jump says it
            i0, i1 = int(np.searchsorted(t, a, "right")), int(np.searchsorted(t, b, "left"))
            holes.setdefault((a, b), set()).add(_cause(c, why, i0, i1))
    return holes


def split_at_holes(grid: Grid, t: np.ndarray, values: dict[str, np.ndarray],
                   max_bridge: float, reasons: dict[str, np.ndarray] | None = None) -> Pieces:
    """Bridge the holes of at most ``max_bridge`` [s] of missing data in ``grid`` (in place,
    by linear interpolation between the samples either side), split at the longer ones, trim
    those at the ends.

    ``t`` and ``values`` are the data before gridding (times [s], channels with NaN where
    missing): the holes are found there; ``reasons`` say why samples are missing.
    """
    step_in = grid.sampling.step_s
    eps = 1e-9 / grid.sampling.sample_rate
    gtime, gvalues = grid.time, grid.values
    missing = np.zeros(gtime.size, dtype=bool)
    for g in gvalues.values():
        missing |= ~np.isfinite(g)
    docs = []
    bridge = np.zeros(gtime.size, dtype=bool)
    split = np.zeros(gtime.size, dtype=bool)
    for (a, b), causes in sorted(_find_holes(t, values, step_in, reasons).items()):
        gap = b - a - step_in  # the time without data
        lo = int(np.searchsorted(gtime, a + eps, "right"))  # the grid points inside (a, b)
        hi = int(np.searchsorted(gtime, b - eps, "left"))
        if a < t[0] or b > t[-1]:
            action = "trimmed"  # missing at the start or the end: nothing to bridge between
        elif gap <= max_bridge + 1e-9:
            action = "bridged"
            bridge[lo:hi] = True
        else:
            action = "split"
            split[lo:hi] = True
        docs.append(Hole(max(a + step_in, 0.0), min(b, float(t[-1])), gap,
                         " and ".join(sorted(causes)), action))
    for g in gvalues.values():
        bad = bridge & ~np.isfinite(g)
        if bad.any():
            ok = np.isfinite(g)
            g[bad] = np.interp(gtime[bad], gtime[ok], g[ok])
    missing[bridge] = False
    missing |= split  # after the bridging: a bridge never reopens a split hole
    keep = ~missing
    edges = np.flatnonzero(np.diff(np.concatenate([[0], keep.astype(np.int8), [0]])))
    return Pieces([(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2])], docs)


__all__ = ["GAP_STEPS", "Grid", "JITTER_TOLERANCE", "Pieces", "split_at_holes", "to_grid"]
