"""Every command-line mistake gets one line: a sweep of bad inputs over every subcommand.

Each case runs ``workflows.cli.main`` in this process and checks: exit status 2, nothing on
stdout, exactly one line on stderr that starts with ``error:`` and says what is wrong (the
expected fragment names the argument, the value or the limit), no traceback, and nothing
written to the output folder. A few run as real processes (``python -m harness``) too.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import harness
from workflows.cli import main

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("cli-errors")
    rec = harness.simulate({"nCells": 300}, stop_time=2.0)
    good = rec.save(d / "good.npz")
    data = good.read_bytes()
    (d / "truncated.npz").write_bytes(data[: len(data) // 2])
    np.savez(d / "foreign.npz", x=np.array([object()], dtype=object))  # another program's
    np.savez(d / "other.npz", time=np.arange(3.0), tau_m=np.zeros(3))   # no format entry
    (d / "bad.json").write_text("{not json")
    (d / "unknown-key.json").write_text(json.dumps({"name": "x", "colour": "red"}))
    (d / "mu-range.json").write_text(json.dumps(
        {"name": "x", "random": {"n": 4, "ranges": {"mu_s": [0.2, 5.0], "f_rat": [0.5, 0.6]}}}))
    (d / "enum.json").write_text(json.dumps({"name": "x", "fixed": {"normalForceModel": "soft"}}))
    (d / "f-rat.json").write_text(json.dumps({"name": "x", "grid": {"mu_s": [0.3], "f_rat": [1.5]}}))
    (d / "good.json").write_text(json.dumps({"name": "x", "fixed": {"nCells": 300},
                                             "stop_time": 2.0}))
    (d / "not-an-fmu.fmu").write_text("hello")
    return {p.stem: p for p in d.iterdir()} | {"dir": d}


def _cases(f: dict[str, Path]) -> list[tuple[list[str], str]]:
    out = str(f["dir"] / "out")
    good, spec = str(f["good"]), str(f["good.json"] if "good.json" in f else f["dir"] / "good.json")
    spec = str(f["dir"] / "good.json")
    return [
        # top level
        ([], "the following arguments are required: COMMAND"),
        (["simulat"], "invalid choice: 'simulat'"),
        # simulate
        (["simulate", "--set", "mu_s=abc", "--out", out], "--set mu_s=abc: mu_s = 'abc': expected a number"),
        (["simulate", "--set", "controlMode=foo", "--out", out], "controlMode = 'foo': expected one of pi, torqueInput, softTorque, zTorque, switching, speedInput"),
        (["simulate", "--set", "mu_z=0.3", "--out", out], "has no variable 'mu_z'; did you mean"),
        (["simulate", "--set", "mu_s", "--out", out], "--set 'mu_s': expected NAME=VALUE"),
        (["simulate", "--set", "mu_s=5", "--out", out], "mu_s = '5' is outside its limits [0, 1]"),
        (["simulate", "--set", "bitDepth=nan", "--out", out], "bitDepth = 'nan': expected a finite number"),
        (["simulate", "--set", "omega_td=1", "--out", out], "omega_td is an output of DrillString"),
        (["simulate", "--set", "nCells=1.5", "--out", out], "nCells = '1.5': expected a whole number"),
        (["simulate", "--set", "mu_s=0.3", "--set", "mu_s=0.4", "--out", out], "--set mu_s is given twice"),
        (["simulate", "--stop-time", "-5", "--out", out], "argument --stop-time: expected a number > 0, got '-5'"),
        (["simulate", "--step", "0", "--out", out], "argument --step: expected a number > 0, got '0'"),
        (["simulate", "--step", "-0.01", "--out", out], "argument --step: expected a number > 0"),
        (["simulate", "--stop-time", "5", "--step", "0.003", "--out", out], "--stop-time 5 is not a whole number of --step 0.003 steps"),
        (["simulate", "--stop-time", "1e9", "--out", out], "samples; at most"),
        (["simulate", "--snr", "10", "--out", out], "--snr 10 needs --record FILE"),
        (["simulate", "--seed", "3", "--out", out], "--seed 3 needs --snr DB"),
        (["simulate", "--snr", "nan", "--record", out + "/r.npz", "--out", out], "argument --snr: expected a finite number, got 'nan'"),
        (["simulate", "--fmu", "/nonexistent/x.fmu", "--out", out], "argument --fmu: /nonexistent/x.fmu: no such file"),
        (["simulate", "--fmu", str(f["not-an-fmu"]), "--out", out], "not a readable FMU"),
        (["simulate", "--bogus"], "unrecognized arguments: --bogus"),
        # campaign
        (["campaign"], "give a spec file and --out DIR"),
        (["campaign", "/nonexistent/spec.json", "--out", out], "/nonexistent/spec.json: no such file"),
        (["campaign", str(f["bad"]), "--out", out], "bad.json: Expecting property name"),
        (["campaign", str(f["unknown-key"]), "--out", out], "unknown key(s) ['colour']"),
        (["campaign", str(f["mu-range"]), "--out", out], "random.ranges.mu_s [0.2, 5]: mu_s = 5.0 is outside its limits [0, 1]"),
        (["campaign", str(f["enum"]), "--out", out], "normalForceModel = 'soft': expected one of gravity, softString"),
        (["campaign", str(f["f-rat"]), "--out", out], "f_rat = mu_k/mu_s must lie in (0, 1]"),
        (["campaign", spec, "--out", out, "--workers", "-1"], "argument --workers: expected a whole number >= 0, got '-1'"),
        (["campaign", spec, "--out", out, "--workers", "2", "--scheduler", "tcp://10.0.0.5:8786"], "--workers 2 and --scheduler tcp://10.0.0.5:8786: give one"),
        (["campaign", spec, "--out", out, "--scheduler", "localhost"], "argument --scheduler: expected an address such as tcp://"),
        (["campaign", spec, "--out", out, "--limit", "0"], "argument --limit: expected a whole number >= 1, got '0'"),
        (["campaign", spec, "--example"], "--example prints a template spec and takes no spec file or --out"),
        # estimate
        (["estimate", "/nonexistent.npz", "--method", "rdf"], "argument DATA: /nonexistent.npz: no such file"),
        (["estimate", good, "--method", "rdf", "--unit", "tau_m=rpm"], "--unit is for rig data (CSV, LAS, Parquet) with --well"),
        (["estimate", str(f["bad"]), "--method", "rdf"], "bad.json is rig data: give its well with --well WELL.toml"),
        (["estimate", str(f["bad"]), "--method", "rdf", "--well", str(ROOT / "examples" / "example_well.toml")], "unknown file type '.json'"),
        (["estimate", good, "--method", "rdf", "--sample-rate", "0"], "argument --sample-rate: expected a number > 0, got '0'"),
        (["estimate", str(f["truncated"]), "--method", "rdf"], "truncated.npz: not a readable drillstring-record/1 file"),
        (["estimate", str(f["foreign"]), "--method", "rdf"], "foreign.npz: not a readable drillstring-record/1 file"),
        (["estimate", str(f["other"]), "--method", "rdf"], "other.npz: not a drillstring-record/1 file"),
        (["estimate", good, "--method", "kalman"], "argument --method: invalid choice: 'kalman'"),
        (["estimate", good], "the following arguments are required: --method"),
        (["estimate", good, "--method", "rdf", "--ml-model", "estimators/ml/models/reference_well"], "--ml-model estimators/ml/models/reference_well is for --method ml"),
        (["estimate", good, "--method", "ml", "--ml-model", "/nonexistent/net"], "--ml-model /nonexistent/net: no trained network there"),
        # well
        (["well"], "the following arguments are required: SUBCOMMAND"),
        (["well", "show", "/nonexistent.toml"], "argument WELL.toml: /nonexistent.toml: no such file"),
        (["well", "show", str(f["bad"])], "bad.json: not valid TOML"),
        (["wells", "sample", "0", "--out", out], "argument N: expected a whole number >= 1, got '0'"),
        (["well", "sample", "3"], "the following arguments are required: --out"),
        (["wells", "sample", "3", "--out", out, "--seed", "-1"], "argument --seed: expected a whole number >= 0"),
        (["simulate", "--well", str(f["bad"]), "--out", out], "bad.json: not valid TOML"),
        (["ml-study", "--out", out, "--well", "/nonexistent.toml"], "argument --well: /nonexistent.toml: no such file"),
        # rdf
        (["rdf", "/nonexistent.npz"], "argument record: /nonexistent.npz: no such file"),
        (["rdf", good, "--torque", "bit"], "argument --torque: invalid choice: 'bit'"),
        (["rdf", str(f["foreign"])], "foreign.npz: not a readable drillstring-record/1 file"),
        # compare
        (["compare", "--out", out, "--snr", "nan"], "argument --snr: expected a finite number, got 'nan'"),
        (["compare", "--out", out, "--runs", "0"], "argument --runs: expected a whole number >= 1, got '0'"),
        (["compare", "--out", out, "--duration", "700"], "--duration 700 is longer than --observer-duration 600"),
        (["compare", "--out", out, "--duration", "0.005"], "--duration 0.005 is not a whole number of sample step 0.01 steps"),
        (["compare", "--out", out, "--case", "3"], "argument --case: invalid choice: '3'"),
        (["compare", "--out", out, "--case", "1", "--case", "1"], "--case: each once"),
        (["compare", "--out", out, "--method", "rdf", "--ml-model", "x"], "--ml-model x is for --method ml, which is not run"),
        (["compare", "--out", out, "--workers", "1", "--scheduler", "tcp://h:1"], "give one"),
        (["compare", "--runs", "3"], "the following arguments are required: --out"),
        (["compare", "--out", out, "--first-seed", "-1"], "argument --first-seed: expected a whole number >= 0"),
        # ml-study
        (["ml-study", "--out", out, "--scale", "0"], "argument --scale: expected a number > 0, got '0'"),
        (["ml-study", "--out", out, "--folds", "1"], "argument --folds: expected a whole number >= 2, got '1'"),
        (["ml-study", "--out", out, "--case-runs", "1"], "argument --case-runs: expected a whole number >= 2"),
        (["ml-study", "--out", out, "--lr", "nan"], "argument --lr: expected a number > 0, got 'nan'"),
        (["ml-study", "--out", out, "--steps", "0"], "argument --steps: expected a whole number >= 1"),
    ]


def test_every_mistake_gets_one_line_and_nothing_is_done(files, capsys):
    cases = _cases(files)
    assert len(cases) >= 40
    commands = {c[0][0] for c in cases if c[0]}
    assert commands >= {"simulate", "campaign", "estimate", "rdf", "compare", "ml-study", "well"}
    bad = []
    for argv, fragment in cases:
        status = main(argv)
        got = capsys.readouterr()
        lines = got.err.strip().splitlines()
        ok = (status == 2 and not got.out and len(lines) == 1 and lines[0].startswith("error: ")
              and fragment in lines[0] and "Traceback" not in got.err)
        if not ok:
            bad.append(f"{argv}: status {status}, stdout {got.out!r}, stderr {got.err!r}")
    assert bad == [], "\n".join(bad)
    assert not (files["dir"] / "out").exists()  # no mistake started any work


def test_real_processes_print_one_line_and_debug_shows_the_traceback(files):
    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "harness", *args], capture_output=True,
                              text=True, timeout=120, cwd=ROOT)

    r = run("estimate", str(files["truncated"]), "--method", "rdf")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: ") and "Traceback" not in r.stderr
    r = run("--debug", "estimate", str(files["truncated"]), "--method", "rdf")
    assert r.returncode == 2 and "Traceback (most recent call last)" in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("error: ")


def test_a_refused_record_is_one_line(files, capsys):
    """An estimator that cannot use a record says why in one line (here: random numbers)."""
    rec = harness.simulate({"nCells": 300}, stop_time=70.0)
    rng = np.random.default_rng(0)
    noise = rec.__class__(time=rec.time, tau_m=rng.normal(size=rec.time.size) * 1e9,
                          omega_td=rng.normal(size=rec.time.size) * 1e3, tau_surface=None,
                          sample_rate=rec.sample_rate, start_values=rec.start_values,
                          parameters=rec.parameters, calculated=rec.calculated)
    path = noise.save(files["dir"] / "random.npz")
    for method in ("observer", "rdf", "ml", "baseline"):
        status = main(["estimate", str(path), "--method", method])
        got = capsys.readouterr()
        lines = got.err.strip().splitlines()
        assert status == 2 and len(lines) == 1 and lines[0].startswith("error: "), (method, got)
        assert "Traceback" not in got.err and "unexpected" not in got.err, (method, got)
