"""Rig data as rigs write it (issue #27): a columnar reader fast enough for a day of data, the
depth channels, timestamps as rigs write them, epoch times, null values, frozen channels,
dropouts of a few seconds bridged, and the report saying each.

Every expected value is derived here from the file as written (exact unit factors, the
timestamps' calendar arithmetic), not from the reader.
"""

from __future__ import annotations

import math
import time
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np
import pytest

from harness.record import Record, load_record
from harness.rig_data import read_rig_segments, write_rig_data
from harness.well_file import read_well_file

REPO = Path(__file__).resolve().parent.parent
WELL = REPO / "examples" / "example_well.toml"
RPM = 2 * math.pi / 60
FT = 0.3048  # m, the international foot
FT_LBF = FT * 4.4482216152605  # N*m


@pytest.fixture(scope="module")
def well():
    return read_well_file(WELL)


def signals(n: int, rate: float = 10.0) -> dict[str, np.ndarray]:
    """Moving speed [rpm] and torque [N*m] (every sample differs from the last), depths [ft]."""
    t = np.arange(n) / rate
    return {"t": t, "rpm": 60 + 20 * np.sin(2 * np.pi * t / 7) + 0.01 * np.cos(7.3 * t),
            "tq": 1.2e4 + 3e3 * np.sin(2 * np.pi * t / 7 + 1) + 5 * np.cos(11.1 * t),
            "bit": 7500 + 0.01 * t, "hole": np.full(n, 7510.0)}


def num(x: float) -> str:
    """A number as its shortest exact text."""
    return repr(float(x))


def csv_text(rows: list[list[str]], header: str) -> str:
    return header + "\n" + "".join(",".join(r) + "\n" for r in rows)


def write(tmp_path: Path, text: str, name: str = "log.csv") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


# ---------------------------------------------------------------------------------- speed
def test_a_long_log_is_read_at_more_than_a_million_rows_a_second_warm(tmp_path, well):
    """400 000 rows (11 h at 10 Hz), 5 columns: the columnar reader takes well under a
    second (the hand-written parser took about 4 s: 1e5 rows/s, benchmarks/rig_read_speed.py);
    the bound, 1.5 s, leaves room for a loaded machine and still fails the old reader."""
    n = 400_000
    s = signals(n)
    stamps = np.datetime_as_string(np.datetime64("2026-03-14T00:00:00", "ms")
                                   + np.arange(n) * np.timedelta64(100, "ms"), unit="ms")
    lines = [f"{x},{w:.3f},{q:.3f},{b:.3f},{h:.3f}"
             for x, w, q, b, h in zip(stamps.tolist(), s["rpm"], s["tq"], s["bit"], s["hole"])]
    p = write(tmp_path, "time,omega_td [rpm],tau_m,bit_depth [ft],hole_depth [ft]\n"
              + "\n".join(lines) + "\n")
    read_rig_segments(p, well)  # pint's registry, arrow's first use
    t0 = time.perf_counter()
    r = read_rig_segments(p, well)
    dt = time.perf_counter() - t0
    assert r.segments[0].time.size == n and r.report.sampling.resampled is None
    assert dt < 1.5, f"{n} rows in {dt:.2f} s"


# ---------------------------------------------------------------------------------- depths
def test_bit_and_hole_depth_in_feet_become_records_in_metres(tmp_path, well):
    s = signals(300)
    rows = [[f"{t:.1f}", num(w), num(q), num(b), num(h)]
            for t, w, q, b, h in zip(s["t"], s["rpm"], s["tq"], s["bit"], s["hole"])]
    p = write(tmp_path, csv_text(rows, "time,RPM [rpm],TQ,BITD [ft],HOLED [ft]"))
    r = read_rig_segments(p, well, {"omega_td": "RPM", "tau_m": "TQ", "bit_depth": "BITD",
                                    "hole_depth": "HOLED"})
    rec = r.segments[0]
    # pint's foot is 0.30479999999999996 m: within one rounding of the exact 0.3048
    assert np.allclose(rec.bit_depth, s["bit"] * FT, rtol=2.3e-16, atol=0)
    assert np.allclose(rec.hole_depth, s["hole"] * FT, rtol=2.3e-16, atol=0)
    assert r.report.channels["bit_depth"].unit == "ft"
    assert r.report.units["hole_depth"] == "ft"
    # the depths ride along in a record file, and older files (none) still load
    back = load_record(rec.save(tmp_path / "r.npz"))
    assert back.same_as(rec) and np.array_equal(back.bit_depth, rec.bit_depth)
    # a frozen-looking depth (hole depth constant while all else moves) is not a fault
    assert r.report.frozen == [] and len(r.segments) == 1


