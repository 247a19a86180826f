"""Rig data in: field units, timestamps, formats, uneven sampling, holes and NaNs, every
malformed input refused in one line, and records whose metadata are complete or refused."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest

import harness
from estimators import EstimationError, get_estimator
from harness.rig_data import RigDataError, read_rig_data, read_rig_segments, write_rig_data
from harness.well_file import read_well_file

REPO = Path(__file__).resolve().parent.parent
WELL = REPO / "examples" / "example_well.toml"
RPM = 2 * math.pi / 60
FT_LBF = 0.3048 * 4.4482216152605  # N*m, from the definitions of the foot and the pound-force


@pytest.fixture(scope="module")
def well():
    return read_well_file(WELL)


@pytest.fixture(scope="module")
def rec(well):
    """20 s of the example well at 50 Hz (noise-free)."""
    return harness.simulate(well.simulation_start_values(), stop_time=20.0, sample_rate=50.0)


def test_field_units_timestamps_and_a_gap_round_trip(tmp_path, well, rec):
    p = write_rig_data(tmp_path / "r.csv", rec,
                       columns={"time": "TIME", "omega_td": "RPM", "tau_m": "TQ", "tau_surface": "STQ"},
                       units={"omega_td": "rpm", "tau_m": "kft*lbf", "tau_surface": "ft*lbf"},
                       time_origin=datetime(2026, 3, 14, 8, 0, 0), omit=[(10.0, 11.0)])
    head = p.read_text().splitlines()[:2]
    assert head[0] == "TIME,RPM [rpm],TQ [kft*lbf],STQ [ft*lbf]"
    assert head[1].startswith("2026-03-14T08:00:00.000,")
    k = 200  # a sample in the first piece, t = 4 s: the file holds it in field units
    row = p.read_text().splitlines()[1 + k].split(",")
    assert float(row[1]) == pytest.approx(rec.omega_td[k] / RPM, rel=1e-14)
    assert float(row[2]) == pytest.approx(rec.tau_m[k] / (1e3 * FT_LBF), rel=1e-12)
    rig = read_rig_segments(p, well, {"omega_td": "RPM", "tau_m": "TQ", "tau_surface": "STQ"})
    rep = rig.report
    assert rep.time.origin == "2026-03-14T08:00:00.000000"
    assert rep.units == {"omega_td": "rpm", "tau_m": "kft*lbf", "tau_surface": "ft*lbf",
                         "time": "timestamps"}
    assert rep.sampling.sample_rate == 50.0 and rep.sampling.resampled is None
    (hole,) = rep.holes
    assert hole.action == "split" and hole.missing_s == pytest.approx(1.0)
    assert hole.cause == "time jump" and hole.start_s == pytest.approx(10.0)
    a, b = rig.segments
    assert a.time.size == 500 and b.time.size == 451  # 0-9.98 s and 11-20 s
    assert b.meta["segment"]["start_s"] == pytest.approx(11.0)
    assert np.allclose(a.tau_m, rec.tau_m[:500], rtol=1e-13, atol=1e-9)
    assert np.allclose(b.omega_td, rec.omega_td[550:], rtol=1e-13, atol=1e-12)
    assert rig.longest is a and read_rig_data(p, well, {"omega_td": "RPM", "tau_m": "TQ",
                                                        "tau_surface": "STQ"}).time.size == 500
    # metadata complete from the well file, nothing else
    assert a.parameters == well.start_values() and a.true_friction is None
    assert any("split" in s for s in rig.summary())


def test_si_csv_las_and_parquet_give_identical_records(tmp_path, well, rec):
    recs = {}
    for fmt in ("csv", "las", "parquet"):
        p = write_rig_data(tmp_path / f"r.{fmt}", rec, time_origin=35000.0, omit=[(5.0, 6.0)])
        recs[fmt] = read_rig_segments(p, well).segments
    for fmt in ("las", "parquet"):
        for x, y in zip(recs["csv"], recs[fmt]):
            for ch in ("time", "tau_m", "omega_td", "tau_surface"):
                assert np.array_equal(getattr(x, ch), getattr(y, ch)), (fmt, ch)
    assert recs["csv"][0].meta["time_origin"]["origin_s"] == 35000.0


def test_parquet_timestamps_with_a_time_zone(tmp_path, well, rec):
    p = write_rig_data(tmp_path / "r.parquet", rec, units={"omega_td": "rpm"},
                       time_origin=datetime(2026, 1, 2, 3, 4, 5, tzinfo=timezone.utc))
    r = read_rig_segments(p, well)
    assert r.report.time.origin == "2026-01-02T03:04:05.000000Z"
    assert r.report.channels["omega_td"].unit_source == "file"
    assert np.allclose(r.segments[0].omega_td, rec.omega_td, rtol=1e-14, atol=1e-14)


def test_uneven_sampling_is_resampled_by_linear_interpolation(tmp_path, well):
    """Samples at jittered times of known signals: the reader puts them on a 50 Hz grid, and
    the values are the linear interpolation of the samples (checked against the analytic
    signals within the interpolation error)."""
    rng = np.random.default_rng(0)
    t = np.arange(0, 30, 0.02) + rng.uniform(-0.004, 0.004, 1500)
    t[0] = 0.0
    lines = ["time,omega_td,tau_m"] + [f"{x!r},{6 + math.sin(x)!r},{1e4 + 100 * x!r}"
                                       for x in map(float, t)]
    p = tmp_path / "u.csv"
    p.write_text("\n".join(lines) + "\n")
    r = read_rig_segments(p, well)
    s = r.report.sampling
    assert not s.uniform and s.sample_rate == pytest.approx(50.0, rel=1e-3)
    assert "resampled from uneven sampling" in s.resampled and "linear interpolation" in s.resampled
    rec = r.segments[0]
    assert np.allclose(rec.tau_m, 1e4 + 100 * rec.time, rtol=0, atol=1e-7)  # linear: exact
    assert np.max(np.abs(rec.omega_td - (6 + np.sin(rec.time)))) < 0.03 ** 2 / 8 + 1e-12


def test_short_holes_are_bridged_long_ones_split_and_nans_reported(tmp_path, well, rec):
    p = tmp_path / "n.csv"
    write_rig_data(p, rec, omit=[(3.0, 3.06)])  # 3 samples missing: 0.06 s <= 0.1 s
    lines = p.read_text().splitlines()
    cells = lines[400].split(",")
    cells[2] = "nan"  # one NaN in tau_m
    lines[400] = ",".join(cells)
    for i in range(700, 720):  # 20 NaNs in omega_td: 0.4 s
        cells = lines[i].split(",")
        cells[1] = ""
        lines[i] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    r = read_rig_segments(p, well)
    acts = {h.cause: h.action for h in r.report.holes}
    assert acts == {"time jump": "bridged", "NaN in tau_m": "bridged", "NaN in omega_td": "split"}
    assert r.report.missing["omega_td"].count == 20 and r.report.missing["tau_m"].count == 1
    assert len(r.segments) == 2
    first = r.segments[0]
    k = 150  # t = 3.00 s, inside the bridged gap: the line between t = 2.98 and 3.06 s
    expect = rec.tau_m[149] + (rec.tau_m[153] - rec.tau_m[149]) * (1 / 4)
    assert first.tau_m[k] == pytest.approx(expect, rel=1e-12)
    wide = read_rig_segments(p, well, max_bridge=0.5)
    assert len(wide.segments) == 1


def _csv(tmp_path: Path, text: str, name: str = "d.csv") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


ROWS = "".join(f"{0.02 * k:.2f},{6.0 + 0.01 * k},{1e4 + k}\n" for k in range(400))


@pytest.mark.parametrize("text, kwargs, needle", [
    ("t,omega_td,tau_m\n" + ROWS, {}, "no column for channel time (the default header 'time'); the columns are 't', 'omega_td', 'tau_m'; map one with columns[\"time\"] = \"HEADER\""),
    ("time,omega_td,tau_m\n" + ROWS, {"columns": {"tau_m": "TQ"}}, 'no column for channel tau_m (columns["tau_m"] = "TQ")'),
    ("time,omega_td,tau_m\n" + ROWS, {"units": {"tau_m": "kft*lbz"}}, "units[\"tau_m\"] = \"kft*lbz\": unknown unit 'kft*lbz'"),
    ("time,omega_td,tau_m\n" + ROWS, {"units": {"tau_m": "rpm"}}, "units[\"tau_m\"] = \"rpm\": unit 'rpm' is an angular velocity, not a torque"),
    ("time,omega_td,tau_m\n" + ROWS, {"units": {"omega_td": "Hz"}}, "names no angle"),
    ("time,omega_td,tau_m\n" + ROWS, {"units": {"torque": "N*m"}}, "units[\"torque\"]: unknown channel 'torque'"),
    ("time,omega_td [rpm],tau_m\n" + ROWS, {"units": {"omega_td": "rad/s"}}, "units[\"omega_td\"] = \"rad/s\" contradicts column 'omega_td [rpm]', which says rpm"),
    ("time,omega_td,tau_m\n" + ROWS.replace("0.20,", "0.10,", 1), {}, "time does not increase at line 12 (0.18 s, then 0.1 s after the first sample)"),
    ("time,omega_td,tau_m\n" + "".join(f"{0.02 * k:.2f},nan,{k}\n" for k in range(50)), {}, "channel omega_td (column 'omega_td') has no finite value"),
    ("time,omega_td,tau_m\n" + ROWS.replace(",10001.0\n", ",ten\n"), {}, "column 'tau_m' line 3: 'ten' is not a number"),
    ("time,omega_td,tau_m\n2026-01-01T00:00:00,1,2\nyesterday,1,2\n", {}, "'yesterday' is neither a number nor an ISO 8601 timestamp"),
    ("time,omega_td,tau_m\n2026-01-01T00:00:00,1,2\n2026-01-01T00:00:01,1,2\n", {"units": {"time": "ms"}}, "holds timestamps; units[\"time\"] = \"ms\" does not apply"),
    ("time,omega_td,tau_m\n0,1\n", {}, "line 2 has 2 fields, the header 3"),
])
def test_malformed_rig_data_is_one_line_naming_the_problem(tmp_path, well, text, kwargs, needle):
    with pytest.raises(RigDataError) as exc:
        read_rig_segments(_csv(tmp_path, text), well, **kwargs)
    assert needle in str(exc.value) and "\n" not in str(exc.value), str(exc.value)


def test_messages_name_the_parameter_and_rename_parameters_rewrites_it(tmp_path, well):
    """The library names its parameters, never a command-line flag; rename_parameters turns
    each mention into what a caller calls it (the command line: its flags)."""
    p = _csv(tmp_path, "time,omega_td,tau_m\n" + ROWS)
    messages = []
    for kwargs in ({"units": {"tau_m": "kft*lbz"}}, {"columns": {"tau_m": "TQ"}},
                   {"max_bridge": -1.0}):
        with pytest.raises(RigDataError) as exc:
            read_rig_segments(p, well, **kwargs)
        messages.append(str(exc.value))
    assert messages[0].startswith(f'{p}: units["tau_m"] = "kft*lbz": unknown unit')
    assert 'no column for channel tau_m (columns["tau_m"] = "TQ")' in messages[1]
    assert messages[1].endswith('map one with columns["tau_m"] = "HEADER"')
    assert messages[2] == "max_bridge = -1.0: must be >= 0 s"
    assert not any("--" in m for m in messages), messages
    seen = []

    def spell(name, key, value):
        seen.append((name, key, value))
        return f"<{name}:{key}:{value}>"

    assert harness.rig_data.rename_parameters(messages[1], spell) == messages[1].replace(
        'columns["tau_m"] = "TQ"', "<columns:tau_m:TQ>").replace(
        'columns["tau_m"] = "HEADER"', "<columns:tau_m:HEADER>")
    assert seen == [("columns", "tau_m", "TQ"), ("columns", "tau_m", "HEADER")]
    mentions = [harness.rig_data.mention("units", 'a"b', 'x "y"'),
                harness.rig_data.mention("sample_rate", value=0.5),
                harness.rig_data.mention("units", "time")]
    seen.clear()
    harness.rig_data.rename_parameters("; ".join(mentions), spell)
    assert seen == [("units", 'a"b', 'x "y"'), ("sample_rate", None, "0.5"),
                    ("units", "time", None)]


def test_the_report_is_typed_and_the_records_hold_its_json(tmp_path, well, rec):
    p = write_rig_data(tmp_path / "r.csv", rec, units={"omega_td": "rpm"}, omit=[(5.0, 6.0)])
    r = read_rig_segments(p, well, units={"tau_m": "N*m"})
    doc = r.report.to_dict()
    assert json.loads(json.dumps(doc)) == doc
    assert all(s.meta["rig_data"] == doc for s in r.segments)
    assert doc["unit_source"] == {"omega_td": "file", "tau_m": "given",
                                  "tau_surface": "SI (default)"}
    assert doc["actions"] == r.summary() == r.report.sentences()
    assert [s["samples"] for s in doc["segments"]] == [s.time.size for s in r.segments] == [250, 701]
    assert r.segments[1].meta["segment"] == doc["segments"][1]
    assert r.segments[1].meta["segment"]["start_s"] == pytest.approx(6.0)


def test_unknown_file_type_and_missing_file(tmp_path, well):
    with pytest.raises(RigDataError, match="unknown file type '.xlsx'"):
        read_rig_segments(tmp_path / "d.xlsx", well)
    with pytest.raises(RigDataError, match="no such file"):
        read_rig_segments(tmp_path / "d.csv", well)


def test_time_in_ms_from_an_offset(tmp_path, well):
    rows = "".join(f"{1_000_000 + 20 * k},{6.0 + 0.01 * k},{1e4 + k}\n" for k in range(100))
    r = read_rig_segments(_csv(tmp_path, "time [ms],omega_td,tau_m\n" + rows), well)
    assert r.report.time.origin_s == 1000.0 and r.report.time.unit == "ms"
    assert r.segments[0].sample_rate == 50.0 and r.segments[0].duration == pytest.approx(1.98)


def test_estimators_refuse_a_record_without_its_well(well):
    """Nothing silently defaulted: without bitDepth (or a section) the record is refused with
    the names of what is missing, not estimated on Well B's defaults."""
    rec = harness.simulate(well.simulation_start_values(), stop_time=61.0, sample_rate=50.0)
    params = {k: v for k, v in rec.parameters.items() if k not in ("bitDepth", "bha.od")}
    bare = replace(rec, parameters=params, start_values={})
    for method in ("observer", "rdf"):
        with pytest.raises(EstimationError, match="the record has no bitDepth, bha.od"):
            get_estimator(method)(bare)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "harness", *args], capture_output=True,
                          text=True, cwd=REPO, timeout=300)


