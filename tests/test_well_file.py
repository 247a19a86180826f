"""The well file: what it maps to, its units, every refusal in one line, and that the FMU and
the Python string model agree on the well it describes."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import harness
from harness.well import Survey
from harness.well_file import WellFileError, read_well_file

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "examples" / "example_well.toml"
INCH = 0.0254


def test_the_example_maps_onto_the_fmu_parameters():
    wf = read_well_file(EXAMPLE)
    sv = wf.start_values()
    # from the bit up in the file: BHA, HWDP, drill pipe -> bha, midSection[1], pipe
    assert sv["nMidSections"] == 1
    assert sv["bha.length"] == 180.0 and sv["bha.od"] == pytest.approx(8 * INCH, rel=1e-15)
    assert sv["bha.id"] == pytest.approx(2.8125 * INCH, rel=1e-15)
    assert sv["midSection[1].length"] == 150.0 and sv["midSection[1].id"] == pytest.approx(3 * INCH)
    assert sv["pipe.od"] == pytest.approx(5 * INCH) and sv["pipe.id"] == 0.1086
    assert "pipe.length" not in sv  # the FMU makes it bitDepth minus the sections below
    assert sv["omega_c"] == pytest.approx(14 * 2 * math.pi / 60, rel=1e-15)
    assert sv["surveyFile"] == str((REPO / "examples" / "example_survey.csv").resolve())
    assert sv["normalForceModel"] == "softString" and sv["mudDensity"] == 1250.0
    assert "mu_s" not in sv and "mu_k" not in sv  # the unknowns are never metadata
    assert wf.simulation_start_values()["mu_s"] == 0.30
    well = wf.well()
    assert [s.length for s in well.sections] == pytest.approx([1970.0, 150.0, 180.0])


def test_the_fmu_builds_the_string_the_file_describes(runner):
    """The FMU's own travel time and string length (computed in C from the start values)
    against the Python string model's."""
    wf = read_well_file(EXAMPLE)
    rec = harness.simulate({**wf.simulation_start_values(), "mu_s": 0.17, "mu_k": 0.17},
                           stop_time=1.0, sample_rate=100.0, fmu=runner)
    well = wf.well()
    step = rec.calculated["solverStep"]
    assert abs(rec.calculated["travelTime"] - well.travel_time) <= len(well.sections) * step
    assert rec.calculated["stringLengthModel"] == pytest.approx(2300.0, abs=3 * 2921 * step)


def test_steady_rotation_torque_is_mu_k_times_the_coulomb_integral(runner):
    """Without velocity weakening (mu_s = mu_k) at 120 rpm the string rotates steadily: the
    surface torque is mu_k*C + k_t*omega*int(rho*J) with C from the well file's Python model
    (its own integration of the soft-string normal force), not from the FMU."""
    wf = read_well_file(EXAMPLE)
    omega = 4 * math.pi
    rec = harness.simulate({**wf.simulation_start_values(), "mu_s": 0.17, "mu_k": 0.17,
                            "omega_sp": omega}, stop_time=60.0, sample_rate=100.0, fmu=runner)
    sel = rec.time >= 40.0
    assert np.ptp(rec.omega_td[sel]) < 1e-3 * omega  # steady
    well = wf.well()
    expected = well.steady_surface_torque(0.17, float(np.mean(rec.omega_td[sel])), wf.k_t)
    assert np.mean(rec.tau_surface[sel]) == pytest.approx(expected, rel=5e-3)


