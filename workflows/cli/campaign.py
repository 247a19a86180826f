"""``campaign``: many simulations from a spec file, on dask, one file per run, resumable."""

from __future__ import annotations

import argparse
import json
from typing import Any

from .. import cases
from .args import (CliError, add_cluster_options, add_resume_options, compute_options,
                   existing_file, positive_int, refuse_unless)
from .paths import output_dir

SUMMARY = "run many simulations from a spec file (grid / random sampling, noise, seeds) on dask"
DESCRIPTION = (
    "Run every run of a campaign spec and write one file per run into DIR;\n"
    "re-running resumes. Runs go to a local dask cluster (one worker process per\n"
    "core) unless --workers 0 (serial, in this process) or --scheduler ADDR.")

EXAMPLE_SPEC = {
    "name": "ds1-small",
    "description": "DS1-like sample: mu_s, f_rat = mu_k/mu_s and bit depth drawn at random; 10 dB noise",
    "fixed": {"omega_c": cases.OMEGA_C},
    "random": {
        "n": 20,
        "seed": 1,
        "ranges": {"mu_s": [0.2, 0.83], "f_rat": [0.2, 0.65], "bitDepth": [2500.0, 2770.0]},
    },
    "seeds": [0],
    "noise": {"snr_db": cases.SNR_DB},
    "stop_time": cases.SHORT_DURATION,
    "sample_rate": cases.SAMPLE_RATE,
}

EPILOG = """\
spec file (JSON, or TOML with the same keys); SI units throughout:
  name         campaign name (required)
  fmu          FMU file (default dist/DrillString.fmu; relative to the spec file)
  well         a well file (docs/well-file.md): its start values under fixed (relative to the spec)
  wells        many wells instead of one: {"prior": {"n": 300, "seed": 3}} draws them from the
               prior of wells (docs/well-prior.md; other keys of prior replace its ranges,
               "dir" says where the drawn files go), or ["a.toml", ...]; each run takes its
               well's start values (friction and set-point included) under fixed, grid and
               random; runs are wells x points x seeds
  fixed        start values common to all runs, e.g. {"bitDepth": 2500.0}
  grid         {name: [values, ...]}: full factorial of the lists
  random       {"n": N, "seed": S, "ranges": {name: [low, high]}, "method": "uniform"|"lhs"}
               (grid and random combine as a product)
  f_rat        in grid or ranges: mu_k = f_rat * mu_s for each run, within (0, 1]
  noise        {"snr_db": 10} or {"snr_db": {"tau_m": 10, "omega_td": 10, "tau_surface": 20}};
               omit for noise-free records
  seeds        noise seeds, a list or a count (75 means 0..74); each point runs once per seed
  stop_time    record length [s] (120);  sample_rate  [Hz] (100);  tau_surface  true/false
Every name and value is checked against the FMU's limits before anything runs.

output folder:
  DIR/spec.json        the spec, DIR/runs/<id>.npz one per finished run (Record + ground truth),
  DIR/failed/<id>.json one per failed run (with the FMU's error message), DIR/summary.json,
  DIR/.lock            while the campaign runs (a second campaign into DIR is refused).
  Running the same command again resumes: runs already in DIR are skipped; runs lost with
  the cluster (scheduler gone) stay pending and run then.

exit status: 0 all runs done, 3 some runs failed or are still pending, 2 usage error,
1 unexpected error.

example:
  python -m harness campaign --example > ds1-small.json
  python -m harness campaign ds1-small.json --out out/ds1-small --workers 2
"""


def add_arguments(c: argparse.ArgumentParser) -> None:
    c.add_argument("spec", nargs="?", type=existing_file,
                   help="campaign spec file (.json or .toml)")
    c.add_argument("--out", type=output_dir("campaign"), metavar="DIR",
                   help="output folder (created; resumed if it exists)")
    add_cluster_options(c)
    c.add_argument("--limit", type=positive_int, default=None, metavar="N",
                   help="run at most N pending runs now (the rest wait for a re-run)")
    add_resume_options(c, "continue in DIR although its spec.json differs (runs match by id)")
    c.add_argument("--batch-size", type=positive_int, default=None, metavar="N",
                   help="parameter points per dask task (default: automatic, at most 4)")
    c.add_argument("--example", action="store_true", help="print an example spec and exit")


def say_cluster_loss(summary: Any) -> None:
    if summary.lost_runs:
        print(f"the compute cluster was lost ({summary.cluster_lost}): {summary.lost_runs} runs "
              "stay pending, nothing was recorded as failed; run the same command again to "
              "resume")


def run(args: argparse.Namespace) -> int:
    from harness.campaign import CampaignSpec, run_campaign

    if args.example:
        refuse_unless(args.spec is None and args.out is None,
                      "--example prints a template spec and takes no spec file or --out")
        print(json.dumps(EXAMPLE_SPEC, indent=2))
        return 0
    refuse_unless(args.spec is not None and args.out is not None,
                  "give a spec file and --out DIR (or --example for a template)")
    compute = compute_options(args)
    try:
        spec = CampaignSpec.load(args.spec)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CliError(f"{args.spec}: {exc}") from None
    try:
        summary = run_campaign(spec, args.out, compute=compute, max_runs=args.limit)
    except (FileNotFoundError, ValueError) as exc:
        raise CliError(f"{args.spec}: {exc}") from None
    where = f"{summary.workers} workers" if summary.workers else "serial"
    print(f"campaign {summary.name}: {summary.n_runs} runs: {summary.n_done} done, "
          f"{summary.n_failed} failed, {summary.n_pending} pending")
    print(f"this session: {summary.session_ok} ok, {summary.session_failed} failed, "
          f"{summary.skipped} already there; {summary.elapsed:.1f} s "
          f"({summary.runs_per_minute:.0f} runs/min, {where})")
    say_cluster_loss(summary)
    for f in summary.failures[:20]:
        print(f"  failed {f['id']}: {f['error']}")
    if len(summary.failures) > 20:
        print(f"  ... and {len(summary.failures) - 20} more (see {args.out}/summary.json)")
    print(f"results in {args.out}/runs, summary in {args.out}/summary.json")
    return 0 if summary.n_failed == 0 and summary.n_pending == 0 else 3
