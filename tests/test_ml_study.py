"""`python -m harness ml-study` end to end at a tiny scale (20 points per dataset, 3 runs per
case, 2-fold CV, 100 Adam steps): every output is written and the tables are consistent."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def test_ml_study_cli_writes_the_report(tmp_path):
    out = tmp_path / "study"
    cmd = [sys.executable, "-m", "harness", "ml-study", "--out", str(out), "--scale", "0.02",
           "--workers", "0", "--folds", "2", "--steps", "100", "--case-runs", "3", "--no-progress"]
    res = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    for name in ("report.md", "metrics.json", "fig2_nn1_ts_scatter.png", "fig3_nn2_ts_scatter.png",
                 "models/nn1.npz", "models/nn2.json", "models/nn_case.json",
                 "ds1-x0.02/spec.json", "ts-x0.02/features.npz", "cases/case-1/summary.json"):
        assert (out / name.replace("ds1-x0.02", "ds1").replace("ts-x0.02", "ts")).exists(), name
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc["datasets"]) == {"ds1", "ds2", "ts", "case_depth"}
    for d in doc["datasets"].values():
        c = d["counts"]
        assert c["n_points"] == 20
        assert c["n_kept"] + c["n_never_slip"] + c["n_no_features"] + c["n_failed"] == 20
    ts = doc["ts_metrics"]["nn2"]
    assert ts["inside_ds1_depth"]["n"] + ts["outside_ds1_depth"]["n"] == ts["all"]["n"]
    cases = {(c["case"], c["network"]): c for c in doc["cases"]}
    assert cases[("1", "nn_case")]["n"] == 3 and cases[("1", "nn_case")]["true"] == [0.34, 0.187]
    assert {k[0] for k in cases} == {"1", "2", "1-text"}
    report = (out / "report.md").read_text()
    assert "(chosen)" in report and "Tables II/III" in report and "outside_ds1_depth" in report
    # a second call resumes: nothing simulated again, models reused
    res2 = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert res2.returncode == 0 and res2.stdout.count("reusing") == 3, res2.stdout[-2000:]
