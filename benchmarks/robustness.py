"""Robustness benchmark: each estimator's bias change, paired on the same noise seeds, when the
data differ from what it assumes (workflows/robustness.py; table in docs/robustness.md).

    .venv/bin/python benchmarks/robustness.py                    # 10 seeds, all mismatches
    .venv/bin/python benchmarks/robustness.py --seeds 20 --only "bit depth" --only "10 Hz"

Case 1 (Well B 2500 m, mu_s 0.34, mu_k 0.187), 10 dB, the main job's records (600 s for the
observer, 120 s for the RDF and the ML estimator, the case-depth network). One campaign per
mismatch in DIR (default out/robustness), on dask, resumable. Prints the table: the mean change
of each estimate against the baseline row on the same seeds (and in % of the true value), +-
its standard error over the seeds; "refused"/"n.i.": the estimator refused the record or
returned the parameter as not identified.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from harness.cluster import ComputeOptions  # noqa: E402
from workflows.robustness import BY_NAME, advice, run_study, table  # noqa: E402



def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default="out/robustness")
    p.add_argument("--seeds", type=int, default=10, help="noise seeds 0..N-1 (10)")
    p.add_argument("--only", action="append", choices=sorted(BY_NAME), default=None)
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--scheduler", default=None)
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args()
    t0 = time.perf_counter()
    compute = ComputeOptions(workers=args.workers, scheduler=args.scheduler,
                             progress=not args.no_progress)
    res = run_study(args.out, range(args.seeds), compute=compute, names=args.only)
    print(table(res))
    print("\nWhat to do about each:\n")
    print(advice())
    print(f"\n{args.seeds} seeds per row, {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
