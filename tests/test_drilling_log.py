"""``python -m harness log``: a synthetic drilling log (two stands on the J-shaped well, 10 Hz,
30 dB) through the whole command: read, windows, estimates at each window's depth, outputs.
The truth is the generator's (harness.log_simulation), never the estimator's."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from harness.log_file import write_log_csv
from harness.log_simulation import FrictionLaw, LogPlan, consecutive_stands, simulate_log
from harness.units import RPM
from harness.well_file import read_well_file
from workflows.cli import main
from workflows.drilling_log.outputs import COLUMNS

ROOT = Path(__file__).resolve().parent.parent
J_WELL = ROOT / "examples" / "wells" / "j_shaped.toml"
MAPPING = ["--column", "time=Time", "--column", "bit_depth=Bit Depth", "--column",
           "hole_depth=Hole Depth", "--column", "omega_td=Surface RPM", "--column",
           "tau_m=TD Torque"]


@pytest.fixture(scope="module")
def log_csv(tmp_path_factory):
    wf = read_well_file(J_WELL)
    stands = consecutive_stands(3203.0, [70 * RPM, 100 * RPM], [90 * RPM, 60 * RPM], 5000.0,
                                connection=60.0, startup=110.0, drilling=120.0, offbottom=60.0)
    plan = LogPlan(well=wf, sample_rate=10.0, stands=stands,
                   friction=FrictionLaw(0.22, 3200.0, 3e-4, 1.5))
    log = simulate_log(plan).with_noise(30.0, 4)
    path, truth = write_log_csv(log, tmp_path_factory.mktemp("log") / "log.csv")
    return path, log.truth


@pytest.fixture(scope="module")
def friction_log(log_csv, tmp_path_factory):
    path, truth = log_csv
    out = tmp_path_factory.mktemp("out")
    status = main(["log", str(path), "--well", str(J_WELL), *MAPPING, "--out", str(out),
                   "--workers", "0", "--no-progress"])
    assert status == 0
    return out, truth


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "friction_log.csv").open() as f:
        return list(csv.DictReader(f))


def test_the_csv_has_the_issue_s_columns_and_a_row_per_window(friction_log):
    out, truth = friction_log
    with (out / "friction_log.csv").open() as f:
        header = next(csv.reader(f))
    assert tuple(header) == COLUMNS
    assert header[:13] == ["start_time", "t_start_s", "t_end_s", "bit_depth_m", "kind", "mu_s",
                           "mu_s_lo", "mu_s_hi", "mu_k", "mu_k_lo", "mu_k_hi", "method",
                           "reason"]
    rows = _rows(out)
    assert len(rows) == len(truth.windows)
    assert [r["kind"] == "startup" for r in rows] == [w.kind == "startup" for w in truth.windows]
    assert rows[0]["start_time"].startswith("2026-03-14T06:0")


def test_each_start_up_gives_mu_s_and_mu_k_near_the_truth_with_intervals(friction_log):
    """Measured: mu_k within 1%, mu_s within 4% on these two windows; the thresholds are the
    issue's per-window targets at 10 Hz."""
    out, truth = friction_log
    for r, w in zip(_rows(out), truth.windows):
        if w.kind != "startup":
            continue
        assert r["method"] == "startup" and r["reason"] == ""
        mu_s, mu_k = float(r["mu_s"]), float(r["mu_k"])
        assert abs(mu_k / w.mu_k - 1) < 0.03, (mu_k, w.mu_k)
        assert abs(mu_s / w.mu_s - 1) < 0.05, (mu_s, w.mu_s)
        assert float(r["mu_s_lo"]) <= mu_s <= float(r["mu_s_hi"])
        assert float(r["mu_k_lo"]) <= mu_k <= float(r["mu_k_hi"])
        assert abs(float(r["bit_depth_m"]) - w.bit_depth) < 0.1
        assert r["drive"] == "controller"


def test_every_number_has_an_interval_and_every_gap_a_reason(friction_log):
    out, _ = friction_log
    for r in _rows(out):
        for p in ("mu_s", "mu_k"):
            if r[p]:
                assert r[f"{p}_lo"] and r[f"{p}_hi"], r
            else:
                assert r["reason"], r


def test_the_json_the_trend_and_the_figures(friction_log):
    out, _ = friction_log
    doc = json.loads((out / "friction_log.json").read_text())
    assert doc["format"] == "friction-log/1" and len(doc["windows"]) == len(_rows(out))
    assert "mu_k" in doc["trends"] and "per 100 m" in doc["trends"]["mu_k"]["sentence"]
    assert doc["damping"].startswith("the damping is")
    assert (out / "friction_log.png").stat().st_size > 20_000
    fits = sorted((out / "fits").glob("window_*.png"))
    assert len(fits) == sum(1 for r in _rows(out) if r["kind"] == "startup")


def test_without_depth_channels_the_command_says_what_it_needs(log_csv, tmp_path, capsys):
    path, _ = log_csv
    status = main(["log", str(path), "--well", str(J_WELL), "--column", "time=Time",
                   "--column", "omega_td=Surface RPM", "--column", "tau_m=TD Torque",
                   "--out", str(tmp_path / "o"), "--workers", "0", "--no-progress"])
    err = capsys.readouterr().err
    assert status == 2
    assert "no bit_depth and no hole_depth column" in err and "--bit-depth" in err, err
