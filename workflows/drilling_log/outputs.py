"""What the friction log writes: ``friction_log.csv`` and ``.json`` (one row per window), the
friction log against depth with the log's broomstick (``friction_log.png``) and one fit figure
per start-up window (``fits/window_NNN.png``: the data and the replay overlaid)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from harness.plots import save_figure
from harness.units import KNM, RPM

from . import FrictionLog
from .estimate import WindowResult, window_record

#: The CSV's columns, in order (users' scripts read them by name).
COLUMNS = ("start_time", "t_start_s", "t_end_s", "bit_depth_m", "kind", "mu_s", "mu_s_lo",
           "mu_s_hi", "mu_k", "mu_k_lo", "mu_k_hi", "method", "reason", "piece",
           "set_point_rpm", "k_t", "k_t_source", "drive", "used")
#: Friction factors of the broomstick's lines.
BROOMSTICK = (0.1, 0.2, 0.3, 0.4)


def row(log: FrictionLog, r: WindowResult) -> dict[str, Any]:
    """One window as a row of the friction log (None where not identified)."""
    w = r.window
    out: dict[str, Any] = {"start_time": log.start_time(w.t_start), "t_start_s": w.t_start,
                           "t_end_s": w.t_end, "bit_depth_m": w.bit_depth, "kind": w.kind}
    for p in ("mu_s", "mu_k"):
        v = r.values.get(p)
        lo, hi = r.intervals.get(p, (None, None))
        out.update({p: v, f"{p}_lo": lo, f"{p}_hi": hi})
    startup = r.documents.get("startup")
    out.update({"method": r.method, "reason": r.reason, "piece": w.piece,
                "set_point_rpm": w.set_point / RPM, "k_t": None if math.isnan(r.k_t) else r.k_t,
                "k_t_source": r.k_t_source if w.record is not None else "",
                "drive": startup.diagnostics.get("drive") if startup and startup.ok else None,
                "used": w.record is not None})
    return out


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def write_tables(log: FrictionLog, out: Path) -> tuple[Path, Path]:
    """``friction_log.csv`` and ``friction_log.json``."""
    rows = [row(log, r) for r in log.results]
    csv_path = out / "friction_log.csv"
    with csv_path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([_cell(r[c]) for c in COLUMNS])
    doc = {"format": "friction-log/1", "file": log.rig.report.file,
           "well": log.rig.well.describe(), "windows": rows,
           "trends": {p: {"slope_per_m": t.slope, "slope_interval_per_m": list(t.slope_interval),
                          "intercept": t.intercept, "n": t.n, "sentence": t.sentence()}
                      for p, t in log.trends.items()},
           "damping": log.damping_sentence(),
           "drag_fits": [{"depth_m": f.depth, "windows": f.windows, "k_t": f.k_t,
                          "k_t_se": f.k_t_se, "mu_k": f.mu_k, "drag_share": f.drag_share,
                          "used": f.used, "note": f.note} for f in log.drag],
           "data": log.rig.report.to_dict()}
    json_path = out / "friction_log.json"
    json_path.write_text(json.dumps(doc, indent=1, default=float) + "\n")
    return csv_path, json_path


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _friction_panel(ax: Any, log: FrictionLog) -> None:
    for p, color in (("mu_k", "C0"), ("mu_s", "C3")):
        got = [r for r in log.results if r.values.get(p) is not None]
        if not got:
            continue
        d = np.array([r.window.bit_depth for r in got])
        v = np.array([r.values[p] for r in got])
        lo = np.array([r.intervals[p][0] for r in got])
        hi = np.array([r.intervals[p][1] for r in got])
        ax.errorbar(v, d, xerr=[v - lo, hi - v], fmt="o", color=color, capsize=3, ms=4,
                    label=f"{p} (90% intervals)")
        t = log.trends.get(p)
        if t is not None:
            dd = np.linspace(d.min(), d.max(), 20)
            ax.plot(t.at(dd), dd, "--", color=color, lw=1, label=t.sentence())
    ax.invert_yaxis()
    ax.set_xlabel("friction factor [-]")
    ax.set_ylabel("bit depth (MD) [m]")
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(alpha=0.3)


def _broomstick_panel(ax: Any, log: FrictionLog) -> None:
    """The off-bottom torque of every window (the mean over its second half) against depth,
    beside the soft-string torque of friction factors 0.1-0.4 at the log's median speed."""
    wf = log.rig.well
    used = [r for r in log.results if r.window.record is not None]
    if not used:
        return
    depth = np.array([r.window.bit_depth for r in used])
    tau = []
    for r in used:
        rec = r.window.record
        half = rec.time >= 0.5 * rec.time[-1]
        tau.append(float(np.mean(rec.tau_m[half])))
    speed = float(np.median([r.window.set_point for r in used]))
    grid = np.linspace(max(depth.min() - 100.0, 1.0), depth.max() + 100.0, 25)
    wells = [wf.at_depth(float(d)).well() for d in grid]
    for mu in BROOMSTICK:
        model = [mu * w.coulomb_integral() + wf.k_t * speed * w.damping_integral() for w in wells]
        ax.plot(np.array(model) / KNM, grid, color="0.6", lw=1)
        ax.annotate(f"{mu:g}", (model[-1] / KNM, grid[-1]), fontsize=7, color="0.4")
    ax.scatter(np.array(tau) / KNM, depth, c=[{"startup": "C2", "steady": "C0",
                                             "stickslip": "C1"}[r.window.kind] for r in used],
               s=16, zorder=3)
    ax.invert_yaxis()
    ax.set_xlabel(f"off-bottom torque [kN.m] (lines: soft-string at {speed / RPM:.0f} rpm)")
    ax.set_title("broomstick (green start-up, blue steady, orange stick-slip)", fontsize=9)
    ax.grid(alpha=0.3)


