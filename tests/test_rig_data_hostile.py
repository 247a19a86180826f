"""Hostile rig files (issue #28, the reader's share): what is legitimate gives the records the
plain CSV gives, bit for bit; everything else is one RigDataError naming the real cause.
docs/input-checks.md lists the checks and their limits."""

from __future__ import annotations

import gzip
import math
import os
import subprocess
import sys
import zipfile
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest

import harness.rig_checks
from harness.record import Record
from harness.rig_data import RigDataError, read_rig_segments, write_rig_data
from harness.well_file import read_well_file

REPO = Path(__file__).resolve().parent.parent
WELL = REPO / "examples" / "example_well.toml"
RPM = 2 * math.pi / 60
COLUMNS = {"time": "TIME", "omega_td": "RPM", "tau_m": "TQ", "tau_surface": "STQ"}
UNITS = {"omega_td": "rpm", "tau_m": "kft*lbf", "tau_surface": "kft*lbf"}


@pytest.fixture(scope="module")
def well():
    return read_well_file(WELL)


@pytest.fixture(scope="module")
def rec():
    """60 s at 10 Hz of moving speed and torques (no simulation needed to read files)."""
    t = np.arange(600) / 10.0
    return Record(time=t, omega_td=(60 + 20 * np.sin(2 * np.pi * t / 7)) * RPM,
                  tau_m=1.2e4 + 3e3 * np.sin(2 * np.pi * t / 7 + 1) + 3 * np.cos(9.1 * t),
                  tau_surface=1.1e4 + 2e3 * np.sin(2 * np.pi * t / 7 + 1.3), sample_rate=10.0)


def _same(a, b) -> bool:
    return len(a.segments) == len(b.segments) and all(
        np.array_equal(getattr(x, c), getattr(y, c))
        for x, y in zip(a.segments, b.segments)
        for c in ("time", "omega_td", "tau_m", "tau_surface"))


def _error(path: Path, well, **kwargs) -> str:
    with pytest.raises(RigDataError) as exc:
        read_rig_segments(path, well, **kwargs)
    msg = str(exc.value)
    assert "\n" not in msg and (str(path) in msg or msg.startswith("sample_rate")), msg
    return msg


# ---------------------------------------------------------------------------------- legitimate
def test_encodings_line_ends_separators_decimal_commas_and_gzip_read_alike(tmp_path, well, rec):
    plain = write_rig_data(tmp_path / "plain.csv", rec, columns=COLUMNS, units=UNITS,
                           time_origin=datetime(2026, 3, 14, 8))
    text = plain.read_bytes()
    head, body = text.split(b"\n", 1)
    variants = {
        "bom.csv": b"\xef\xbb\xbf" + text,
        "crlf.csv": text.replace(b"\n", b"\r\n"),
        "semicolon.csv": text.replace(b",", b";"),
        "tab.tsv": text.replace(b",", b"\t"),
        # decimal commas (the timestamps' fraction too, as ISO 8601 allows): semicolons apart
        "comma.csv": head.replace(b",", b";") + b"\n"
                     + body.replace(b",", b";").replace(b".", b","),
        "everything.csv": b"\xef\xbb\xbf# exported by the rig\r\n\r\n"
                          + (head.replace(b",", b";") + b"\n" + body.replace(b",", b";")
                             .replace(b".", b",")).replace(b"\n", b"\r\n"),
        "plain.csv.gz": gzip.compress(text),
        "gzipped-but-named.csv": gzip.compress(text),
    }
    ref = read_rig_segments(plain, well, COLUMNS)
    assert ref.report.decimal_point == "." and ref.report.compression is None
    for name, data in variants.items():
        p = tmp_path / name
        p.write_bytes(data)
        got = read_rig_segments(p, well, COLUMNS)
        assert _same(got, ref), name
        assert got.report.time.origin == ref.report.time.origin, name
    comma = read_rig_segments(tmp_path / "comma.csv", well, COLUMNS).report
    assert comma.decimal_point == "," and comma.delimiter == ";"
    assert "decimal commas (1,5 is 1.5)" in comma.sentences()
    gz = read_rig_segments(tmp_path / "gzipped-but-named.csv", well, COLUMNS).report
    assert gz.compression == "gzip" and "read through gzip" in gz.sentences()


