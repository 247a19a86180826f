"""ML estimator: CI-sized dataset from the FMU, training beats the mean, save/load, errors,
the shipped model on the reference case, well features and run classification."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import harness
from harness.cluster import ComputeOptions
from estimators.base import EstimationError, FrictionEstimate
from estimators.calibration import IntervalCalibration
from workflows.ml_datasets import PAPER_DATASETS, DatasetSpec, classify_run, generate, load_dataset
from estimators.ml.estimator import CASE_DEPTH_MODEL, DEFAULT_MODEL, estimate, get_model
from estimators.ml.features import FEATURE_NAMES, mean_pipe_inclination, record_features
from estimators.ml.model_io import load_model, save_model
from estimators.ml.network import Architecture, TrainConfig, fit, metrics
from estimators.ml.training import cross_validate, kfold_indices

#: CI dataset: DS1's ranges, 80 s records on a coarse grid (400 cells) so that 160 runs take
#: about 25 s serially; 10 dB noise with its own seed per point.
CI_SPEC = DatasetSpec("ci", 160, (0.2, 0.83), (0.2, 0.65), (2500.0, 2770.0), seed=11,
                      noise_seed0=900_000, stop_time=80.0, fixed={"nCells": 400})
N_TRAIN = 120
#: Margin over the predict-the-mean baseline on the 40 held-out points: the network's MAE must
#: be at most this fraction of the baseline's. Measured with this spec, (16,) wd 1e-3, 1500
#: steps, weight seeds 0, 1, 2: 0.39, 0.42, 0.44 (mu_s) and 0.099, 0.091, 0.078 (mu_k), with
#: R^2 0.72-0.78 (mu_s) and 0.98-0.99 (mu_k); a network that learned nothing scores about 1.
MAE_RATIO_MAX = {"mu_s": 0.6, "mu_k": 0.2}
CI_ARCH = Architecture((16,), 1e-3)
CI_CONFIG = TrainConfig(lr=0.01, steps=1500, seed=0)


@pytest.fixture(scope="module")
def ci_data(tmp_path_factory):
    out = tmp_path_factory.mktemp("ml") / "ci"
    ds = generate(CI_SPEC, out, compute=ComputeOptions(workers=0, progress=False))
    return ds


@pytest.fixture(scope="module")
def ci_model(ci_data):
    t = ci_data.table
    return fit(t.X[:N_TRAIN], t.y[:N_TRAIN], CI_ARCH, CI_CONFIG)


def test_ci_dataset_is_complete_and_noisy(ci_data):
    c = ci_data.counts
    assert c.n_points == 160 and c.n_simulated == 160 and c.n_failed == 0
    assert c.n_kept + c.n_never_slip + c.n_no_features == c.n_simulated
    assert len(ci_data.table) == c.n_kept >= 150
    assert ci_data.table.X.shape[1] == len(FEATURE_NAMES)
    assert np.all(ci_data.table.noise_seeds >= 900_000)  # own noise seed per point
    again = load_dataset(ci_data.path)
    assert np.array_equal(again.table.X, ci_data.table.X) and again.counts == c


def test_training_beats_the_mean_baseline_on_held_out_points(ci_data, ci_model):
    t = ci_data.table
    test_x, test_y = t.X[N_TRAIN:], t.y[N_TRAIN:]
    base = metrics(test_y, np.tile(t.y[:N_TRAIN].mean(axis=0), (len(test_y), 1)))
    m = metrics(test_y, ci_model.predict(test_x))
    for j, name in enumerate(("mu_s", "mu_k")):
        ratio = m.mae[j] / base.mae[j]
        assert ratio <= MAE_RATIO_MAX[name], f"{name}: MAE {m.mae[j]:.4f} vs baseline {base.mae[j]:.4f}"
    assert m.r2[1] > 0.9


def test_training_is_reproducible(ci_data):
    t = ci_data.table
    a = fit(t.X[:60], t.y[:60], Architecture((8,)), TrainConfig(steps=200, seed=3))
    b = fit(t.X[:60], t.y[:60], Architecture((8,)), TrainConfig(steps=200, seed=3))
    c = fit(t.X[:60], t.y[:60], Architecture((8,)), TrainConfig(steps=200, seed=4))
    assert np.array_equal(a.predict(t.X), b.predict(t.X))
    assert not np.array_equal(a.predict(t.X), c.predict(t.X))


def test_cross_validation_table_and_choice(ci_data):
    t = ci_data.table
    cands = [Architecture((4,)), Architecture((16,), 1e-3)]
    cv = cross_validate(t.X, t.y, cands, TrainConfig(steps=300), k=3, groups=t.run_ids)
    assert [r.architecture for r in cv.rows] == cands
    assert cv.chosen == min(cv.rows, key=lambda r: r.loss).architecture
    assert "(chosen)" in cv.markdown()
    folds = kfold_indices(10, 3, 0, groups=list("aabbccddee"))
    assert sorted(np.concatenate(folds).tolist()) == list(range(10))
    for f in folds:  # rows of one group share a fold
        assert all((i ^ 1) in f for i in f)


def test_save_load_round_trip_gives_identical_predictions(ci_data, ci_model, tmp_path):
    ci_model.info = {"feature_range": {"min": ci_data.table.X.min(0).tolist(),
                                       "max": ci_data.table.X.max(0).tolist()},
                     "dataset": {"spec": CI_SPEC.to_dict()}}
    npz, js = save_model(ci_model, tmp_path / "m")
    assert npz.stat().st_size < 50_000
    loaded = load_model(tmp_path / "m.json")
    assert loaded.architecture == ci_model.architecture and loaded.inputs == ci_model.inputs
    assert np.array_equal(loaded.predict(ci_data.table.X), ci_model.predict(ci_data.table.X))
    rec = harness.simulate({"mu_s": 0.5, "mu_k": 0.2, "bitDepth": 2600.0, "nCells": 400},
                           80.0, 100.0, snr_db=10.0, seed=5, tau_surface=False)
    # split conformal on the 40 points the network did not see
    err = ci_data.table.y[N_TRAIN:] - ci_model.predict(ci_data.table.X[N_TRAIN:])
    cal = IntervalCalibration.fit("ml", {"mu_s": err[:, 0], "mu_k": err[:, 1]})
    a, b = estimate(rec, ci_model, cal), estimate(rec, tmp_path / "m", cal)
    assert (a.mu_s, a.mu_k) == (b.mu_s, b.mu_k) and a.intervals == b.intervals
    lo, hi = a.intervals["mu_k"]
    assert lo - a.mu_k == pytest.approx(cal.parameters["mu_k"].q_low)
    with pytest.raises(EstimationError, match="no interval calibration"):
        estimate(rec, tmp_path / "m")
    assert a.method == "ml" and a.omega_c is None and a.diagnostics["outside_training_range"] == []
    npz.write_bytes(npz.read_bytes()[:-8] + b"\0" * 8)
    with pytest.raises(ValueError, match="checksum"):
        load_model(tmp_path / "m")


def test_records_without_features_get_a_clear_error(ci_model):
    t = np.arange(0.0, 120.0, 0.01)
    well = harness.simulate({}, 1.0).parameters  # Well B's metadata, given
    cal = IntervalCalibration.fit("ml", {"mu_s": np.linspace(-1, 1, 99),
                                         "mu_k": np.linspace(-1, 1, 99)})
    base = harness.Record(time=t, tau_m=np.full(t.size, 12000.0), omega_td=np.full(t.size, 6.28),
                          sample_rate=100.0, parameters=well)
    with pytest.raises(EstimationError, match="flat"):
        estimate(base, ci_model, cal)
    short = harness.Record(time=t[:3000], tau_m=12000.0 + 3000.0 * np.sin(t[:3000]),
                           omega_td=np.full(3000, 6.28), sample_rate=100.0, parameters=well)
    with pytest.raises(EstimationError, match="at least 60 s"):
        estimate(short, ci_model, cal)
    wavy = replace(base, tau_m=12000.0 + 3000.0 * np.sin(2 * np.pi * 0.17 * t)
                   + 900.0 * np.sin(2 * np.pi * 0.5 * t), parameters={})
    with pytest.raises(EstimationError, match="has no bitDepth"):
        estimate(wavy, ci_model, cal)


def test_shipped_model_on_case_1():
    """The shipped networks on one noisy run of case 1 (2500 m, 10 dB): within 0.012 of mu_k and
    0.06 of mu_s. Measured: NN2 (default) 0.384 / 0.180, NN-case 0.358 / 0.187 (the
    75-run means of docs/ml.md); NN2 has TS MAE 0.050 (mu_s) and 0.005 (mu_k)."""
    rec = harness.simulate({"mu_s": 0.34, "mu_k": 0.187, "omega_c": 14 * math.pi / 30},
                           120.0, 100.0, snr_db=10.0, seed=1234, tau_surface=False)
    for model in (None, CASE_DEPTH_MODEL):
        e = estimate(rec, model)
        assert isinstance(e, FrictionEstimate) and e.method == "ml"
        assert abs(e.mu_k - 0.187) < 0.012 and abs(e.mu_s - 0.34) < 0.06, (model, e.as_dict())
    net = get_model()
    assert net.info["dataset"]["spec"]["name"] == "ds2"
    assert net.info["dataset"]["fmu_guid"] and "cv" in net.info
    assert DEFAULT_MODEL.with_suffix(".npz").stat().st_size < 100_000


def test_mean_pipe_inclination_of_well_b():
    rec = harness.simulate({"bitDepth": 2500.0}, 1.0, 100.0)
    # pipe 0..2270 m: 0 deg to 300 m, 0->40 to 700, 40 to 1250, 40->45 to 1325, 45 to 2270
    by_hand = (20.0 * 400 + 40.0 * 550 + 42.5 * 75 + 45.0 * 945) / 2270.0
    assert math.degrees(mean_pipe_inclination(rec)) == pytest.approx(by_hand, rel=1e-6)
    f = record_features(harness.simulate({"bitDepth": 1900.0}, 60.0, 100.0))
    assert f.bit_depth == 1900.0
    # pipe 0..1670 m: 0 deg to 300 m, 0->40 to 700, 40 to 1250, 40->45 to 1325, 45 to 1670
    by_hand = (20.0 * 400 + 40.0 * 550 + 42.5 * 75 + 45.0 * 345) / 1670.0
    assert math.degrees(f.mean_inclination) == pytest.approx(by_hand, rel=1e-6)


def test_run_classification():
    t = np.arange(0.0, 120.0, 0.01)
    rec = harness.Record(time=t, tau_m=np.zeros(t.size), omega_td=np.zeros(t.size),
                         sample_rate=100.0, parameters={"omega_c": 1.466})
    def truth(w):
        return harness.GroundTruth(t, w, w, np.zeros(t.size))
    stuck = classify_run(rec, truth(np.full(t.size, 0.5)))
    assert stuck.excluded and not stuck.steady
    steady = classify_run(rec, truth(np.where(t < 10, 0.0, 6.0)))
    assert steady.steady and not steady.excluded
    slip = classify_run(rec, truth(3.0 + 3.0 * np.sin(2 * np.pi * t / 6)))
    assert not slip.steady and not slip.excluded


def test_paper_dataset_specs():
    ds1, ds2, ts = (PAPER_DATASETS[k] for k in ("ds1", "ds2", "ts"))
    assert (ds1.n, ds1.mu_s, ds1.f_rat, ds1.depth) == (1000, (0.2, 0.83), (0.2, 0.65), (2500.0, 2770.0))
    assert (ds2.n, ds2.depth) == (1000, (1700.0, 2870.0))
    assert (ts.n, ts.mu_s, ts.f_rat, ts.depth) == (125, (0.21, 0.76), (0.23, 0.6), (1760.0, 2752.0))
    runs = ds1.campaign().runs()
    assert len(runs) == 1000
    sv = np.array([[r.start_values["mu_s"], r.start_values["mu_k"] / r.start_values["mu_s"],
                    r.start_values["bitDepth"]] for r in runs])
    lo, hi = np.array([0.2, 0.2, 2500.0]), np.array([0.83, 0.65, 2770.0])
    assert np.all(sv.min(0) >= lo - 1e-9) and np.all(sv.max(0) <= hi + 1e-9)
    assert np.all(sv.max(0) - sv.min(0) > 0.98 * (hi - lo))  # 1000 uniform points fill the box
    assert all(r.start_values["omega_c"] == pytest.approx(14 * math.pi / 30) for r in runs[:5])
    seeds = {PAPER_DATASETS[k].noise_seed0 for k in PAPER_DATASETS}
    assert len(seeds) == len(PAPER_DATASETS) and min(seeds) >= 75  # never the case seeds 0..74


def test_a_trained_network_carries_the_intervals_of_its_cross_validation(ci_data):
    """train_model keeps the split-conformal quantiles of the chosen architecture's held-out
    errors; the estimator uses them, and they cover most of 40 points no fold saw."""
    from estimators.ml.estimator import calibration_of
    from estimators.ml.training import train_model

    t = ci_data.table
    model = train_model(t.X[:N_TRAIN], t.y[:N_TRAIN], candidates=[CI_ARCH], config=CI_CONFIG,
                        k=3, groups=t.run_ids[:N_TRAIN])
    cal = calibration_of(model)
    assert cal.parameters["mu_s"].n == N_TRAIN and "cross-validation" in cal.provenance["source"]
    pred = model.predict(t.X[N_TRAIN:])
    for j, name in enumerate(("mu_s", "mu_k")):
        lo, hi = cal.interval(name, pred[:, j])
        covered = np.mean((lo <= t.y[N_TRAIN:, j]) & (t.y[N_TRAIN:, j] <= hi))
        assert covered >= 0.75, (name, covered)
