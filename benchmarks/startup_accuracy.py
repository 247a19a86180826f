"""The start-up estimator on the start-up windows of synthetic drilling logs: accuracy, interval
coverage, time per window, and the calibration of its intervals (docs/drilling-log.md).

Logs: :func:`harness.log_simulation.benchmark_plan` on the three wells of examples/wells/
(deep vertical 5000 m, J-shaped 3200 m, horizontal 4600 m MD), set-points 50-120 rpm,
friction rising with depth (a random law per log), noise at 30 and 20 dB, sampled at 10 Hz
and decimated to 1 Hz. Each start-up window is cut as the log command cuts it (5 s of rest
before the motion, to the end of the rotation off bottom) and given the well file's
metadata at its depth.

    .venv/bin/python benchmarks/startup_accuracy.py                    # the test set
    .venv/bin/python benchmarks/startup_accuracy.py --calibrate        # fit the intervals

``--calibrate`` runs the calibration set (other log seeds) and writes
estimators/calibration/startup.json (split conformal quantiles of (true - estimate)/scale,
the scale being :func:`estimators.startup.estimator.error_scale`); the test set never
enters it.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from harness.cluster import ComputeOptions  # noqa: E402

WELLS = ("deep_vertical", "j_shaped", "horizontal")
#: Log seeds of each set (never both).
TEST_SEEDS = range(101, 105)
CALIBRATION_SEEDS = range(1, 5)
STANDS = 4
SNRS = (30.0, 20.0)
RATES = (10.0, 1.0)
#: Targets of issue #27 per window: |error| of mu_k, mu_s at 10 Hz and at 1 Hz.
TARGETS = {10.0: (0.03, 0.05), 1.0: (0.05, 0.10)}


@lru_cache(maxsize=4)
def _log(well: str, seed: int) -> Any:
    from harness.log_simulation import benchmark_plan, simulate_log
    from harness.well_file import read_well_file

    wf = read_well_file(Path(__file__).resolve().parent.parent / "examples" / "wells" /
                        f"{well}.toml")
    return wf, simulate_log(benchmark_plan(wf, seed, STANDS))


def window_job(well: str, seed: int, snr: float, rate: float, k: int) -> dict[str, Any]:
    """The k-th start-up window of one log at one noise level and rate, estimated."""
    from estimators import EstimationError
    from estimators.startup import estimate
    from harness.record import Record

    wf, clean = _log(well, seed)
    log = clean.with_noise(snr, seed + int(snr))
    if rate != log.sample_rate:
        log = log.decimated(int(round(log.sample_rate / rate)))
    w = [x for x in log.truth.windows if x.kind == "startup"][k]
    sl = log.window_samples(w)
    i0 = max(0, sl.start - int(round(5.0 * log.sample_rate)))
    rec = Record(time=log.time[i0:sl.stop] - log.time[i0], tau_m=log.tau_m[i0:sl.stop],
                 omega_td=log.omega_td[i0:sl.stop], sample_rate=log.sample_rate,
                 parameters=dict(wf.at_depth(w.bit_depth).start_values()))
    row = {"well": well, "seed": seed, "snr": snr, "rate": rate, "depth": w.bit_depth,
           "rpm": w.set_point * 30 / math.pi, "mu_s": w.mu_s, "mu_k": w.mu_k,
           "stick_slip": w.stick_slip, "duration": float(rec.duration)}
    t0 = time.perf_counter()
    try:
        est = estimate(rec)
    except EstimationError as exc:
        return {**row, "refused": str(exc), "seconds": time.perf_counter() - t0}
    d = est.diagnostics
    return {**row, "est_s": est.mu_s, "est_k": est.mu_k, "iv_s": est.intervals.get("mu_s"),
            "iv_k": est.intervals.get("mu_k"), "scale": d.get("interval_scale"),
            "half_width": d.get("half_width"),
            "raw": {"mu_s": d.get("mu_s_unidentified"), "mu_k": d.get("mu_k_unidentified")},
            "drive": d.get("drive"), "reason": est.reasons.get("mu_k"),
            "reason_s": est.reasons.get("mu_s"), "head_cost": d.get("head_cost"),
            "bound": d.get("likelihood_bound"),
            "rows": [{k: np.asarray(r[k]).tolist() for k in ("grid", "cost", "fixed")}
                     for r in d.get("rows") or []],
            "seconds": time.perf_counter() - t0, "evaluations": d.get("evaluations")}


def jobs(seeds: Any) -> list[tuple[str, int, float, float, int]]:
    out = []
    for well in WELLS:
        for seed in seeds:
            n = sum(1 for w in _log(well, seed)[1].truth.windows if w.kind == "startup")
            out += [(well, seed, snr, rate, k) for snr in SNRS for rate in RATES
                    for k in range(n)]
    return out


def run(seeds: Any, compute: ComputeOptions) -> list[dict[str, Any]]:
    todo = jobs(seeds)
    with compute.client() as client:
        if client is None:
            return [window_job(*j) for j in todo]
        futures = client.map(lambda j: window_job(*j), todo, pure=False)
        return client.gather(futures)


def _stats(rows: list[dict[str, Any]], p: str) -> dict[str, Any]:
    key = "est_s" if p == "mu_s" else "est_k"
    got = [r for r in rows if r.get(key) is not None]
    err = np.array([r[key] / r[p] - 1.0 for r in got])
    iv = [r["iv_s" if p == "mu_s" else "iv_k"] for r in got]
    cov = np.mean([lo <= r[p] <= hi for r, (lo, hi) in zip(got, iv)]) if got else math.nan
    half = np.array([(hi - lo) / 2 for lo, hi in iv])
    rmse = math.sqrt(np.mean([(r[key] - r[p]) ** 2 for r in got])) if got else math.nan
    return {"n": len(got), "median": float(np.median(np.abs(err))) if got else math.nan,
            "p90": float(np.quantile(np.abs(err), 0.9)) if got else math.nan, "err": err,
            "coverage": float(cov), "half_over_rmse": float(np.mean(half) / rmse) if got else
            math.nan}


def table(rows: list[dict[str, Any]]) -> str:
    lines = ["| rate | SNR | windows | not identified | mu_k median / p90 |err| | within | "
             "coverage | half-width/RMSE | mu_s median / p90 |err| | within | coverage | "
             "half-width/RMSE | s per window |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for rate in RATES:
        for snr in (*SNRS, None):
            sel = [r for r in rows if r["rate"] == rate and (snr is None or r["snr"] == snr)]
            if not sel:
                continue
            tk, ts = TARGETS[rate]
            k, s = _stats(sel, "mu_k"), _stats(sel, "mu_s")
            none = sum(1 for r in sel if r.get("est_k") is None)
            within_k = float(np.mean(np.abs(k["err"]) <= tk)) if k["n"] else math.nan
            within_s = float(np.mean(np.abs(s["err"]) <= ts)) if s["n"] else math.nan
            secs = np.median([r["seconds"] for r in sel])
            lines.append(
                f"| {rate:g} Hz | {'all' if snr is None else f'{snr:g} dB'} | {len(sel)} | {none} | "
                f"{k['median']:.2%} / {k['p90']:.2%} | {within_k:.0%} (<= {tk:.0%}) | "
                f"{k['coverage']:.0%} | {k['half_over_rmse']:.2f} | {s['median']:.2%} / "
                f"{s['p90']:.2%} | {within_s:.0%} (<= {ts:.0%}) | {s['coverage']:.0%} | "
                f"{s['half_over_rmse']:.2f} | {secs:.1f} |")
    return "\n".join(lines)


def calibration_scores(rows: list[dict[str, Any]]) -> dict[str, list[float]]:
    """(true - estimate)/scale per calibration entry (the parameter, and its low-rate entry)."""
    from estimators.startup.estimator import calibrated_name, error_scale

    scores: dict[str, list[float]] = {}
    for r in rows:
        if r.get("est_k") is None:
            continue
        half = r.get("half_width") or r["scale"]  # rows of runs before the scale had a floor
        for p, key in (("mu_s", "est_s"), ("mu_k", "est_k")):
            scores.setdefault(calibrated_name(p, r["rate"]), []).append(
                (r[p] - r[key]) / error_scale(p, r[key], half[p]))
    return scores


def calibrate(rows: list[dict[str, Any]], command: str) -> Path:
    from estimators.calibration import IntervalCalibration
    from estimators.startup.estimator import calibration_path

    scores = calibration_scores(rows)
    prov = {"set": "calibration", "wells": list(WELLS), "log_seeds": list(CALIBRATION_SEEDS),
            "stands": STANDS, "snr_db": list(SNRS), "rates_hz": list(RATES),
            "windows": {k: len(v) for k, v in scores.items()}, "command": command,
            "plan": "harness.log_simulation.benchmark_plan"}
    cal = IntervalCalibration.fit("startup", scores, {p: "estimators.startup.estimator.error_scale: mu_k 1% of the estimate; "
                                      "mu_s the likelihood set's half-width (+) 3%"
                                  for p in scores},
                                  provenance=prov)
    return cal.save(calibration_path())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--calibrate", action="store_true",
                   help="run the calibration set and write estimators/calibration/startup.json")
    p.add_argument("--workers", type=int, default=None, help="dask workers (0: serial)")
    p.add_argument("--json", default=None, help="also write every window's row here")
    p.add_argument("--from-json", default=None,
                   help="with --calibrate: fit from the rows of an earlier --calibrate --json run "
                        "(their estimates do not depend on the calibration) instead of running")
    args = p.parse_args()
    t0 = time.perf_counter()
    compute = ComputeOptions(workers=args.workers)
    seeds = CALIBRATION_SEEDS if args.calibrate else TEST_SEEDS
    rows = json.loads(Path(args.from_json).read_text()) if args.from_json else run(seeds, compute)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, default=float, indent=0))
    if args.calibrate:
        path = calibrate(rows, shlex.join(["python", *sys.argv]))
        print(f"wrote {path}: {json.loads(path.read_text())['parameters']}")
    print(table(rows))
    print(f"\n{len(rows)} windows, {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