def test_survey_position_is_the_arc_of_a_constant_build():
    """Vertical to 300 m, then a circular arc of build rate 3 deg/30 m to 60 deg: an arc of
    radius R gives north R*(1 - cos(inc)) and TVD 300 + R*sin(inc)."""
    build = math.radians(3.0) / 30.0
    R = 1.0 / build
    end = 300.0 + math.radians(60.0) / build
    s = Survey.from_stations([[0, 0, 0], [300, 0, 0], [end, 60, 0], [end + 500, 60, 0]])
    for inc_deg in (10.0, 35.0, 60.0):
        inc = math.radians(inc_deg)
        n, e, d = s.position(300.0 + inc / build)
        assert n == pytest.approx(R * (1 - math.cos(inc)), rel=1e-12)
        assert e == pytest.approx(0.0, abs=1e-9)
        assert d == pytest.approx(300.0 + R * math.sin(inc), rel=1e-12)
    n, e, d = s.position(end + 500.0)  # then straight along the 60 deg tangent
    assert d == pytest.approx(300.0 + R * math.sin(math.radians(60)) + 250.0, rel=1e-12)


def _write(tmp_path: Path, text: str, survey: str | None = None) -> Path:
    (tmp_path / "s.csv").write_text(survey or "MD,inc,azi\n0,0,0\n500,0,0\n1500,30,10\n3000,30,10\n")
    p = tmp_path / "w.toml"
    p.write_text(text)
    return p


GOOD = """\
name = "t"
bit_depth = 2000.0
survey = "s.csv"
[friction]
omega_c = 1.4
k_t = 0.1
[top_drive]
J = 2900.0
[[section]]
name = "BHA"
length = 200.0
od = 0.2
id = 0.07
G = 67e9
rho = 7850.0
[[section]]
name = "pipe"
od = "5 in"
id = 0.1
G = 61e9
rho = 7850.0
"""


@pytest.mark.parametrize("edit, needle", [
    (("bit_depth = 2000.0", "bit_dept = 2000.0"), "unknown key 'bit_dept'; did you mean 'bit_depth'?"),
    (("[friction]", "[friction]\nomega = 1.0"), "unknown key 'friction.omega'; did you mean 'friction.omega_c'?"),
    (("length = 200.0", "length = 2200.0"), "add up to 2200 m, not less than bit_depth = 2000 m"),
    (("id = 0.07", "id = 0.25"), "section[1].id = 0.25 m must be below section[1].od = 0.2 m"),
    (("bit_depth = 2000.0", "bit_depth = 3500.0"), "ends at MD 3000 m, above the bit at bit_depth = 3500 m"),
    (('od = "5 in"', 'od = "5 kg"'), "section[2].od = '5 kg': unit 'kg' is of dimension [mass], not a length"),
    (('od = "5 in"', 'od = "5 zorks"'), "section[2].od = '5 zorks': unknown unit 'zorks'"),
    (('od = "5 in"', 'od = "5 km"'), "section[2].od = '5 km' (5000 m): must be <= 2 m (the model's limit for pipe.od)"),
    (("k_t = 0.1\n", ""), "missing key 'friction.k_t'"),
    (("J = 2900.0", "J = -1.0"), "top_drive.J = -1.0: must be > 0"),
    (("bit_depth = 2000.0", "bit_depth = 2e5"), "must be <= 20000 m (the model's limit for bitDepth)"),
    (('name = "pipe"\n', 'name = "pipe"\nlength = 100.0\n'), "the last section ('pipe') runs to the surface"),
    (("[friction]", '[normal_force]\nmodel = "softstring"\n[friction]'), "did you mean 'softString'?"),
    (("[friction]", '[normal_force]\nmodel = "softString"\n[friction]'), "missing key 'normal_force.mud_density'"),
    (("[friction]", "[normal_force]\nmud_density = 8000.0\nmodel = \"softString\"\n[friction]"),
     "mud_density = 8000 kg/m3 must be below the density of section 'BHA'"),
    (("k_t = 0.1", "k_t = 0.1\nmu_s = 0.2\nmu_k = 0.3"), "friction.mu_k = 0.3 must not exceed friction.mu_s = 0.2"),
    (("name = \"t\"", "name = t"), "not valid TOML"),
    # the model's limits (issue 28): its grid, and the XML's lower limits as well as upper
    (("G = 67e9", "G = 1e-3"), "section[1].G = 0.001 (0.001 Pa): no drill-string material has "
                               "a G outside [1e+09, 5e+11] Pa"),
    (("G = 61e9", "G = 67"), "section[2].G = 67 (67 Pa): no drill-string material"),
    (("rho = 7850.0", "rho = 7.85"), "section[1].rho = 7.85 (7.85 kg/m3): no drill-string"),
    (("length = 200.0", "length = 0.01"), "bha.length = 0.01 m is shorter than half a grid "
                                          "step (1.04338 m at nCells = 1000)"),
    (("bit_depth = 2000.0", "bit_depth = 0.5"), "must be >= 1 m (the model's limit for bitDepth)"),
])
def test_every_mistake_is_one_line_naming_key_value_and_limit(tmp_path, edit, needle):
    text = GOOD.replace(*edit, 1)
    assert text != GOOD
    with pytest.raises(WellFileError) as exc:
        read_well_file(_write(tmp_path, text))
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg and msg.startswith(str(tmp_path)), msg


