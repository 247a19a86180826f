"""The every-well network (the ML estimator's default on every well but Well B): dimensionless
features checked against the physics, the shipped network on wells it never saw, the refusal
outside its prior, the merge of member networks against their own predictions, and a tiny
training smoke test. Nothing heavy is trained here (benchmarks/ml_every_well.py measures the
network on 600 held-out wells)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import harness
from harness.units import GRAVITY
from harness.well import Section, Survey, Well
from harness.well_file import read_well_file
from harness.well_prior import write_sample

from estimators.base import EstimationError
from estimators.ml.estimator import (EVERY_WELL_MODEL, SCALE_TARGETS, TARGETS, default_model_for,
                                     estimate, get_model)
from estimators.ml.model_io import PRIOR_FEATURES, load_model, save_model
from estimators.ml.network import Architecture, TrainConfig, fit, input_transform, merge, Scaler
from estimators.ml.prior_features import (PRIOR_FEATURE_NAMES, coulomb_centroid, prior_features)
from workflows.ml_prior import SETS, PriorTable, noisy, train, training_prior

#: Draws of the benchmark's held-out set (prior seed 1003, never in training or calibration)
#: that this test simulates; their noise seeds are the benchmark's.
HELD_OUT = tuple(range(24))
#: Largest median |relative error| accepted on the returned values of those draws: the
#: issue's targets (measured 10.5% and 1.9% on these 24; 7.3% and 1.6% on the benchmark's 600).
MEDIAN_TOLERANCE = {"mu_s": 0.15, "mu_k": 0.05}
#: Largest single |relative error|: about twice the largest measured on them (19% and 16%).
MAX_TOLERANCE = {"mu_s": 0.4, "mu_k": 0.35}


@pytest.fixture(scope="module")
def held_out(tmp_path_factory):
    """(well file, noisy record) of the first held-out draws, 120 s at 100 Hz, 10 dB."""
    folder = tmp_path_factory.mktemp("wells")
    sample = write_sample(max(HELD_OUT) + 1, folder, SETS["test"].seed, training_prior())
    out = []
    for i in HELD_OUT:
        wf = read_well_file(sample.files[i])
        rec = harness.simulate(wf.simulation_start_values(), 120.0, 100.0, tau_surface=False)
        out.append((wf, noisy(rec, SETS["test"].noise_seed0 + i)))
    return out


def test_the_every_well_network_is_the_default_off_well_b(held_out):
    for _, rec in held_out:
        assert default_model_for(rec) == EVERY_WELL_MODEL
    net = get_model(EVERY_WELL_MODEL)
    assert net.features == PRIOR_FEATURES and net.log_targets
    assert net.targets == TARGETS + SCALE_TARGETS
    assert net.info["prior"]["shear_modulus"] == [60e9, 81e9]
    assert net.info["identified_scale"] == {"mu_s": 0.10}
    for suffix in (".npz", ".json", ".intervals.json", ".campaigns.json"):
        f = EVERY_WELL_MODEL.with_name(EVERY_WELL_MODEL.name + suffix)
        assert f.is_file() and f.stat().st_size < 3_000_000


def test_held_out_wells_are_estimated_within_tolerance(held_out):
    errors = {"mu_s": [], "mu_k": []}
    covered = 0
    for wf, rec in held_out:
        est = estimate(rec)
        for p in ("mu_s", "mu_k"):
            value = getattr(est, p)
            if value is None:  # steady rotation, or not identified: withheld with its reason
                assert p in est.reasons and est.diagnostics[f"{p}_unidentified"] is not None
                continue
            true = getattr(wf, p)
            errors[p].append(abs(value - true) / true)
            lo, hi = est.intervals[p]
            assert lo < value < hi
            covered += lo <= true <= hi
    assert len(errors["mu_s"]) >= 6 and len(errors["mu_k"]) >= 18  # measured 11 and 22
    for p in errors:
        assert np.median(errors[p]) < MEDIAN_TOLERANCE[p], (p, errors[p])
        assert max(errors[p]) < MAX_TOLERANCE[p], (p, errors[p])
    assert covered >= 0.7 * (len(errors["mu_s"]) + len(errors["mu_k"]))  # measured 30 of 33


def test_a_record_outside_the_prior_is_refused_naming_the_quantity(held_out):
    _, rec = held_out[0]
    with pytest.raises(EstimationError, match=r"bit depth 7500 m is outside the prior the "
                                              r"network was trained on \(1000-6000 m\)"):
        estimate(_deeper(rec, 7500.0))
    soft = replace(rec, parameters={**rec.parameters, "pipe.G": 50e9})
    with pytest.raises(EstimationError, match=r"pipe\.G 50 GPa is outside the prior .*\(60-81 GPa\)"):
        estimate(soft)


def _deeper(rec, depth: float):
    """The record with its bit at ``depth`` [m]: the drill pipe lengthened, the survey held
    straight past its end (so the well can be built and only its depth leaves the prior)."""
    import tempfile
    from pathlib import Path

    s = Well.from_record(rec).survey
    rows = np.column_stack([s.md, np.degrees(s.inc), np.degrees(s.azi)])
    rows = np.vstack([rows, [depth + 500.0, rows[-1, 1], rows[-1, 2]]])
    path = Path(tempfile.mkdtemp()) / "stretched.csv"
    path.write_text("MD,inc,azi\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows) + "\n")
    return replace(rec, parameters={**rec.parameters, "bitDepth": depth,
                                    "surveyFile": str(path)})


def _scaled(rec, a: float):
    """The record of the same string with every density and shear modulus (and mud) times a,
    the top drive's J_TD, kp and ki times a: c, T and the modes stay, C, D and Z scale by a,
    so the motion is the same and every torque scales by a."""
    p = dict(rec.parameters)
    for k, v in rec.parameters.items():
        if k.endswith((".rho", ".G")) or k in ("mudDensity", "J_TD", "kp", "ki"):
            p[k] = float(v) * a
    return p


def test_features_are_unchanged_when_torque_and_coulomb_scale_scale_together(held_out):
    """Scaling a record's torque and its well's Coulomb scale (and every other torque scale)
    by the same factor leaves every feature as it was: they are dimensionless."""
    _, rec = held_out[1]
    a = 1.7
    scaled = replace(rec, parameters=_scaled(rec, a), tau_m=rec.tau_m * a)
    f0, f1 = prior_features(rec), prior_features(scaled)
    assert math.isclose(f1.scales.coulomb, a * f0.scales.coulomb, rel_tol=1e-9)
    np.testing.assert_allclose(f1.as_array(), f0.as_array(), rtol=1e-9, atol=1e-12)


def test_the_simulated_scaled_string_gives_the_same_features(held_out):
    """The physical similarity the features rest on: the FMU run on the scaled string (above)
    gives the same speeds and a times the torque, hence the same features."""
    wf, _ = held_out[2]
    sv = wf.simulation_start_values()
    rec0 = harness.simulate(sv, 60.0, 20.0, tau_surface=False)
    sv1 = {**sv, **{k: v for k, v in _scaled(rec0, 2.0).items() if k in sv}}
    rec1 = harness.simulate(sv1, 60.0, 20.0, tau_surface=False)
    np.testing.assert_allclose(rec1.omega_td, rec0.omega_td, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(rec1.tau_m, 2.0 * rec0.tau_m, rtol=1e-6,
                               atol=1e-9 * np.max(np.abs(rec0.tau_m)))
    np.testing.assert_allclose(prior_features(rec1).as_array(), prior_features(rec0).as_array(),
                               rtol=1e-5, atol=1e-9)


def test_lowest_mode_against_the_fmu_and_the_quarter_wave(held_out):
    for _, rec in held_out:
        fmu = rec.calculated["torsionalModeFrequency"]
        assert math.isclose(Well.from_record(rec).lowest_mode(), fmu, rel_tol=0.01)
    # one uniform section: the quarter wave pi/(2T) exactly
    survey = Survey.from_stations([[0.0, 30.0, 0.0], [3000.0, 30.0, 0.0]])
    pipe = Section("pipe", 2000.0, 0.127, 0.108, 80e9, 7850.0)
    uniform = Well((pipe,), survey)
    assert math.isclose(uniform.lowest_mode(), math.pi / (2 * uniform.travel_time), rel_tol=1e-9)
    # a straight inclined uniform string: gravity side force constant, centroid at half
    assert math.isclose(coulomb_centroid(uniform), 0.5, rel_tol=1e-6)
    C = pipe.r_o * GRAVITY * pipe.rho * pipe.A * math.sin(math.radians(30.0)) * pipe.length
    assert math.isclose(uniform.coulomb_integral(), C, rel_tol=1e-6)


def test_merge_predicts_the_mean_of_its_members():
    """merge() of three members (two for mu_s, one for mu_k, each its own output scaling) gives
    the geometric mean of the mu_s members' predictions and the mu_k member's own."""
    rng = np.random.default_rng(0)
    x = rng.uniform(0.5, 2.0, size=(40, len(PRIOR_FEATURE_NAMES)))
    y = rng.uniform(0.1, 0.8, size=(40, 2))
    xs = Scaler.fit(input_transform(x, PRIOR_FEATURE_NAMES, (), PRIOR_FEATURES))
    cfg = TrainConfig(steps=30)
    members = [fit(x[rows], y[rows][:, [j]], Architecture((3, 2)), replace(cfg, seed=seed),
                   PRIOR_FEATURE_NAMES, (), (t,), PRIOR_FEATURES, True, xs)
               for rows, j, t, seed in ((slice(0, 30), 0, "mu_s", 0),
                                        (slice(10, 40), 0, "mu_s", 1),
                                        (slice(None), 1, "mu_k", 2))]
    merged = merge(members, ("mu_s", "mu_k"))
    got = merged.predict(x)
    mu_s = np.sqrt(members[0].predict(x)[:, 0] * members[1].predict(x)[:, 0])
    np.testing.assert_allclose(got[:, 0], mu_s, rtol=1e-9)
    np.testing.assert_allclose(got[:, 1], members[2].predict(x)[:, 0], rtol=1e-9)
    assert merged.architecture.hidden == (9, 6)


def test_tiny_training_smoke(held_out, tmp_path):
    """The training path end to end on a handful of rows: fold members and error-scale
    outputs merged, the prior and the identification limit stored, a save/load round trip
    that predicts the same."""
    rows = np.array([prior_features(rec).as_array() for _, rec in held_out] * 2)
    y = np.array([[wf.mu_s, wf.mu_k] for wf, _ in held_out] * 2)
    table = PriorTable(rows, y, np.zeros(len(y), dtype=bool),
                       [f"r{i % len(held_out)}" for i in range(len(y))],
                       [{}] * len(y), {})
    model = train(table, {}, architecture=Architecture((4,)), config=TrainConfig(steps=50),
                  folds=2)
    assert model.architecture.hidden == (24,)  # (2 targets x 2 folds + 2 scales) x 4 units
    assert model.info["prior"] == training_prior().to_dict()
    save_model(model, tmp_path / "m")
    again = load_model(tmp_path / "m")
    np.testing.assert_array_equal(again.predict(rows), model.predict(rows))
    assert again.features.names == PRIOR_FEATURE_NAMES and again.log_targets
    assert np.all(model.predict(rows) > 0)
