"""The prior of wells (harness/well_prior.py, docs/well-prior.md): reproducible draws, every
range, the class shares, well files that read and show, draws that simulate, and campaigns
over the prior (harness/campaign_wells.py).

The checks read the written files back (read_well_file, the survey CSV) and derive what they
test from them: dogleg severity from the stations by the minimum-curvature formula, the class
of a well from its survey and bit depth, the shares from the prior's probabilities.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import harness
from harness.campaign import execute_runs
from harness.units import RPM
from harness.well import Survey
from harness.well_file import read_well_file
from harness.well_prior import (COLLAR_ID, COLLAR_OD, DRILL_PIPE, HWDP, INCH, WellPrior,
                                WellPriorError, sample, write_sample)

REPO = Path(__file__).resolve().parent.parent
PRIOR = WellPrior()


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """400 wells of seed 11, written and read back."""
    out = write_sample(400, tmp_path_factory.mktemp("prior"), seed=11)
    return out, [read_well_file(f) for f in out.files]


def _stations(wf) -> np.ndarray:
    s = Survey.from_csv(wf.survey)
    return np.column_stack([s.md, np.degrees(s.inc), np.degrees(s.azi)])


def _dogleg_per_30m(st: np.ndarray) -> np.ndarray:
    """Dogleg severity [deg/30 m] between stations (the minimum-curvature dogleg angle)."""
    i1, i2 = np.radians(st[:-1, 1]), np.radians(st[1:, 1])
    da = np.radians(st[1:, 2] - st[:-1, 2])
    cos_dl = np.cos(i2 - i1) - np.sin(i1) * np.sin(i2) * (1 - np.cos(da))
    return np.degrees(np.arccos(np.clip(cos_dl, -1, 1))) * 30.0 / np.diff(st[:, 0])


def test_the_same_seed_writes_the_same_files_and_another_seed_others(tmp_path):
    a = write_sample(12, tmp_path / "a", seed=5)
    b = write_sample(12, tmp_path / "b", seed=5)
    c = write_sample(12, tmp_path / "c", seed=6)
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "b").iterdir())
    assert len(names) == 2 * 12 + 1 and "well_0000.toml" in names and "survey_0011.csv" in names
    for name in names:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    assert all((tmp_path / "a" / f"well_{i:04d}.toml").read_text()
               != (tmp_path / "c" / f"well_{i:04d}.toml").read_text() for i in range(12))
    assert a.wells == b.wells and a.wells != c.wells
    assert sample(5, 5) == a.wells[:5]  # a well depends on (seed, index), not on n


def test_the_files_hold_exactly_what_was_drawn(drawn):
    out, files = drawn
    index = json.loads(out.index.read_text())
    assert index["n"] == 400 and index["seed"] == 11 and index["prior"] == PRIOR.to_dict()
    for w, wf, entry in zip(out.wells, files, index["wells"]):
        assert (wf.name, wf.bit_depth, wf.normal_force_model) == (w.name, w.bit_depth,
                                                                  w.normal_force_model)
        assert (wf.omega_c, wf.k_t, wf.mu_s, wf.mu_k) == (w.omega_c, w.k_t, w.mu_s, w.mu_k)
        assert (wf.J_TD, wf.kp, wf.ki, wf.setpoint_time_constant, wf.set_point) == (
            w.J_TD, w.kp, w.ki, w.setpoint_time_constant, w.set_point)
        assert wf.mud_density == (w.mud_density if w.normal_force_model == "softString" else None)
        for s, d in zip(wf.sections, w.sections):
            assert (s.name, s.od, s.id, s.G, s.rho) == (d.name, d.od, d.id, d.G, d.rho)
            assert s.length == pytest.approx(d.length, rel=1e-12)
        assert np.allclose(_stations(wf), np.array(w.stations), rtol=1e-14, atol=1e-12)
        assert entry["file"] == wf.path.name and entry["survey"] == wf.survey.name
        assert entry["classes"] == w.classes and entry["mu_k"] == w.mu_k


def _in(value: float, bounds, unit: float = 1.0) -> bool:
    lo, hi = bounds
    return lo / unit * (1 - 1e-12) <= value / unit <= hi / unit * (1 + 1e-12)


def test_every_drawn_value_lies_in_its_range(drawn):
    out, files = drawn
    for w, wf in zip(out.wells, files):
        assert _in(wf.bit_depth, PRIOR.bit_depth)
        assert _in(wf.omega_c, PRIOR.omega_c) and _in(wf.k_t, PRIOR.k_t)
        assert _in(wf.mu_s, PRIOR.mu_s) and _in(wf.mu_k / wf.mu_s, PRIOR.f_rat)
        assert _in(wf.J_TD, PRIOR.J_TD) and _in(wf.setpoint_time_constant,
                                                PRIOR.setpoint_time_constant)
        assert _in(wf.set_point, PRIOR.set_point)
        # kp, ki are rounded to 100 N.m.s/rad, N.m/rad: their ratios within that of the range
        assert _in(wf.kp / wf.J_TD, (PRIOR.kp_per_J[0] - 50 / wf.J_TD,
                                     PRIOR.kp_per_J[1] + 50 / wf.J_TD))
        assert _in(wf.ki / wf.kp, (PRIOR.ki_per_kp[0] - 100 / wf.kp,
                                   PRIOR.ki_per_kp[1] + 100 / wf.kp))
        if wf.normal_force_model == "softString":
            assert _in(wf.mud_density, PRIOR.mud_density)
        _check_string(wf)


def _inches(metres: float) -> float:
    return round(metres / INCH, 6)


def _check_string(wf) -> None:
    secs = wf.sections
    assert 2 <= len(secs) <= 5
    assert [s.name for s in secs][0] == "BHA" and secs[-1].name.startswith("DP ")
    for s in secs:
        assert _in(s.G, PRIOR.shear_modulus) and _in(s.rho, PRIOR.density)
        assert s.length > 0
    bha = secs[0]
    assert _inches(bha.od) in COLLAR_OD and _inches(bha.id) in COLLAR_ID
    assert _in(bha.length, PRIOR.bha_length)
    pipes = [s for s in secs if s.name.startswith("DP ")]
    for p in pipes:
        od = _inches(p.od)
        assert od in DRILL_PIPE and any(math.isclose(p.id / INCH, i) for i in DRILL_PIPE[od])
        assert od <= bha.od / INCH - PRIOR.pipe_below_bha
    assert [p.od for p in pipes] == sorted(p.od for p in pipes)  # the smaller pipe below
    for s in secs:
        if s.name == "HWDP":
            assert _in(s.length, PRIOR.hwdp_length)
            assert s.od == pipes[0].od and math.isclose(s.id / INCH, HWDP[_inches(s.od)])
        if s.name == "collars":
            assert _in(s.length, PRIOR.collar_length) and s.od <= bha.od


def test_surveys_reach_beyond_the_bit_with_realistic_doglegs(drawn):
    out, files = drawn
    for w, wf in zip(out.wells, files):
        st = _stations(wf)
        assert st[0, 0] == 0.0 and st[-1, 0] >= 1.1 * wf.bit_depth
        assert np.all(np.diff(st[:, 0]) <= PRIOR.station_spacing + 1e-9)
        dls = _dogleg_per_30m(st)
        inc_at_bit = math.degrees(float(Survey.from_csv(wf.survey).inclination(wf.bit_depth)))
        below = st[st[:, 0] >= wf.bit_depth, 1]  # the bit is in the last straight part
        assert np.ptp(below) < 1e-9 or w.shape == "vertical"
        if w.shape == "vertical":
            assert st[:, 1].max() <= PRIOR.vertical_drift[1] and dls.max() < 1.0
        else:
            assert dls.max() <= PRIOR.build_rate[1] * (1 + 1e-3)
        if w.shape == "horizontal":
            assert _in(inc_at_bit, PRIOR.lateral_inclination)
        if w.shape == "J":
            assert _in(inc_at_bit, PRIOR.j_inclination)
        if w.shape == "S":
            assert inc_at_bit <= st[:, 1].max() - 10.0 + 1e-9
            assert _in(st[:, 1].max(), PRIOR.s_inclination)
        # what the well file reader says of a bit 10% deeper: the survey reaches it
        assert wf.at_depth(1.1 * wf.bit_depth).bit_depth == pytest.approx(1.1 * wf.bit_depth)


def _binomial_ok(count: int, n: int, p: float) -> bool:
    return abs(count - n * p) <= 4.0 * math.sqrt(n * p * (1 - p)) + 1


def test_class_labels_follow_from_the_well_and_their_shares_from_the_prior():
    wells = sample(2000, seed=2)
    n = len(wells)
    for w in wells:
        max_inc = max(inc for _, inc, _ in w.stations)
        derived = ("horizontal" if max_inc >= 85 else "vertical" if max_inc <= 3 else "deviated")
        assert w.trajectory == derived
        assert w.depth_class == ("deep" if w.bit_depth >= 3000.0 else "shallow")
    shape_counts = {s: sum(w.shape == s for w in wells) for s in PRIOR.shape_shares}
    for shape, share in PRIOR.shape_shares.items():
        assert _binomial_ok(shape_counts[shape], n, share), shape_counts
    lo, hi = PRIOR.bit_depth
    p_deep = (hi - PRIOR.deep_from) / (hi - lo)  # uniform bit depth: 0.6
    assert _binomial_ok(sum(w.depth_class == "deep" for w in wells), n, p_deep)
    assert _binomial_ok(sum(w.normal_force_model == "softString" for w in wells), n,
                        PRIOR.soft_string_share)
    # three optional sections, each with probability 1/2: 2 + Binomial(3, 1/2) sections
    for k, p in {2: 1 / 8, 3: 3 / 8, 4: 3 / 8, 5: 1 / 8}.items():
        assert _binomial_ok(sum(len(w.sections) == k for w in wells), n, p)


def test_the_friction_ranges_are_ds1s():
    from workflows.ml_datasets import PAPER_DATASETS

    assert PRIOR.mu_s == PAPER_DATASETS["ds1"].mu_s and PRIOR.f_rat == PAPER_DATASETS["ds1"].f_rat


@pytest.mark.parametrize("change, needle", [
    ({"bit_depth": (800.0, 6000.0)}, "bit_depth from 800 m: a horizontal well needs 790 m"),
    ({"mud_density": (1000.0, 8000.0)}, "mud_density up to 8000 kg/m3 must stay below"),
    ({"shape_shares": {"vertical": 1.0}}, "shape_shares"),
    ({"k_t": (0.2, 0.1)}, "k_t = [0.2, 0.1]: need finite 0 <= low <= high"),
    ({"pipe_od": (7.0, 8.0)}, "pipe_od (7.0, 8.0) in holds no drill-pipe size"),
    ({"bha_length": (60.0, 800.0)}, "leaves less than 100 m of drill pipe above the longest"),
    ({"station_spacing": 0.0}, "station_spacing = 0.0 m and deep_from = 3000.0 m must be > 0"),
])
def test_a_prior_that_cannot_give_sensible_wells_is_refused(change, needle):
    with pytest.raises(WellPriorError, match=needle.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]")):
        WellPrior(**change)
    with pytest.raises(WellPriorError, match="unknown key 'bit_dept'"):
        WellPrior.from_dict({"bit_dept": [1000, 2000]})
    with pytest.raises(WellPriorError, match=r"prior.deep_from = 'deep': expected a number"):
        WellPrior.from_dict({"deep_from": "deep"})
    assert WellPrior.from_dict(WellPrior(bit_depth=(1500.0, 2500.0)).to_dict()) == WellPrior(
        bit_depth=(1500.0, 2500.0))


def test_draws_simulate_from_rest_and_turn_with_their_coulomb_torque(drawn):
    """50 draws, 60 s from rest at their set-point, at their bit depth and 10% deeper: no FMU
    error; the top drive's stability margin is what docs/well-prior.md says.

    Where every node turns faster than omega_c over the last 30 s (min_omega is the slowest
    node), the friction is mu_k*F_N everywhere, so the mean surface torque is mu_k*C plus the
    damping torque at the mean speed plus the change of the string's angular momentum over
    the window, dL/T, bounded by int(rho*J) times the speed swings at both ends over T. C and
    int(rho*J) come from the Python well model (its own integration of the normal force, not
    the FMU's)."""
    out, files = drawn
    errors = []
    for wf in files[:50]:
        for at in (wf, wf.at_depth(1.1 * wf.bit_depth)):
            rec, truth = harness.simulate_with_truth(at.simulation_start_values(), 60.0, 10.0)
            well = at.well()
            assert 4 * rec.calculated["solverStep"] * (wf.kp + well.sections[0].Z) < 0.2 * wf.J_TD
            last = rec.time > 30.0
            if not np.all(truth.min_omega[last] > wf.omega_c):
                continue
            torque = well.steady_surface_torque(wf.mu_k, float(np.mean(rec.omega_td[last])),
                                                wf.k_t)
            swing = np.ptp(rec.omega_td[last]) + np.ptp(truth.omega_bit[last])
            momentum = well.damping_integral() * swing / 30.0
            error = float(np.mean(rec.tau_surface[last])) - torque
            assert abs(error) <= momentum, (wf.name, error, momentum)
            errors.append(abs(error) / torque)
    assert len(errors) >= 20 and float(np.median(errors)) < 0.005


def test_well_show_and_the_command(tmp_path, drawn, capsys):
    from workflows.cli import main

    out, _ = drawn
    shown = {}
    for w, f in zip(out.wells, out.files):  # one well of each shape
        if w.shape not in shown:
            assert main(["well", "show", str(f), "--out", str(tmp_path / w.name)]) == 0
            shown[w.shape] = capsys.readouterr().out
    assert set(shown) == set(PRIOR.shape_shares)
    assert all("Coulomb integral C" in text for text in shown.values())
    r = subprocess.run([sys.executable, "-m", "harness", "wells", "sample", "3", "--out",
                        str(tmp_path / "cli"), "--seed", "11"], capture_output=True, text=True,
                       cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("well_0000: bit ") and f"{out.wells[0].bit_depth:7.1f} m" in lines[0]
    assert f"{out.wells[2].trajectory}/{out.wells[2].depth_class}" in lines[2]
    assert str(tmp_path / "cli") in lines[-1]
    assert (tmp_path / "cli" / "well_0001.toml").read_text() == out.files[1].read_text()
    r = subprocess.run([sys.executable, "-m", "harness", "well", "sample", "0", "--out",
                        str(tmp_path)], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 2 and "argument N: expected a whole number >= 1" in r.stderr


def _spec(tmp_path: Path, wells: dict, **extra) -> harness.CampaignSpec:
    path = tmp_path / "spec.json"
    path.write_text(json.dumps({"name": "over-the-prior", "wells": wells, "stop_time": 4.0,
                                "sample_rate": 10.0, **extra}))
    return harness.CampaignSpec.load(path)


def test_a_campaign_over_the_prior_runs_resumes_and_names_runs_by_content(tmp_path,
                                                                           monkeypatch):
    spec = _spec(tmp_path, {"prior": {"n": 3, "seed": 4}, "dir": "wells"},
                 noise={"snr_db": 10.0}, seeds=[0, 1])
    draws = sample(3, 4)
    runs = spec.runs()
    assert len(runs) == 6 and (tmp_path / "wells" / "well_0002.toml").is_file()
    for run in runs:  # wells outer, seeds inner; the draw's start values, friction, set-point
        w = draws[run.index // 2]
        sv = run.start_values
        assert run.well["name"] == w.name and run.well["classes"] == w.classes
        assert (sv["bitDepth"], sv["mu_s"], sv["mu_k"], sv["omega_sp"]) == (
            w.bit_depth, w.mu_s, w.mu_k, w.set_point)
        assert sv["nMidSections"] == len(w.sections) - 2
    monkeypatch.setattr(harness.campaign_wells, "WELLS_DIR", tmp_path / "default")
    (tmp_path / "x").mkdir()
    elsewhere = _spec(tmp_path / "x", {"prior": {"n": 3, "seed": 4}}, noise={"snr_db": 10.0},
                      seeds=[0, 1])
    default_survey = Path(elsewhere.runs()[0].start_values["surveyFile"])
    assert default_survey.parent.parent == tmp_path / "default"
    assert runs[0].start_values["surveyFile"] != elsewhere.runs()[0].start_values["surveyFile"]
    assert [r.id for r in elsewhere.runs()] == [r.id for r in runs]  # ids by content
    again = harness.CampaignSpec.from_dict(spec.to_dict())
    assert [r.id for r in again.runs()] == [r.id for r in runs]
    summary = harness.run_campaign(spec, tmp_path / "out", serial=True, progress=False)
    assert (summary.n_done, summary.n_failed) == (6, 0)
    records = list(harness.Campaign(spec, tmp_path / "out").records())
    assert [rec.meta["well"]["name"] for rec, _ in records] == [w.name for w in draws
                                                                for _ in (0, 1)]
    assert [rec.parameter("bitDepth") for rec, _ in records[::2]] == [w.bit_depth for w in draws]
    resumed = harness.run_campaign(spec, tmp_path / "out", serial=True, progress=False)
    assert (resumed.skipped, resumed.session_ok) == (6, 0)


def test_a_worker_without_the_survey_writes_it_and_the_spec_overrides_the_draw(tmp_path):
    spec = _spec(tmp_path, {"prior": {"n": 2, "seed": 9, "bit_depth": [1200.0, 1500.0]},
                            "dir": "wells"},
                 random={"n": 2, "seed": 1, "ranges": {"mu_s": [0.3, 0.4], "f_rat": [0.5, 0.6]}})
    runs = spec.runs()
    assert len(runs) == 4 and all(1200.0 <= r.start_values["bitDepth"] <= 1500.0 for r in runs)
    for run in runs:
        assert run.start_values["mu_k"] == pytest.approx(run.point["f_rat"] * run.point["mu_s"])
    survey = Path(runs[0].start_values["surveyFile"])
    text = survey.read_text()
    survey.unlink()  # as on a worker of another machine
    [res] = execute_runs(str(harness.fmu.default_fmu()), runs[:1])
    assert res.ok, res.error
    assert survey.read_text() == text
    survey.write_text(text.replace("MD,", "md,", 1) + "\n")
    [res] = execute_runs(str(harness.fmu.default_fmu()), runs[1:2])
    assert not res.ok and "differs from the survey of the campaign's well" in res.error


def test_wells_key_mistakes_are_named(tmp_path):
    with pytest.raises(ValueError, match="either well .* or wells"):
        harness.CampaignSpec.from_dict({"name": "x", "well": "a.toml",
                                        "wells": {"prior": {"n": 2}}})
    with pytest.raises(ValueError, match="wells.prior: unknown key 'depth'"):
        harness.CampaignSpec.from_dict({"name": "x", "wells": {"prior": {"n": 2, "depth": 1}}})
    with pytest.raises(ValueError, match="wells.prior: give n"):
        harness.CampaignSpec.from_dict({"name": "x", "wells": {"prior": {"seed": 2}}})
    with pytest.raises(harness.WellFileError, match="cannot read the well file"):
        _spec(tmp_path, ["nowhere.toml"])  # type: ignore[arg-type]
    example = REPO / "examples" / "example_well.toml"
    files = _spec(tmp_path, [str(example), str(REPO / "examples" / "wells" / "j_shaped.toml")])
    assert [r.well["name"] for r in files.runs()] == ["Example well", "J-shaped well"]
