"""Coverage of the estimators' 90% intervals over the prior of issue 13 (workflows/coverage.py).

    .venv/bin/python benchmarks/coverage.py                 # the test sets, with the shipped calibrations
    .venv/bin/python benchmarks/coverage.py --calibrate     # first the calibration sets, refit the files
    .venv/bin/python benchmarks/coverage.py --set test      # one set only
    .venv/bin/python benchmarks/coverage.py --set wells-test --draws 100   # across wells, a look

Prior: Well B at 60 rpm, mu_s in [0.25, 0.5], mu_k/mu_s in [0.5, 0.85], bit depth 1800-2900 m,
10 dB white noise, its own noise seed per draw; 300 draws per set, the observer on the first
150 (600 s records; the RDF and ML estimator get the first 120 s). The case-depth network (the
main job's) on its own pair of sets at 2500 m. The calibration sets and the test sets are
independent draws (other sampling and noise seeds); coverage is measured on the test sets
only. The cross-well sets (``wells-calibration``: the observer; ``wells-test``: every method
with an interval) draw each record's well, friction and set-point from the prior of wells
(harness.well_prior, docs/well-prior.md), run only when named with ``--set`` (a calibration
of the observer from both kinds of set at once is refused), and their table has a row per
well class too;
``--draws N`` runs only the test sets' first N draws (a set of its own, a quicker look).
Runs on a dask LocalCluster (``--workers``, ``--scheduler``); the output folder resumes
(``--out``, default out/coverage). Prints the coverage table (and writes DIR/coverage.json).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from harness.cluster import ComputeOptions  # noqa: E402
from workflows.coverage import SETS, coverage_table, run_study  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default="out/coverage", help="output folder (resumed)")
    p.add_argument("--calibrate", action="store_true",
                   help="run the calibration sets and rewrite the shipped calibration files")
    p.add_argument("--set", action="append", choices=sorted(SETS), default=None,
                   help="only these sets (repeatable)")
    p.add_argument("--draws", type=int, default=None,
                   help="only the test sets' first N draws (a quicker look, not the study)")
    p.add_argument("--workers", type=int, default=None, help="dask workers (default: one per core)")
    p.add_argument("--scheduler", default=None, help="address of a running dask scheduler")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args()
    t0 = time.perf_counter()
    compute = ComputeOptions(workers=args.workers, scheduler=args.scheduler,
                             progress=not args.no_progress)
    cells = run_study(args.out, calibrate=args.calibrate, compute=compute, sets=args.set,
                      command=shlex.join(["python", *sys.argv]), draws=args.draws)
    print(coverage_table(cells))
    print(f"\n{time.perf_counter() - t0:.0f} s; {Path(args.out) / 'coverage.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