def test_a_byte_order_mark_is_read_past(tmp_path):
    """A well file saved with a UTF-8 byte-order mark (Windows editors) is the same file."""
    plain = read_well_file(_write(tmp_path, GOOD))
    p = tmp_path / "w.toml"
    p.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    assert read_well_file(p).start_values() == plain.start_values()


def test_the_fmu_grid_is_counted_as_the_fmu_counts_it(tmp_path, runner):
    """Well.fmu_grid_size mirrors ds_string_create: for pipe.G = 1e-3 Pa (a wave speed of
    0.36 mm/s) it gives the node count DrillString.fmu reports when it refuses the string, and
    for the good string the grid the FMU builds (nodes and solver step)."""
    from harness.fmu import FmuError
    from harness.well import Well

    start = read_well_file(_write(tmp_path, GOOD)).start_values()
    soft = {**start, "pipe.G": 1e-3}
    nodes = Well.from_parameters(soft).fmu_grid_size(1000)[0]
    with pytest.raises(FmuError, match=f"nCells = 1000 gives {nodes} grid nodes, outside"):
        runner.start(soft)
    with pytest.raises(ValueError, match="would have 1.01e"):
        Well.from_parameters(soft).fmu_grid(1000)
    runner.start(start)
    calc = runner.calculated_parameters()
    assert Well.from_parameters(start).fmu_grid(1000) == (calc["nNodes"], calc["solverStep"])


def test_a_section_table_instead_of_an_array_is_named(tmp_path):
    one = GOOD[:GOOD.index("[[section]]")] + "[section]\nname = \"BHA\"\nod = 0.2\n"
    with pytest.raises(WellFileError, match="must be an array of tables: write each one as"):
        read_well_file(_write(tmp_path, one))


def test_a_malformed_or_missing_survey_is_named(tmp_path):
    with pytest.raises(WellFileError, match="line 3: expected 3 numbers"):
        read_well_file(_write(tmp_path, GOOD, "MD,inc,azi\n0,0,0\n500,0\n"))
    p = _write(tmp_path, GOOD.replace('"s.csv"', '"nowhere.csv"'))
    with pytest.raises(WellFileError, match="survey = 'nowhere.csv': no such file"):
        read_well_file(p)


