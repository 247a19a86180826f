"""Each window of a drilling log through the estimators that apply to it, at its own depth.

A window's record gets the well file's string with the drill pipe lengthened to the window's
bit depth (:meth:`harness.well_file.WellFile.at_depth`) and, where the log's windows fix it
(:mod:`.drag`), the fitted damping. The methods, in order, by kind (the first number per
parameter is reported, with the method that gave it):

- ``startup``: the start-up estimator (mu_s and mu_k, :mod:`estimators.startup`);
- ``steady``: the industry baseline (mu_k: the mean torque of steady rotation is the kinetic
  torque there);
- ``stickslip``: the RDF on the motor torque (a rig has no torque sub; mu_k).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Sequence

from estimators.base import EstimateDocument
from estimators.methods import method
from harness.cluster import ComputeOptions
from harness.record import Record
from harness.well_file import WellFile

from ..method_runs import ShippedSetup
from .windows import LogWindow

#: The methods that apply to each kind of window, in order.
BY_KIND: dict[str, tuple[str, ...]] = {"startup": ("startup",), "steady": ("baseline",),
                                       "stickslip": ("rdf",)}


@dataclass
class WindowResult:
    """A window's friction, and where each number came from.

    Attributes
    ----------
    window : LogWindow
    values : dict
        ``mu_s``/``mu_k`` -> value, or None.
    intervals : dict
        name -> (low, high), the 90% interval of each value given.
    sources : dict
        name -> the method that gave it.
    reason : str
        Why a parameter is not given (empty when both are).
    documents : dict
        method -> its :class:`~estimators.base.EstimateDocument` on this window.
    k_t : float
        The damping the window was estimated with [1/s].
    k_t_source : str
        ``"well file"`` or ``"fitted"`` (:mod:`.drag`).
    """

    window: LogWindow
    values: dict[str, float | None] = field(default_factory=dict)
    intervals: dict[str, tuple[float, float]] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)
    reason: str = ""
    documents: dict[str, EstimateDocument] = field(default_factory=dict)
    k_t: float = math.nan
    k_t_source: str = "well file"

    @property
    def method(self) -> str:
        """The method of the window's numbers (one name when they share it)."""
        names = sorted(set(self.sources.values()))
        if len(names) <= 1:
            return names[0] if names else ""
        return "; ".join(f"{p}: {m}" for p, m in self.sources.items())


def window_record(win: LogWindow, wf: WellFile, k_t: float | None = None) -> Record:
    """The window's record with the well's metadata at its own bit depth."""
    assert win.record is not None
    params = dict(wf.at_depth(win.bit_depth).start_values())
    if k_t is not None:
        params["k_t"] = float(k_t)
    return replace(win.record, parameters=params, start_values={},
                   meta={**win.record.meta, "window": {"t_start_s": win.t_start,
                                                       "kind": win.kind}})


def _setups(names: Sequence[str]) -> dict[str, ShippedSetup]:
    return {m: ShippedSetup.make(m, method(m).setup(rig_data=True)) for m in names}


def _collect(win: LogWindow, docs: dict[str, EstimateDocument], k_t: float,
             k_t_source: str) -> WindowResult:
    res = WindowResult(win, {"mu_s": None, "mu_k": None}, documents=docs, k_t=k_t,
                       k_t_source=k_t_source)
    why: list[str] = []
    for m in BY_KIND[win.kind]:
        doc = docs[m]
        if not doc.ok:
            why.append(f"{m} refuses the window: {doc.error}")
            continue
        for p in ("mu_s", "mu_k"):
            if res.values[p] is None and doc.value(p) is not None:
                res.values[p], res.intervals[p], res.sources[p] = (
                    doc.value(p), doc.intervals[p], m)
            elif res.values[p] is None and p in doc.reasons:
                why.append(f"{p} ({m}): {doc.reasons[p]}")
    if res.values["mu_s"] is None or res.values["mu_k"] is None:
        res.reason = "; ".join(dict.fromkeys(why)) or "no method estimates it on this kind"
    return res


def _task(setups: dict[str, ShippedSetup], names: Sequence[str],
          record: Record) -> dict[str, EstimateDocument]:
    return {m: setups[m].document(record) for m in names}


def estimate_windows(windows: Sequence[LogWindow], wf: WellFile,
                     damping: dict[int, float] | None = None,
                     compute: ComputeOptions = ComputeOptions(workers=0),
                     progress: Callable[[int], None] | None = None) -> list[WindowResult]:
    """Every usable window through the methods of its kind (module docstring), on dask
    workers unless ``compute`` is serial; ``damping`` maps a window's index to a fitted k_t."""
    damping = damping or {}
    names = sorted({m for k in BY_KIND.values() for m in k})
    setups = _setups(names)
    jobs = [(i, w) for i, w in enumerate(windows) if w.record is not None]
    records = {i: window_record(w, wf, damping.get(i)) for i, w in jobs}
    docs: dict[int, dict[str, EstimateDocument]] = {}
    with compute.client() as client:
        if client is None:
            for i, w in jobs:
                docs[i] = _task(setups, BY_KIND[w.kind], records[i])
                if progress:
                    progress(1)
        else:
            futures = {i: client.submit(_task, setups, BY_KIND[w.kind], records[i], pure=False)
                       for i, w in jobs}
            from distributed import as_completed

            index = {f.key: i for i, f in futures.items()}
            for fut in as_completed(list(futures.values())):
                docs[index[fut.key]] = fut.result()
                if progress:
                    progress(1)
    out = []
    for i, w in enumerate(windows):
        if w.record is None:
            out.append(WindowResult(w, {"mu_s": None, "mu_k": None}, reason=w.problem))
            continue
        k_t = float(records[i].parameter("k_t"))
        out.append(_collect(w, docs[i], k_t, "fitted" if i in damping else "well file"))
    return out


__all__ = ["BY_KIND", "WindowResult", "estimate_windows", "window_record"]