def test_cli_prints_one_line_for_bad_data_and_for_a_5_s_file(tmp_path, rec):
    five = write_rig_data(tmp_path / "five.csv", rec.head(5.0))
    r = run_cli("estimate", str(five), "--well", str(WELL), "--method", "rdf")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "piece 1 (0.0-5.0 s): only 0 samples (need 100) have their whole domain" in r.stderr
    r = run_cli("estimate", str(five), "--well", str(WELL), "--method", "observer")
    assert r.returncode == 2 and "the record lasts 5 s; the observer needs at least 60 s" in r.stderr
    r = run_cli("estimate", str(five), "--well", str(WELL), "--method", "rdf", "--unit", "tau_m=furlong")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "is a length, not a torque" in r.stderr
    r = run_cli("estimate", str(five), "--method", "rdf")
    assert r.returncode == 2 and "give its well with --well WELL.toml" in r.stderr
    r = run_cli("estimate", str(five), "--well", str(WELL), "--method", "rdf", "--column", "tau_m")
    assert r.returncode != 0 and "expected CHANNEL=VALUE" in r.stderr
    for res in (r,):
        assert "Traceback" not in res.stderr


def test_other_delimiters_are_sniffed(tmp_path, well):
    for delim in (";", "\t", "|"):
        rows = "".join(f"{0.02 * k:.2f}{delim}{6.0 + 0.01 * k}{delim}{1e4 + k}\n"
                       for k in range(100))
        r = read_rig_segments(_csv(tmp_path, f"time{delim}omega_td{delim}tau_m\n" + rows), well)
        assert r.report.delimiter == delim and r.segments[0].tau_m[3] == 10003.0