def test_depths_round_trip_through_every_format(tmp_path, well):
    s = signals(200)
    rec = Record(time=s["t"], tau_m=s["tq"], omega_td=s["rpm"] * RPM, sample_rate=10.0,
                 bit_depth=s["bit"] * FT, hole_depth=s["hole"] * FT)
    for fmt in ("csv", "las", "parquet"):
        p = write_rig_data(tmp_path / f"d.{fmt}", rec, units={"bit_depth": "ft"})
        got = read_rig_segments(p, well).segments[0]
        assert np.allclose(got.bit_depth, rec.bit_depth, rtol=1e-15, atol=0), fmt
        assert np.array_equal(got.hole_depth, rec.hole_depth), fmt


# ---------------------------------------------------------------------------------- time
def test_timestamps_without_zero_padding_and_across_a_month_end(tmp_path, well):
    """``2009-7-31 23:59:58`` ... ``2009-8-1 0:0:1``: 1 Hz through midnight and a month end."""
    start = datetime(2009, 7, 31, 23, 59, 50)
    stamps = [start + timedelta(seconds=k) for k in range(40)]
    text = [f"{d.year}-{d.month}-{d.day} {d.hour}:{d.minute}:{d.second}" for d in stamps]
    assert "2009-8-1 0:0:1" in text
    s = signals(40, rate=1.0)
    rows = [[x, num(w), num(q)] for x, w, q in zip(text, s["rpm"], s["tq"])]
    r = read_rig_segments(write(tmp_path, csv_text(rows, "time,omega_td [rpm],tau_m")), well)
    assert r.report.time.origin == "2009-07-31T23:59:50.000000"
    assert r.report.sampling.sample_rate == 1.0 and r.report.sampling.resampled is None
    assert r.segments[0].time.size == 40


def test_timestamps_with_a_zone_offset_are_utc(tmp_path, well):
    s = signals(50)
    base = datetime(2009, 7, 3, 18, 4, 32)
    text = [(base + timedelta(seconds=k / 10)).isoformat(timespec="milliseconds") + "+02:00"
            for k in range(50)]
    rows = [[x, num(w), num(q)] for x, w, q in zip(text, s["rpm"], s["tq"])]
    r = read_rig_segments(write(tmp_path, csv_text(rows, "time,omega_td [rpm],tau_m")), well)
    assert r.report.time.origin == "2009-07-03T16:04:32.000000Z"
    assert r.report.time.time_zone == "UTC" and r.segments[0].time.size == 50


def test_epoch_seconds_and_epoch_milliseconds(tmp_path, well):
    """Epoch ms (a unitless time of 1e11 or more) and epoch s give the same records; the
    report names the origin as a UTC timestamp and says how the unit was chosen."""
    s = signals(100)
    epoch = datetime(2009, 7, 3, 18, 4, 32, tzinfo=timezone.utc).timestamp()
    ms = [str(int(epoch * 1000) + 100 * k) for k in range(100)]
    sec = [f"{epoch + k / 10:.1f}" for k in range(100)]
    recs = {}
    for name, col in (("ms", ms), ("s", sec)):
        rows = [[x, num(w), num(q)] for x, w, q in zip(col, s["rpm"], s["tq"])]
        r = read_rig_segments(write(tmp_path, csv_text(rows, "time,omega_td [rpm],tau_m"),
                                    f"{name}.csv"), well)
        assert r.report.time.origin == "2009-07-03T18:04:32.000Z", name
        assert r.report.sampling.sample_rate == 10.0, name
        recs[name] = r
    assert recs["ms"].report.time.unit == "ms"
    assert recs["ms"].report.time.unit_source == "magnitude (epoch ms)"
    assert recs["s"].report.time.unit == "s"
    assert np.array_equal(recs["ms"].segments[0].tau_m, recs["s"].segments[0].tau_m)


