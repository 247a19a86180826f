"""ML estimator speed: dataset generation, training (CV included) and inference per record.

1. Dataset generation: a DS1-like dataset of ``--runs`` points (default 1000; 120 s records
   at 100 Hz, default grid) simulated by a campaign on ``--workers`` dask workers (default 2),
   written to disk, plus the feature table (noise added per point). Wall time from the call
   to the last file, cluster start-up included.
2. Training: the shipped procedure (``train_model``: 10 candidates x 5-fold CV, then the final
   fit of the chosen one, 2000 full-batch Adam steps each, one torch thread) on that dataset.
3. Inference: ``estimate(record)`` (spectral features + network) on 120 s noisy records,
   median over ``--infer`` calls, the model already loaded.

    .venv/bin/python benchmarks/ml_speed.py [--runs 1000] [--workers 2] [--out DIR] [--infer 50]

With ``--out DIR`` the dataset is kept (a second call resumes it and times only the missing
runs); by default it goes to a temporary folder. On a shared machine the figures depend on
the other load; the README quotes a measurement.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from dataclasses import asdict, replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import harness  # noqa: E402
from harness.cluster import ComputeOptions  # noqa: E402
from workflows.ml_datasets import PAPER_DATASETS, generate  # noqa: E402
from estimators.ml.estimator import estimate  # noqa: E402
from estimators.ml.training import DEFAULT_CANDIDATES, train_model  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000, help="dataset points (1000)")
    ap.add_argument("--workers", type=int, default=2, help="dask workers (2)")
    ap.add_argument("--out", default=None, help="keep the dataset in this folder")
    ap.add_argument("--infer", type=int, default=50, help="inference calls (50)")
    ap.add_argument("--folds", type=int, default=5, help="CV folds (5)")
    args = ap.parse_args()

    spec = replace(PAPER_DATASETS["ds1"], n=args.runs, name=f"bench-ds1-{args.runs}", seed=7)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp) / "ds"
        t0 = time.perf_counter()
        ds = generate(spec, out, compute=ComputeOptions(workers=args.workers, progress=False))
        gen = time.perf_counter() - t0
        summ = json.loads((out / "summary.json").read_text())
        print(f"dataset: {args.runs} runs (120 s at 100 Hz) on {args.workers} workers: {gen:.1f} s "
              f"wall, dask start-up and feature table included ({summ['session_ok']} simulated "
              f"now at {summ['runs_per_minute']:.0f} runs/min, {summ['skipped']} already there)")
        print(f"  counts: {asdict(ds.counts)}")

        t0 = time.perf_counter()
        model = train_model(ds.table.X, ds.table.y, k=args.folds, groups=ds.table.run_ids)
        train = time.perf_counter() - t0
        print(f"training: {len(DEFAULT_CANDIDATES)} candidates x {args.folds}-fold CV + final fit "
              f"on {len(ds.table)} rows: {train:.1f} s (CV {model.info['cv_time_s']:.1f} s, final "
              f"fit {model.train_time:.2f} s; chosen {model.architecture.label()})")

    # without a torque sub, and with one: then the noise check (estimators/noise_check.py)
    # runs on the record too
    for surface in (False, True):
        recs = [harness.simulate({"mu_s": 0.34, "mu_k": 0.187}, 120.0, 100.0, snr_db=10.0,
                                 seed=s, tau_surface=surface) for s in range(min(args.infer, 5))]
        estimate(recs[0], model)  # warm-up
        times = []
        for i in range(args.infer):
            t0 = time.perf_counter()
            estimate(recs[i % len(recs)], model)
            times.append(time.perf_counter() - t0)
        what = "with tau_surface (the noise check runs)" if surface else "without tau_surface"
        print(f"inference: estimate(record) on a 120 s record {what}: median "
              f"{1e3 * statistics.median(times):.2f} ms, min {1e3 * min(times):.2f} ms over "
              f"{args.infer} calls")
    return 0


if __name__ == "__main__":
    sys.exit(main())