@pytest.mark.parametrize("text, extra, needle", [
    ("t,omega_td,tau_m\n" + ROWS, [], "no column for channel time"),
    ("time,omega_td,tau_m\n" + ROWS, ["--unit", "tau_m=kft*lbz"], "--unit tau_m=kft*lbz: unknown unit 'kft*lbz'"),
    ("time,omega_td,tau_m\n" + ROWS, ["--unit", "omega_td=kN*m"], "--unit omega_td=kN*m: unit 'kN*m' is a torque, not an angular velocity"),
    ("time,omega_td,tau_m\n" + ROWS, ["--column", "tau_m=TQ"], "no column for channel tau_m (--column tau_m=TQ); the columns are 'time', 'omega_td', 'tau_m'; map one with --column tau_m=HEADER"),
    ("time,omega_td,tau_m\n" + ROWS, ["--unit", "torque=N*m"], "--unit torque=...: unknown channel 'torque'"),
    ("time,omega_td,tau_m\n" + ROWS, ["--max-bridge", "-1"], "--max-bridge -1.0: must be >= 0 s"),
    ("time,omega_td,tau_m\n" + ROWS.replace("0.20,", "0.10,", 1), [], "time does not increase"),
    ("time,omega_td,tau_m\n" + "".join(f"{0.02 * k:.2f},1,nan\n" for k in range(50)), [], "channel tau_m (column 'tau_m') has no finite value"),
])
def test_the_command_line_says_it_in_one_line(tmp_path, text, extra, needle):
    r = run_cli("estimate", str(_csv(tmp_path, text)), "--well", str(WELL), "--method", "rdf",
                *extra)
    assert r.returncode == 2 and r.stderr.startswith("error: ") and r.stderr.count("\n") == 1
    assert needle in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_the_command_line_names_a_well_file_typo_and_a_short_survey(tmp_path):
    data = _csv(tmp_path, "time,omega_td,tau_m\n" + ROWS)
    text = WELL.read_text().replace('"example_survey.csv"', f'"{WELL.parent / "example_survey.csv"}"')
    for edit, needle in ((("bit_depth =", "bitdepth ="), "did you mean 'bit_depth'?"),
                         (("bit_depth = 2300.0", "bit_depth = 3100.0"), "it must reach the bit")):
        wf = tmp_path / "w.toml"
        wf.write_text(text.replace(*edit, 1))
        r = run_cli("estimate", str(data), "--well", str(wf), "--method", "rdf")
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and needle in r.stderr, r.stderr