# ---------------------------------------------------------------------------------- nulls
def test_csv_sentinels_are_holes_not_numbers(tmp_path, well):
    s = signals(400)
    rows = [[f"{t:.1f}", num(w), num(q)] for t, w, q in zip(s["t"], s["rpm"], s["tq"])]
    rows[100][2] = "-999.25"            # one sample: bridged (0.1 s)
    for k in range(200, 230):            # 3 s of -9999 in the speed: split
        rows[k][1] = "-9999"
    p = write(tmp_path, csv_text(rows, "time,omega_td [rpm],tau_m [N*m]"))
    r = read_rig_segments(p, well)
    nv = r.report.null_values
    assert nv["tau_m"].count == 1 and nv["tau_m"].values == (-999.25,)
    assert nv["omega_td"].count == 30 and nv["omega_td"].values == (-9999.0,)
    assert nv["omega_td"].first_at_s == pytest.approx(20.0)
    causes = {h.cause: h.action for h in r.report.holes}
    assert causes == {"null value in tau_m": "bridged", "null value in omega_td": "split"}
    a, b = r.segments
    assert a.time.size == 200 and b.time.size == 170
    # the bridged sample is the line between its neighbours, never -999.25
    assert a.tau_m[100] == pytest.approx((s["tq"][99] + s["tq"][101]) / 2, rel=1e-12)
    assert min(x.omega_td.min() for x in r.segments) > 0
    said = " | ".join(r.summary())
    assert "tau_m: 1 null value(s) (-999.25) read as missing, the first at 10.000 s" in said
    assert "omega_td: 30 null value(s) (-9999) read as missing" in said


LAS = """~VERSION INFORMATION
 VERS.   2.0 : CWLS LOG ASCII STANDARD - VERSION 2.0
 WRAP.   NO  : ONE LINE PER DEPTH STEP
~WELL INFORMATION
 NULL.   -999.25 : NULL VALUE
~CURVE INFORMATION
 TIME.s     : time
 RPM.rpm    : top-drive speed
 TQ.N*m     : motor torque
~ASCII
"""


def test_the_las_null_value_is_a_hole(tmp_path, well):
    s = signals(300)
    tq = [num(q) for q in s["tq"]]
    tq[150] = "-999.25"
    p = write(tmp_path, LAS + "".join(f"{t:.1f} {num(w)} {q}\n"
                                      for t, w, q in zip(s["t"], s["rpm"], tq)), "n.las")
    r = read_rig_segments(p, well, {"omega_td": "RPM", "tau_m": "TQ"})
    assert r.report.null_values["tau_m"].count == 1
    assert r.report.null_values["tau_m"].values == (-999.25,)
    assert [h.cause for h in r.report.holes] == ["null value in tau_m"]
    assert r.segments[0].tau_m[150] == pytest.approx((s["tq"][149] + s["tq"][151]) / 2,
                                                     rel=1e-12)
    # the writer puts a missing value as the file's NULL, and that reads back as a hole
    rec = Record(time=s["t"], tau_m=np.where(s["t"] == 15.0, np.nan, s["tq"]),
                 omega_td=s["rpm"] * RPM, sample_rate=10.0)
    back = read_rig_segments(write_rig_data(tmp_path / "w.las", rec), well)
    assert back.report.null_values["tau_m"].count == 1 and len(back.segments) == 1


# ---------------------------------------------------------------------------------- frozen
def _frozen_log(tmp_path: Path, channel: int, value: str | None, start: int, stop: int,
                quantised: bool = False) -> Path:
    s = signals(600)
    rows = [[f"{t:.1f}", num(round(w) if quantised else w), num(q)]
            for t, w, q in zip(s["t"], s["rpm"], s["tq"])]
    for k in range(start, stop):
        rows[k][channel] = rows[start][channel] if value is None else value
    return write(tmp_path, csv_text(rows, "time,omega_td [rpm],tau_m"), f"f{start}.csv")