def friction_figure(log: FrictionLog, path: Path) -> Path:
    """The friction log against depth, and the broomstick."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(13, 7), sharey=True)
    _friction_panel(axes[0], log)
    _broomstick_panel(axes[1], log)
    fig.suptitle(f"{log.rig.well.name}: friction log of {Path(log.rig.report.file).name}\n"
                 f"{log.damping_sentence()}", fontsize=9)
    return save_figure(fig, path)


def fit_figure(log: FrictionLog, i: int, path: Path) -> Path | None:
    """A start-up window's data and its replay at the fitted friction (None for windows the
    start-up estimator did not fit)."""
    from estimators.startup.replay import WindowReplay

    r = log.results[i]
    doc = r.documents.get("startup")
    if doc is None or not doc.ok or doc.mu_s is None or doc.mu_k is None:
        return None
    rec = window_record(r.window, log.rig.well, r.k_t)
    rep = WindowReplay(rec, doc.diagnostics["drive"])
    rep.t_on = float(doc.diagnostics["t_on"])
    replay = rep.run(doc.mu_s, doc.mu_k, float(rec.time[-1]))
    plt = _plt()
    fig, axes = plt.subplots(len(replay), 1, figsize=(11, 3.2 * len(replay)), sharex=True,
                             squeeze=False)
    for ax, (c, model) in zip(axes[:, 0], replay.items()):
        scale, unit = (KNM, "kN.m") if c == "tau_m" else (RPM, "rpm")
        ax.plot(rec.time, rec.channel(c) / scale, color="0.6", lw=0.6, label="log")
        ax.plot(rec.time[:model.size], model / scale, "C3", lw=1, label="replay")
        ax.axvspan(rep.t_start, rep.head_end, color="C0", alpha=0.08, label="fitted sample by sample")
        ax.set_ylabel(f"{c} [{unit}]")
        ax.legend(fontsize=7, loc="lower right")
    axes[-1, 0].set_xlabel("time in the window [s]")
    fig.suptitle(f"window at {r.window.bit_depth:.0f} m, {log.start_time(r.window.t_start)}: "
                 f"mu_s {doc.mu_s:.3f}, mu_k {doc.mu_k:.3f} ({doc.diagnostics['drive']} "
                 f"replay)", fontsize=9)
    return save_figure(fig, path)


def write_outputs(log: FrictionLog, out: Path, fits: bool = True) -> list[Path]:
    """Every output file into ``out`` (created)."""
    out.mkdir(parents=True, exist_ok=True)
    paths = list(write_tables(log, out))
    paths.append(friction_figure(log, out / "friction_log.png"))
    if fits:
        for i in range(len(log.results)):
            p = fit_figure(log, i, out / "fits" / f"window_{i:03d}.png")
            if p is not None:
                paths.append(p)
    return paths


__all__ = ["COLUMNS", "row", "write_outputs", "write_tables"]