def test_well_show_prints_and_draws(tmp_path):
    r = subprocess.run([sys.executable, "-m", "harness", "well", "show", str(EXAMPLE), "--out",
                        str(tmp_path)], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "T = sum L/c = 0.8221 s" in r.stdout and "Coulomb integral C" in r.stdout
    assert "midSection[1].length = 150.0" in r.stdout
    for name in ("well_path.png", "normal_force.png"):
        assert (tmp_path / name).stat().st_size > 20_000
    bad = _write(tmp_path, GOOD.replace("bit_depth", "bit_dept"))
    r = subprocess.run([sys.executable, "-m", "harness", "well", "show", str(bad)],
                       capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "did you mean" in r.stderr


def test_simulate_with_a_well_file_and_an_override(tmp_path):
    r = subprocess.run([sys.executable, "-m", "harness", "simulate", "--well", str(EXAMPLE),
                        "--set", "bitDepth=2200", "--stop-time", "10", "--out", str(tmp_path),
                        "--record", str(tmp_path / "r.npz")],
                       capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr
    rec = harness.load_record(tmp_path / "r.npz")
    assert rec.parameter("bitDepth") == 2200.0 and rec.parameter("nMidSections") == 1
    assert rec.true_friction["mu_s"] == 0.30 and rec.parameter("normalForceModel") == "softString"
    no_pi = _write(tmp_path, GOOD)  # no kp, ki, set-point filter: the PI cannot be simulated
    r = subprocess.run([sys.executable, "-m", "harness", "simulate", "--well", str(no_pi),
                        "--out", str(tmp_path)], capture_output=True, text=True, cwd=REPO,
                       timeout=120)
    assert r.returncode != 0 and "gives no kp, ki, setpointTimeConstant" in r.stderr
    assert "Traceback" not in r.stderr


def test_a_campaign_spec_takes_its_well_from_a_well_file(tmp_path):
    spec_path = tmp_path / "spec.json"
    (tmp_path / "w.toml").write_text(EXAMPLE.read_text().replace(
        '"example_survey.csv"', f'"{EXAMPLE.parent / "example_survey.csv"}"'))
    spec_path.write_text('{"name": "wellcamp", "well": "w.toml", "fixed": {"bitDepth": 2250.0},'
                         ' "random": {"n": 2, "seed": 1, "ranges": {"mu_s": [0.3, 0.4],'
                         ' "f_rat": [0.5, 0.6]}}, "stop_time": 5.0}')
    spec = harness.CampaignSpec.load(spec_path)
    assert spec.well == str(tmp_path / "w.toml")
    runs = spec.runs()
    for run in runs:  # the well file's values, fixed over them, f_rat's mu_k over the assumed one
        sv = run.start_values
        assert sv["nMidSections"] == 1 and sv["bitDepth"] == 2250.0
        assert sv["mu_k"] == pytest.approx(run.point["f_rat"] * sv["mu_s"])
    summary = harness.run_campaign(spec, tmp_path / "out", serial=True, progress=False)
    assert summary.n_done == 2
    rec, _ = next(iter(harness.Campaign(spec, tmp_path / "out").records()))
    assert rec.parameter("normalForceModel") == "softString" and rec.parameter("bitDepth") == 2250.0
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "well": "nowhere.toml"}')
    with pytest.raises(WellFileError, match="cannot read the well file"):
        harness.CampaignSpec.load(bad)


def test_at_depth_lengthens_the_drill_pipe_only():
    wf = read_well_file(EXAMPLE)
    deeper = wf.at_depth(2650.0)
    assert deeper.bit_depth == 2650.0 and wf.bit_depth == 2300.0
    assert [s.length for s in deeper.sections] == [180.0, 150.0, 2650.0 - 330.0]
    assert deeper.sections[:2] == wf.sections[:2] and deeper.survey == wf.survey
    sv, before = deeper.start_values(), wf.start_values()
    assert sv.pop("bitDepth") == 2650.0 and before.pop("bitDepth") == 2300.0
    assert sv == before  # the FMU makes the pipe bitDepth minus the sections below
    assert deeper.well().length == pytest.approx(2650.0, rel=1e-15)
    assert deeper.well().coulomb_integral() > wf.well().coulomb_integral()
    with pytest.raises(WellFileError, match="bit_depth = 330.0 m must exceed the sections "
                                            "below the drill pipe \\(BHA, HWDP: 330 m\\)"):
        wf.at_depth(330.0)
    with pytest.raises(WellFileError, match="bit_depth = 3001 m is below the end of the survey "
                                            "\\(MD 3000 m, example_survey.csv\\)"):
        wf.at_depth(3001.0)
