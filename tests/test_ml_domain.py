"""ML on a new well: the shipped Well B network refuses records of another string or survey
(inclination alone is not enough; without a network named, such a record goes to the
every-well network instead), the domain a dataset records is the one its spec implies, and
`ml-study --well ... --ship` makes a network that `estimate --ml-model DIR` uses."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import harness
from estimators.base import EstimationError
from estimators.ml.domain import TrainingDomain, model_domain
from estimators.ml.estimator import (CASE_DEPTH_MODEL, EVERY_WELL_MODEL, REFERENCE_WELL_MODEL,
                                     default_model_for, estimate, get_model)

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "examples" / "example_well.toml"


def test_the_shipped_network_knows_its_well():
    dom = model_domain(get_model().info)
    assert dom is not None and dom.ranges == {"bitDepth": [1700.0, 2870.0]}
    assert dom.fixed["bha.length"] == 230.0 and dom.fixed["normalForceModel"] == "gravity"
    assert model_domain(get_model(CASE_DEPTH_MODEL).info).fixed["bitDepth"] == 2500.0


def test_a_well_b_record_is_estimated():
    est = estimate(harness.simulate({}, stop_time=120.0))
    assert est.diagnostics["domain"].startswith("inside the training domain")
    assert est.mu_s is not None


@pytest.mark.parametrize("change, needle", [
    # another BHA, the survey (and so the mean pipe inclination) unchanged
    ({"bha.length": 180.0}, "bha.length = 180 m (trained on 230 m)"),
    ({"bha.od": 0.2032, "bha.id": 0.0714}, "bha.od = 0.2032 m (trained on 0.2019 m)"),
    ({"nMidSections": 1, "midSection[1].length": 150.0}, "nMidSections = 1 (trained on 0)"),
    ({"normalForceModel": "softString"}, "normalForceModel = softString (trained on gravity)"),
    ({"kp": 30000.0}, "kp = 30000 N.m.s/rad (trained on 38000 N.m.s/rad)"),
    ({"bitDepth": 3000.0}, "bitDepth = 3000 m (trained on 1700-2870 m)"),
    ({"surveyFile": str(EXAMPLE.parent / "example_survey.csv"), "bitDepth": 2500.0},
     "the survey's direction departs from the training survey's by up to"),
])
def test_a_record_of_another_well_is_refused(change, needle):
    rec = harness.simulate(change, stop_time=120.0)
    with pytest.raises(EstimationError) as exc:
        estimate(rec, REFERENCE_WELL_MODEL)
    assert "was trained on another well" in str(exc.value) and needle in str(exc.value), exc.value
    # no network named: the every-well network takes the record (Well B's network would refuse)
    assert default_model_for(rec) == EVERY_WELL_MODEL
    assert default_model_for(harness.simulate({}, stop_time=1.0)) == REFERENCE_WELL_MODEL


def test_the_domain_of_records_is_the_domain_of_their_campaign():
    """Built from two simulated records' effective parameters (the FMU's values) and from a
    campaign spec with the FMU's defaults: the same fixed values and ranges."""
    spec = {"fixed": {"omega_c": 1.4660765716752366}, "random": {"n": 2, "seed": 0, "ranges": {
        "bitDepth": [2000.0, 2600.0], "mu_s": [0.3, 0.4], "f_rat": [0.5, 0.6]}}}
    from_spec = TrainingDomain.from_campaign(spec)
    recs = [harness.simulate({"bitDepth": d, "omega_c": 1.4660765716752366}, stop_time=1.0)
            for d in (2000.0, 2600.0)]
    from_records = TrainingDomain.from_parameter_sets([r.parameters for r in recs])
    assert from_records.ranges == from_spec.ranges == {"bitDepth": [2000.0, 2600.0]}
    assert from_records.fixed.keys() == from_spec.fixed.keys()
    for k, v in from_spec.fixed.items():
        assert from_records.fixed[k] == pytest.approx(v) if not isinstance(v, str) \
            else from_records.fixed[k] == v
    assert np.allclose(from_records.survey, from_spec.survey)


def test_ml_study_for_a_well_ships_a_network_that_estimate_uses(tmp_path):
    out = tmp_path / "study"
    r = subprocess.run([sys.executable, "-m", "harness", "ml-study", "--well", str(EXAMPLE),
                        "--out", str(out), "--scale", "0.02", "--workers", "0", "--folds", "2",
                        "--steps", "100", "--ship", "--no-progress"],
                       capture_output=True, text=True, cwd=REPO, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    for name in ("model.json", "model.npz", "report.md", "metrics.json", "test_scatter.png",
                 "train/features.npz", "test/dataset.json"):
        assert (out / name).exists(), name
    dom = model_domain(get_model(out).info)
    lo, hi = dom.ranges["bitDepth"]  # what the 20 training records span, within 0.9-1.1 x 2300 m
    assert 2070.0 <= lo < 2300.0 < hi <= 2530.0
    assert dom.fixed["normalForceModel"] == "softString" and dom.fixed["nMidSections"] == 1
    rec = harness.simulate(harness.read_well_file(EXAMPLE).simulation_start_values(),
                           stop_time=120.0)
    data = harness.write_rig_data(tmp_path / "rig.csv", rec)
    r = subprocess.run([sys.executable, "-m", "harness", "estimate", str(data), "--well",
                        str(EXAMPLE), "--method", "ml", "--ml-model", str(out), "--json"],
                       capture_output=True, text=True, cwd=REPO, timeout=300)
    assert r.returncode == 0, r.stderr
    row = json.loads(r.stdout)
    assert row["method"] == "ml" and 0.0 < row["mu_k"] < 1.0 and 0.0 < row["mu_s"] < 2.0
    r = subprocess.run([sys.executable, "-m", "harness", "estimate", str(data), "--well",
                        str(EXAMPLE), "--method", "ml", "--ml-model", str(REFERENCE_WELL_MODEL)],
                       capture_output=True, text=True, cwd=REPO, timeout=300)
    assert r.returncode == 2 and "was trained on another well" in r.stderr
    assert r.stderr.count("\n") == 1
    # no network named: the every-well network takes it (this noise-free record turns almost
    # steadily, its top-drive speed swinging 0.5%: unlike its stick-slip training, refused)
    r = subprocess.run([sys.executable, "-m", "harness", "estimate", str(data), "--well",
                        str(EXAMPLE), "--method", "ml"], capture_output=True, text=True,
                       cwd=REPO, timeout=300)
    assert r.returncode == 2 and str(EVERY_WELL_MODEL) in r.stderr, r.stderr
    assert "speed_swing" in r.stderr and "was trained on another well" not in r.stderr
