"""Record / GroundTruth: simulate() metadata and the npz file format round trip."""

from __future__ import annotations

import importlib.metadata
import json

import numpy as np
import pytest

import harness
from harness.fmu import get_runner
from harness.model_variables import plant_variable
from harness.record import FORMAT, GroundTruth, Record, load_record, load_run, load_truth


@pytest.fixture(scope="module")
def sim():
    return harness.simulate_with_truth(
        {"mu_s": 0.45, "mu_k": 0.28, "bitDepth": 2600.0, "nCells": 600}, 15.0, 100.0,
        snr_db={"tau_m": 10.0, "omega_td": 12.0}, seed=5, meta={"label": "case 2", "tags": [1, 2]},
    )


def test_simulate_record_carries_its_metadata(sim, fmu_path):
    rec, truth = sim
    assert rec.sample_rate == 100.0
    assert rec.time.shape == (1501,) and rec.time[-1] == pytest.approx(15.0)
    assert np.allclose(np.diff(rec.time), 0.01)
    assert rec.channels == ("tau_m", "omega_td", "tau_surface")
    assert rec.fmu_guid == get_runner(fmu_path).md.guid
    assert rec.version == importlib.metadata.version("drillstring-friction")
    assert rec.start_values == {"mu_s": 0.45, "mu_k": 0.28, "bitDepth": 2600.0, "nCells": 600}
    assert rec.true_friction == {"mu_s": 0.45, "mu_k": 0.28, "omega_c": pytest.approx(14 * np.pi / 30)}
    # the effective parameters an estimator may use, read back from the FMU
    assert rec.parameter("bitDepth") == 2600.0
    assert rec.parameter("J_TD") == 2900.0 and rec.parameter("k_t") == 0.1
    assert rec.parameter("normalForceModel") == "gravity"
    assert rec.calculated["nNodes"] > 0 and rec.calculated["solverStep"] > 0
    for unknown in ("mu_s", "mu_k"):
        assert unknown not in rec.parameters
        with pytest.raises(KeyError, match="estimat"):
            rec.parameter(unknown)
    assert rec.noise["snr_db"] == {"tau_m": 10.0, "omega_td": 12.0} and rec.noise["seed"] == 5
    # the truth keeps the noise-free channels apart; tau_surface got no noise
    assert set(truth.clean) == {"tau_m", "omega_td"}
    assert not np.array_equal(truth.clean["tau_m"], rec.tau_m)
    # and the constant set-point the run used (the XML's start: no schedule, none given)
    assert rec.meta == {"label": "case 2", "tags": [1, 2],
                        "omega_sp": float(plant_variable("omega_sp").start)}


def test_simulate_matches_the_runner_and_reuses_the_instance(fmu_path):
    r1 = get_runner(fmu_path)
    rec = harness.simulate({"mu_s": 0.4}, 4.0, 50.0, fmu=fmu_path)
    assert get_runner(fmu_path) is r1  # loaded once per process
    ref = r1.run({"mu_s": 0.4}, stop_time=4.0, step=0.02, outputs=["tau_m", "omega_td"])
    assert np.array_equal(rec.tau_m, ref["tau_m"]) and np.array_equal(rec.omega_td, ref["omega_td"])
    again = harness.simulate({"mu_s": 0.4}, 4.0, 50.0, fmu=fmu_path)
    assert again.same_as(rec)  # reset restores everything between runs


def test_simulate_rejects_a_record_length_that_is_not_whole_samples():
    with pytest.raises(ValueError, match="whole number of samples"):
        harness.simulate({}, 1.005, 100.0)


def test_save_load_round_trip_is_exact(sim, tmp_path):
    rec, truth = sim
    path = rec.save(tmp_path / "run.npz", truth)
    assert path == tmp_path / "run.npz"
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]  # no temporary left over
    rec2, truth2 = load_run(path)
    assert rec2.same_as(rec) and truth2.same_as(truth)
    for name in ("time", "tau_m", "omega_td", "tau_surface"):
        a, b = getattr(rec, name), getattr(rec2, name)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    assert rec2.metadata() == json.loads(json.dumps(rec.metadata()))
    assert rec2.start_values["nCells"] == 600 and isinstance(rec2.start_values["nCells"], int)
    assert rec2.parameters["normalForceModel"] == "gravity"
    assert rec2.true_friction["mu_k"] == 0.28
    assert rec2.noise["sigma"] == rec.noise["sigma"]
    # an estimator's view never includes the truth
    only = load_record(path)
    assert only.same_as(rec) and not hasattr(only, "omega_bit")
    assert load_truth(path).same_as(truth)


def test_record_without_truth_or_tau_surface(tmp_path):
    t = np.arange(5) / 10.0
    rec = Record(time=t, tau_m=np.linspace(1, 2, 5), omega_td=np.full(5, 6.28), sample_rate=10.0,
                 true_friction=None, meta={"source": "field log", "x": 1e-300, "flag": True})
    path = rec.save(tmp_path / "field.npz")
    back, truth = load_run(path)
    assert truth is None and back.tau_surface is None and back.same_as(rec)
    assert back.meta == {"source": "field log", "x": 1e-300, "flag": True}
    with np.load(path, allow_pickle=False) as z:
        assert str(z["format"]) == FORMAT
        assert set(z.files) == {"format", "meta", "record.time", "record.tau_m", "record.omega_td"}


def test_same_as_sees_a_one_ulp_change(sim):
    rec, _ = sim
    other = harness.record.Record(**{**rec.__dict__, "tau_m": rec.tau_m.copy()})
    assert other.same_as(rec)
    other.tau_m[7] = np.nextafter(other.tau_m[7], np.inf)
    assert not other.same_as(rec)


def test_a_foreign_npz_is_refused(tmp_path):
    np.savez(tmp_path / "x.npz", a=np.zeros(3))
    with pytest.raises(ValueError, match="drillstring-record"):
        load_record(tmp_path / "x.npz")


def test_record_checks_channel_lengths():
    with pytest.raises(ValueError, match="tau_m"):
        Record(time=np.zeros(4), tau_m=np.zeros(3), omega_td=np.zeros(4), sample_rate=1.0)
    with pytest.raises(ValueError, match="sample_rate"):
        Record(time=np.zeros(4), tau_m=np.zeros(4), omega_td=np.zeros(4), sample_rate=0.0)


def test_ground_truth_is_the_plant_state(sim):
    rec, truth = sim
    assert isinstance(truth, GroundTruth)
    assert np.array_equal(truth.time, rec.time)
    # kinematic mode everywhere iff min_omega > omega_c; stuck share is 0 there
    kin = truth.min_omega > rec.parameter("omega_c")
    assert np.all(truth.stuck_fraction[kin] == 0.0)
    assert np.all((truth.stuck_fraction >= 0) & (truth.stuck_fraction <= 1))
    assert truth.omega_bit[0] == 0.0 and truth.omega_bit.max() > 100 * np.pi / 30