def test_las_and_parquet_read_like_the_plain_csv(tmp_path, well, rec):
    files = {fmt: write_rig_data(tmp_path / f"r.{fmt}", rec, columns=COLUMNS, units=UNITS,
                                 time_origin=35000.0) for fmt in ("csv", "las", "parquet")}
    ref = read_rig_segments(files["csv"], well, COLUMNS)
    for fmt in ("las", "parquet"):
        assert _same(read_rig_segments(files[fmt], well, COLUMNS), ref), fmt


def test_a_duplicated_header_elsewhere_is_harmless(tmp_path, well, rec):
    p = write_rig_data(tmp_path / "r.csv", rec)
    lines = p.read_text().splitlines()
    p2 = tmp_path / "extra.csv"
    p2.write_text("\n".join([lines[0] + ",note,note"] + [x + ",a,b" for x in lines[1:]]) + "\n")
    assert _same(read_rig_segments(p2, well), read_rig_segments(p, well))


# ---------------------------------------------------------------------------------- refused
def test_a_duplicated_channel_header_is_refused(tmp_path, well, rec):
    p = write_rig_data(tmp_path / "r.csv", rec)
    lines = p.read_text().splitlines()  # time,omega_td,tau_m,tau_surface
    p.write_text("\n".join([lines[0] + ",tau_m"] + [x + ",1.0" for x in lines[1:]]) + "\n")
    assert "2 columns are headed 'tau_m' (channel tau_m): which one is meant?" in _error(p, well)


@pytest.mark.parametrize("name, content, needle", [
    ("noise.csv", os.urandom(20000), "binary data, not CSV text"),
    ("noise.parquet", os.urandom(20000), "not a readable Parquet file"),
    ("noise.las", os.urandom(20000), "not a readable LAS file"),
    ("broken.csv.gz", b"\x1f\x8b" + os.urandom(500), "not a readable"),
])
def test_random_bytes_are_refused(tmp_path, well, name, content, needle):
    p = tmp_path / name
    p.write_bytes(content)
    assert needle in _error(p, well)


@pytest.mark.parametrize("stamps, needle", [
    (["2009-2-27 10:00:00", "2009-2-30 10:00:01"], "line 3: '2009-2-30 10:00:01' is neither a "
                                                   "number nor an ISO 8601 timestamp"),
    (["2009-02-27T10:00:00Z", "2009-02-27T10:00:01"], "line 3: '2009-02-27T10:00:01' mixes "
                                                      "timestamps with and without a time zone"),
])
def test_impossible_dates_and_mixed_zones_are_refused(tmp_path, well, stamps, needle):
    p = tmp_path / "t.csv"
    p.write_text("time,omega_td,tau_m\n" + "".join(f"{x},{k + 1},{k + 2}\n"
                                                   for k, x in enumerate(stamps)))
    assert needle in _error(p, well)


def test_an_excel_workbook_named_csv_is_refused(tmp_path, well):
    p = tmp_path / "export.csv"
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("xl/workbook.xml", "<workbook/>")
    assert "a ZIP archive (an Excel .xlsx workbook?), not CSV text" in _error(p, well)


def test_excel_serial_dates_in_the_time_column(tmp_path, well, rec):
    """45000 is 2023-03-15 in Excel's days since 1899-12-30; 10 Hz is 1/864000 of a day."""
    days = [f"{45000 + k / 864000:.12f}" for k in range(600)]
    body = "".join(f"{d},{float(w)!r},{float(q)!r}\n"
                   for d, w, q in zip(days, rec.omega_td, rec.tau_m))
    p = tmp_path / "excel.csv"
    p.write_text("time,omega_td,tau_m\n" + body)
    msg = _error(p, well)
    assert "holds Excel serial dates (days since 1899-12-30: 45000 is 2023-03-15)" in msg
    assert 'export the time as ISO 8601 text, or give units["time"] = "day"' in msg
    r = read_rig_segments(p, well, units={"time": "day"})  # said so, it reads
    assert r.report.sampling.sample_rate == 10.0 and r.segments[0].time.size == 600


