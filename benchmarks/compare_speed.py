"""Wall time of the full comparison (3 cases x 75 runs x 3 estimators) on this machine.

Runs ``workflows.compare.run_compare`` from scratch (the same job as ``python -m harness compare
--runs 75 --out DIR``: local dask cluster, one worker per core by default, report and figures
included) and prints the wall time against the 3-minute target (issue 17; it was 15 minutes before), the machine's load average
before and after (the machine may be shared: the figure depends on it), the time per case, the
summed time of each estimator, and the resulting table.

    .venv/bin/python benchmarks/compare_speed.py                     # into out/compare-full
    .venv/bin/python benchmarks/compare_speed.py --runs 10 --out out/compare-10

The output folder must not hold runs already (a resumed job is not a timing); ``--resume``
allows it and says so.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from harness.cluster import ComputeOptions  # noqa: E402
from workflows.cases import CASES, N_RUNS  # noqa: E402
from workflows.compare import CompareConfig, run_compare  # noqa: E402
from workflows.report import summary_table  # noqa: E402

TARGET_S = 3 * 60.0


def _uptime() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=N_RUNS, help=f"runs per case ({N_RUNS})")
    ap.add_argument("--case", action="append", choices=sorted(CASES), default=None,
                    help="a case (repeatable; default all three)")
    ap.add_argument("--workers", type=int, default=None, help="dask workers (one per core)")
    ap.add_argument("--out", default="out/compare-full", help="output folder (out/compare-full)")
    ap.add_argument("--resume", action="store_true",
                    help="allow a folder that already holds runs (the time is then not the full job's)")
    args = ap.parse_args()

    out = Path(args.out)
    existing = list(out.glob("cases/*/runs/*.json"))
    if existing and not args.resume:
        print(f"error: {out} already holds {len(existing)} runs; use a new --out or --resume",
              file=sys.stderr)
        return 1
    cfg = CompareConfig(cases=tuple(args.case or CASES), runs=args.runs)
    n_est = len(cfg.cases) * cfg.runs * len(cfg.methods)
    print(f"{len(cfg.cases)} cases x {cfg.runs} runs x {len(cfg.methods)} estimators "
          f"({n_est} estimates) into {out}; {os.cpu_count()} CPUs; load average before "
          f"{_uptime()}" + (f"; resuming over {len(existing)} runs" if existing else ""),
          flush=True)
    command = "benchmarks/compare_speed.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    t0 = time.perf_counter()
    res = run_compare(cfg, out, compute=ComputeOptions(workers=args.workers), command=command,
                      say=print)
    wall = time.perf_counter() - t0
    doc = res.doc
    print()
    print(summary_table(doc))
    print()
    for c, camp in doc["campaigns"].items():
        print(f"case {c}: {camp['elapsed_s']:.0f} s ({camp['session_ok']} runs made now)")
    for m in cfg.methods:
        tot = sum((cs["methods"][m]["runtime_mean"] or 0.0) * cs["methods"][m]["n_ok"]
                  for cs in doc["cases"].values())
        print(f"{m}: {tot:.0f} s summed over its estimates (on the workers)")
    print(f"wall time: {wall:.0f} s = {wall / 60:.1f} min for the whole job ({doc['wall_s']:.0f} s "
          f"the runs, the rest the report and figures) on {doc['workers']} dask workers; target "
          f"< {TARGET_S / 60:.0f} min: {'met' if wall < TARGET_S else 'NOT met'}")
    print(f"load average before {doc['machine']['load_avg_start']}, after {_uptime()}")
    print(f"wrote {out / 'compare.json'} and {res.report}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
