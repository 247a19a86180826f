"""The depth channels of a Record (bit_depth, hole_depth): optional, saved bit for bit, cut by
head(), shape-checked; record files written before they existed still load."""

from __future__ import annotations

import json

import numpy as np
import pytest

from harness.record import FORMAT, Record, load_record, load_run


def _record(depths: bool) -> Record:
    t = np.arange(50) / 10.0
    extra = {"bit_depth": 2300.0 + 0.01 * t, "hole_depth": np.full(50, 2301.5)} if depths else {}
    return Record(time=t, tau_m=np.sin(t) + 1e4, omega_td=np.cos(t) + 6.0, sample_rate=10.0,
                  meta={"source": "rig data"}, **extra)


def test_depths_are_saved_bit_for_bit_and_cut_by_head(tmp_path):
    rec = _record(depths=True)
    path = rec.save(tmp_path / "d.npz")
    with np.load(path, allow_pickle=False) as z:
        assert {"record.bit_depth", "record.hole_depth"} <= set(z.files)
    back = load_record(path)
    assert back.same_as(rec)
    assert back.bit_depth.tobytes() == rec.bit_depth.tobytes()
    assert back.hole_depth.dtype == np.float64 and np.array_equal(back.hole_depth, rec.hole_depth)
    head = rec.head(2.0)
    assert head.bit_depth.size == head.time.size == 21 and head.hole_depth.size == 21
    # same_as sees a change in a depth
    other = Record(**{**rec.__dict__, "bit_depth": rec.bit_depth.copy()})
    other.bit_depth[3] = np.nextafter(other.bit_depth[3], np.inf)
    assert not other.same_as(rec)
    with pytest.raises(ValueError, match="Record.bit_depth has shape"):
        Record(time=rec.time, tau_m=rec.tau_m, omega_td=rec.omega_td, sample_rate=10.0,
               bit_depth=np.zeros(3))


def test_a_file_written_before_the_depths_existed_still_loads(tmp_path):
    """The file format's keys as the format had them (written here with numpy directly, not
    with save_record): it loads, its depths are None, and saving it again writes the same
    keys."""
    rec = _record(depths=False)
    meta = {"sample_rate": 10.0, "start_values": {}, "parameters": {}, "calculated": {},
            "true_friction": None, "noise": None, "fmu_guid": None, "version": "0.1",
            "meta": {"source": "rig data"}}
    old = tmp_path / "old.npz"
    np.savez(old, **{"format": np.array(FORMAT), "meta": np.array(json.dumps(meta)),
                     "record.time": rec.time, "record.tau_m": rec.tau_m,
                     "record.omega_td": rec.omega_td})
    back, truth = load_run(old)
    assert truth is None and back.bit_depth is None and back.hole_depth is None
    assert np.array_equal(back.tau_m, rec.tau_m) and back.meta == {"source": "rig data"}
    again = back.save(tmp_path / "again.npz")
    with np.load(again, allow_pickle=False) as z:
        assert set(z.files) == {"format", "meta", "record.time", "record.tau_m",
                                "record.omega_td"}