def test_a_channel_frozen_while_the_others_move_is_missing_there(tmp_path, well):
    """tau_m repeats its value of t = 20 s for 10 s (rows 200-299) while the speed moves."""
    r = read_rig_segments(_frozen_log(tmp_path, 2, None, 200, 300), well)
    (f,) = r.report.frozen
    assert f.channel == "tau_m" and f.start_s == pytest.approx(20.0)
    assert f.end_s == pytest.approx(29.9) and f.samples == 99
    assert f.value == signals(600)["tq"][200]
    (h,) = r.report.holes
    assert h.cause == "tau_m frozen" and h.action == "split"
    a, b = r.segments
    assert a.time.size == 201 and b.time.size == 300  # 0-20.0 s (its first sample kept), 30-59.9 s
    assert any(s.startswith("tau_m frozen at") and "from 20.000 to 29.900 s" in s
               for s in r.summary()), r.summary()


def test_what_is_not_a_frozen_channel(tmp_path, well):
    cases = {
        "shorter than max_frozen (3 s)": _frozen_log(tmp_path, 2, None, 200, 230),
        "a stopped top drive reads 0": _frozen_log(tmp_path, 1, "0", 200, 400),
        "a coarse channel repeats often": _frozen_log(tmp_path, 1, None, 200, 300,
                                                       quantised=True),
    }
    for why, p in cases.items():
        r = read_rig_segments(p, well)
        assert r.report.frozen == [] and len(r.segments) == 1, why
    # the check can be turned off, or made stricter
    p = _frozen_log(tmp_path, 2, None, 200, 300)
    assert len(read_rig_segments(p, well, max_frozen=None).segments) == 1
    assert len(read_rig_segments(p, well, max_frozen=2.0,
                                 max_bridge=20.0).report.frozen) == 1


# ---------------------------------------------------------------------------------- bridging
def test_dropouts_of_a_few_seconds_are_bridged_when_asked_and_said(tmp_path, well):
    s = signals(1200)
    rec = Record(time=s["t"], tau_m=s["tq"], omega_td=s["rpm"] * RPM, sample_rate=10.0)
    gaps = [(10.0 + 5 * k, 12.5 + 5 * k) for k in range(12)]  # 12 dropouts of 2.5 s ...
    gaps[6] = (40.0, 42.8)  # ... one of 2.8 s
    p = write_rig_data(tmp_path / "g.csv", rec, omit=gaps)
    short = read_rig_segments(p, well)
    assert len(short.segments) == 13  # 0.1 s bridge: every dropout splits
    r = read_rig_segments(p, well, max_bridge=3.0)
    assert len(r.segments) == 1 and r.segments[0].time.size == 1200
    assert [h.action for h in r.report.holes] == ["bridged"] * 12
    assert [round(h.missing_s, 9) for h in r.report.holes] == [2.5] * 6 + [2.8] + [2.5] * 5
    # inside a dropout: the line between the samples either side (t = 9.9 s and 12.5 s)
    k = 110  # t = 11.0 s
    w = (11.0 - 9.9) / (12.5 - 9.9)
    assert r.segments[0].tau_m[k] == pytest.approx(s["tq"][99] * (1 - w) + s["tq"][125] * w,
                                                   rel=1e-12)
    # twelve holes are said in one sentence, not twelve
    said = [x for x in r.summary() if "holes" in x]
    assert said == ["12 holes, 30.3 s in all (the longest: time jump of 2.8 s at 40.000 s): "
                    "bridged by linear interpolation"], r.summary()


def test_a_hole_in_two_channels_names_both(tmp_path, well):
    s = signals(300)
    rows = [[f"{t:.1f}", num(w), num(q)] for t, w, q in zip(s["t"], s["rpm"], s["tq"])]
    for k in (150, 151):
        rows[k][1] = rows[k][2] = ""
    r = read_rig_segments(write(tmp_path, csv_text(rows, "time,omega_td,tau_m")), well,
                          max_bridge=0.5)
    assert [h.cause for h in r.report.holes] == ["NaN in omega_td and NaN in tau_m"]
