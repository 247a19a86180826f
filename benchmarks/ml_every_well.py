"""The every-well network (the ML estimator's default off Well B) on wells it never saw, and on Well B.

    .venv/bin/python benchmarks/ml_every_well.py --out out/ml-every-well [--runs 75]

1. ``test``: 600 draws of the prior of wells with another seed (1003) than the training
   (1001) and the calibration (1002) sets (:data:`workflows.ml_prior.SETS`), 120 s from rest at
   100 Hz, 10 dB on tau_m and omega_td;
2. ``examples``: the project's wells (examples/example_well.toml, examples/wells/*.toml), 60
   friction pairs (mu_s 0.2-0.83, mu_k/mu_s 0.2-0.65) and set-points (40-150 rpm) each;
3. Well B cases 1, 2 and 1-text (2500 m, 60 rpm, 10 dB, noise seeds 0..runs-1), against the
   paper's ML cells and the case-depth network's.

Prints the median |relative error| of mu_s and mu_k (the returned ones), the share not
identified (steady rotation: mu_s withheld) and refused, the coverage of the 90% intervals
overall and by well class (classes with at least 30 returned estimates), and the mean
half-width over the RMSE. Every number comes from the shipped network with no retraining.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from harness.campaign import CampaignSpec, run_campaign  # noqa: E402
from harness.campaign_folder import CampaignFolder  # noqa: E402
from harness.cluster import ComputeOptions  # noqa: E402

from estimators.base import EstimationError  # noqa: E402
from estimators.ml.estimator import CASE_DEPTH_MODEL, EVERY_WELL_MODEL, estimate  # noqa: E402
from workflows.cases import CASES, PAPER  # noqa: E402
from workflows.ml_prior import SETS, noisy  # noqa: E402
from workflows.ml_study import case_campaign  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE_WELLS = [ROOT / "examples" / "example_well.toml",
                 *sorted((ROOT / "examples" / "wells").glob("*.toml"))]
#: The examples' draws: friction over the prior's ranges, set-points 40-150 rpm.
EXAMPLES_SPEC = {
    "name": "every-well-examples",
    "description": "the project's example wells, 60 friction pairs and set-points each from "
                   "the prior's ranges",
    "random": {"n": 60, "seed": 1004, "ranges": {"mu_s": [0.2, 0.83], "f_rat": [0.2, 0.65],
                                                 "omega_sp": [4.18879, 15.70796]}},
    "seeds": [0], "stop_time": 120.0, "sample_rate": 100.0, "tau_surface": False}
EXAMPLES_NOISE_SEED0 = 1_400_000
#: Classes reported (with at least this many returned estimates).
MIN_CLASS = 30
PARAMS = ("mu_s", "mu_k")


def _row(record: Any, seed: int, label: dict[str, str], model: Any = None) -> dict[str, Any]:
    truth = {k: float(record.true_friction[k]) for k in PARAMS}
    row: dict[str, Any] = {"true": truth, "classes": label}
    try:
        est = estimate(noisy(record, seed), model)
    except EstimationError as exc:
        row["refused"] = str(exc)
        return row
    row["estimate"] = {k: getattr(est, k) for k in PARAMS}
    row["interval"] = {k: list(v) for k, v in est.intervals.items()}
    row["reasons"] = est.reasons
    return row


def evaluate_folder(folder: Path, noise_seed0: int, label_of: Any) -> list[dict[str, Any]]:
    """Every record of a campaign folder through the default network."""
    spec = CampaignSpec.load(folder / "spec.json")
    index_of = {r.id: r.index for r in spec.runs()}
    rows = []
    for record, _ in CampaignFolder(folder).records():
        i = index_of[record.meta["run_id"]]
        rows.append(_row(record, noise_seed0 + i, label_of(record)))
    return rows


def summary(rows: list[dict[str, Any]], title: str) -> dict[str, Any]:
    """Median |relative error|, not identified, refused, coverage and width; printed."""
    out: dict[str, Any] = {"n": len(rows), "refused": sum("refused" in r for r in rows)}
    done = [r for r in rows if "estimate" in r]
    print(f"\n{title}: {len(rows)} records, {out['refused']} refused")
    for p in PARAMS:
        got = [r for r in done if r["estimate"][p] is not None]
        est = np.array([r["estimate"][p] for r in got])
        tru = np.array([r["true"][p] for r in got])
        rel = np.abs(est - tru) / tru
        lo = np.array([r["interval"][p][0] for r in got])
        hi = np.array([r["interval"][p][1] for r in got])
        cover = (lo <= tru) & (tru <= hi)
        rmse = float(np.sqrt(np.mean((est - tru) ** 2))) if got else float("nan")
        half = float(np.mean(hi - lo) / 2) if got else float("nan")
        out[p] = {"returned": len(got), "not_identified": len(done) - len(got),
                  "median_rel_error": float(np.median(rel)) if got else None,
                  "p90_rel_error": float(np.percentile(rel, 90)) if got else None,
                  "coverage": float(np.mean(cover)) if got else None,
                  "half_width_over_rmse": half / rmse if got else None}
        print(f"  {p}: returned {len(got)}, not identified {len(done) - len(got)} "
              f"({(len(done) - len(got)) / max(1, len(done)):.0%}); median |error| "
              f"{out[p]['median_rel_error']:.1%}, 90th pct {out[p]['p90_rel_error']:.1%}; "
              f"90% interval coverage {out[p]['coverage']:.1%}, mean half-width "
              f"{out[p]['half_width_over_rmse']:.2f} x RMSE")
        out[p]["classes"] = _by_class(got, tru, est, cover, p)
    return out


def _by_class(got: list[dict[str, Any]], tru: np.ndarray, est: np.ndarray, cover: np.ndarray,
              p: str) -> dict[str, Any]:
    table: dict[str, Any] = {}
    keys = sorted({(k, v) for r in got for k, v in r["classes"].items()})
    for k, v in keys:
        sel = np.array([r["classes"].get(k) == v for r in got])
        if sel.sum() < MIN_CLASS:
            print(f"    {k}={v}: {sel.sum()} returned (< {MIN_CLASS}: not rated)")
            continue
        rel = np.abs(est[sel] - tru[sel]) / tru[sel]
        table[f"{k}={v}"] = {"n": int(sel.sum()), "median_rel_error": float(np.median(rel)),
                             "coverage": float(np.mean(cover[sel]))}
        print(f"    {k}={v}: n {sel.sum()}, median |error| {np.median(rel):.1%}, coverage "
              f"{np.mean(cover[sel]):.1%}")
    return table


def well_b_cases(out: Path, runs: int, compute: ComputeOptions) -> dict[str, Any]:
    """Cases 1, 2, 1-text: the default and the case-depth network, mean and std of mu_s."""
    res: dict[str, Any] = {}
    print(f"\nWell B cases (2500 m, 60 rpm, 10 dB, noise seeds 0..{runs - 1}):")
    for name, c in CASES.items():
        folder = out / f"case-{name}"
        run_campaign(case_campaign(name, c.mu_s, c.mu_k, runs), folder, compute=compute)
        records = [r for r, _ in CampaignFolder(folder).records()]
        res[name] = {}
        for net, model in (("every_well", EVERY_WELL_MODEL),
                           ("case_depth_2500m", CASE_DEPTH_MODEL)):
            est = [estimate(r, model) for r in records]
            vals = {p: np.array([getattr(e, p) for e in est if getattr(e, p) is not None])
                    for p in PARAMS}
            cover = {p: float(np.mean([e.intervals[p][0] <= c.true[p] <= e.intervals[p][1]
                                       for e in est if getattr(e, p) is not None]))
                     for p in PARAMS}
            res[name][net] = {p: {"mean": float(v.mean()), "std": float(v.std(ddof=1)),
                                  "bias": float(v.mean() - c.true[p]), "n": int(v.size),
                                  "coverage": cover[p]} for p, v in vals.items()}
            paper = PAPER.get(name, {}).get("ml", {})
            for p in PARAMS:
                s = res[name][net][p]
                ref = paper.get(p)
                print(f"  case {name} ({c.mu_s}/{c.mu_k}) {net:>17} {p}: {s['mean']:.4f} "
                      f"({s['std']:.4f}), bias {s['bias']:+.4f}, interval coverage "
                      f"{s['coverage']:.0%}" + (f"; paper {ref[0]} ({ref[1]}), bias "
                                                f"{ref[0] - c.true[p]:+.3f}" if ref else ""))
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="campaign folders (resumed)")
    ap.add_argument("--runs", type=int, default=75, help="noisy runs per Well B case")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    compute = ComputeOptions(workers=args.workers)
    t0 = time.perf_counter()
    test = SETS["test"]
    run_campaign(CampaignSpec.from_dict(test.spec()), args.out / "test", compute=compute)
    report = {"test": summary(evaluate_folder(args.out / "test", test.noise_seed0,
                                              lambda r: r.meta["well"]["classes"]),
                              "held-out wells (prior seed 1003)")}
    ex = CampaignSpec.from_dict({**EXAMPLES_SPEC, "wells": [str(p) for p in EXAMPLE_WELLS]})
    run_campaign(ex, args.out / "examples", compute=compute)
    rows = evaluate_folder(args.out / "examples", EXAMPLES_NOISE_SEED0,
                           lambda r: {"well": r.meta["well"]["name"]})
    report["examples"] = summary(rows, "the project's example wells")
    report["examples_and_test"] = summary(
        rows + evaluate_folder(args.out / "test", test.noise_seed0,
                               lambda r: r.meta["well"]["classes"]),
        "held-out wells and example wells together")
    report["well_b"] = well_b_cases(args.out, args.runs, compute)
    report["wall_s"] = time.perf_counter() - t0
    (args.out / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"\nwrote {args.out / 'report.json'} ({report['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