def _ms_log(tmp_path: Path, rec: Record) -> Path:
    """The record at 10 Hz with its time in ms, the header giving no unit."""
    p = tmp_path / "ms.csv"
    p.write_text("time,omega_td,tau_m\n" + "".join(
        f"{100 * k},{float(w)!r},{float(q)!r}\n" for k, (w, q) in enumerate(zip(rec.omega_td,
                                                                              rec.tau_m))))
    return p


def test_time_in_ms_read_as_seconds_is_refused(tmp_path, well, rec):
    p = _ms_log(tmp_path, rec)
    msg = _error(p, well)
    assert "the samples are 100 s apart (0.01 Hz), slower than the 0.1 Hz minimum" in msg
    assert "read in s (SI (default))" in msg and 'give units["time"] = "ms"' in msg
    assert read_rig_segments(p, well, units={"time": "ms"}).report.sampling.sample_rate == 10.0


def test_a_timestamp_far_in_the_future_is_refused_before_the_grid_is_made(tmp_path, well, rec):
    """One row 36 years late: the grid at 10 Hz would be 1.1e10 samples (420 GiB) - refused up
    front, naming the jump's line and the machine's limit."""
    p = write_rig_data(tmp_path / "r.csv", rec, time_origin=datetime(2026, 3, 14, 8))
    text = p.read_text()
    p.write_text(text + "2062-03-14T08:00:00.000" + text.splitlines()[-1][23:] + "\n")
    msg = _error(p, well)
    limit = harness.rig_checks.grid_bytes_limit()
    assert "the uniform grid at 10 Hz would hold 1.14e+10 samples" in msg
    assert f"more than the limit {harness.rig_checks._size(limit)}" in msg
    assert "the time jumps by 1.14e+09 s, 36 years at line 602: a timestamp far off?" in msg


def test_a_sample_rate_outside_the_rates_of_rig_logs_and_one_that_overfills_memory(
        tmp_path, well, rec, monkeypatch):
    p = write_rig_data(tmp_path / "r.csv", rec)
    assert "sample_rate = 1000000000.0: outside [0.1 Hz, 10000 Hz]" in _error(
        p, well, sample_rate=1e9)
    assert "sample_rate = 0.01: outside" in _error(p, well, sample_rate=0.01)
    # a rate that is allowed but whose grid would not fit: with a 1 MiB limit, 9 kHz over
    # 60 s (540 001 samples, 5 arrays: 20.6 MiB) is refused naming sample_rate; 10 Hz is not
    monkeypatch.setattr(harness.rig_checks, "grid_bytes_limit", lambda: 1 << 20)
    msg = _error(p, well, sample_rate=9000.0)
    assert "would hold 5.39e+05 samples (20.6 MiB), more than the limit 1 MiB" in msg, msg
    assert "sample_rate = 9000.0 over the data's 59.9 s: ask for a lower rate" in msg
    assert read_rig_segments(p, well).segments[0].time.size == 600


def test_a_channel_that_does_not_move_is_refused(tmp_path, well, rec):
    from dataclasses import replace

    dead = replace(rec, tau_m=np.full(600, 1234.5))
    p = write_rig_data(tmp_path / "dead.csv", dead, columns={"tau_m": "TQ"})
    msg = _error(p, well, columns={"tau_m": "TQ"})
    assert ("channel tau_m (column 'TQ') holds one value, 1234.5 N.m, in all its 600 samples: "
            "a dead sensor or the wrong column?") in msg


def test_the_command_line_names_its_flags_in_these_errors(tmp_path, rec):
    p = _ms_log(tmp_path, rec)
    r = subprocess.run([sys.executable, "-m", "harness", "estimate", str(p), "--well", str(WELL),
                        "--method", "rdf"], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "slower than the 0.1 Hz minimum" in r.stderr and "give --unit time=ms" in r.stderr
