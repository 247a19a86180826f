"""Intervals and reasons in the contract (estimators/base.py), split conformal calibration
(estimators/calibration.py) and the RDF's least-squares variance (estimators/rdf/uncertainty.py)
against independent derivations."""

from __future__ import annotations

import math

import numpy as np
import pytest

import harness
from estimators.base import Findings, FrictionEstimate
from estimators.calibration import IntervalCalibration, conformal_quantiles, shipped
from estimators.rdf import estimate as rdf_estimate
from estimators.rdf.uncertainty import Z, mean_variance, sandwich


def test_contract_requires_an_interval_for_every_returned_parameter():
    with pytest.raises(ValueError, match="without an interval"):
        FrictionEstimate("x", mu_k=0.2)
    with pytest.raises(ValueError, match="None but has an interval"):
        FrictionEstimate("x", mu_k=None, intervals={"mu_k": (0.1, 0.3)})
    with pytest.raises(ValueError, match="with a reason"):
        FrictionEstimate("x", mu_k=0.2, intervals={"mu_k": (0.1, 0.3)}, reasons={"mu_k": "?"})
    with pytest.raises(ValueError, match="low <= high"):
        FrictionEstimate("x", mu_k=0.2, intervals={"mu_k": (0.3, 0.1)})
    e = FrictionEstimate("x", mu_k=0.2, intervals={"mu_k": (0.19, 0.21)},
                         reasons={"mu_s": "steady"})
    assert e.as_dict()["intervals"] == {"mu_k": [0.19, 0.21]}
    assert e.as_dict()["reasons"] == {"mu_s": "steady"} and e.level == 0.9


def test_a_withheld_value_is_none_with_its_reason_and_kept_for_the_diagnostics():
    found = Findings({"mu_s": 0.31, "mu_k": 0.18})
    assert found.returned == {"mu_s": 0.31, "mu_k": 0.18} and found.reasons == {}
    assert found.unidentified() == {"mu_s_unidentified": None, "mu_k_unidentified": None}
    found.withhold("mu_s", "steady rotation")
    found.withhold(("mu_s", "mu_k"), "too short")  # the later reason replaces the earlier
    assert found.returned == {"mu_s": None, "mu_k": None}
    assert found.reasons == {"mu_s": "too short", "mu_k": "too short"}
    assert found.unidentified() == {"mu_s_unidentified": 0.31, "mu_k_unidentified": 0.18}
    with pytest.raises(KeyError, match="omega_c"):
        found.withhold("omega_c", "not estimated")


def test_conformal_quantiles_by_hand():
    s = np.arange(-49.0, 50.0)  # n = 99: the 5th smallest and the 95th smallest
    assert conformal_quantiles(s, 0.9) == (-45.0, 45.0)
    assert conformal_quantiles(s + 100.0, 0.9) == (0.0, 145.0)  # widened to hold 0
    # too few scores for ranks 5% and 95%: the extremes
    assert conformal_quantiles(np.arange(-4.0, 6.0), 0.9) == (-4.0, 5.0)


def test_split_conformal_covers_on_exchangeable_data(tmp_path):
    """Heteroscedastic, biased errors: calibrated on 300 draws, the normalised intervals cover
    90% (+- the binomial spread) of 20000 new draws."""
    rng = np.random.default_rng(7)

    def draw(n):
        scale = rng.uniform(0.5, 2.0, n)
        return scale, 0.3 * scale + scale * rng.standard_t(5, n)

    covered = []
    for _ in range(20):
        scale, err = draw(300)
        cal = IntervalCalibration.fit("x", {"mu_k": err / scale})
        scale, err = draw(20000)
        lo, hi = cal.interval("mu_k", 0.0, scale)
        covered.append(np.mean((lo <= err) & (err <= hi)))
    # expected 0.9003 (ranks 15 and 286 of 301), the mean of 20 has a standard error of 0.004
    assert 0.885 <= np.mean(covered) <= 0.92 and min(covered) > 0.85
    path = cal.save(tmp_path / "c.json")
    assert IntervalCalibration.load(path) == cal


def test_mean_variance_against_ar1():
    """AR(1) residuals (phi 0.9) with gaps in the mask: the estimated variance of the masked
    mean matches the scatter of the means over 400 series."""
    rng = np.random.default_rng(5)
    n, phi = 6000, 0.9
    mask = (np.arange(n) // 500) % 3 != 1  # a third of the samples in blocks left out
    means, est = [], []
    for _ in range(400):
        e = rng.standard_normal(n)
        r = np.empty(n)
        r[0] = e[0]
        for i in range(1, n):
            r[i] = phi * r[i - 1] + e[i]
        means.append(r[mask].mean())
        est.append(mean_variance(r, mask, 200))
    assert np.mean(est) == pytest.approx(np.var(means), rel=0.2)


def test_sandwich_of_ordinary_least_squares():
    """iid residuals: the sandwich with lag 0 is the textbook (J^T J)^-1 sigma^2 (large n)."""
    rng = np.random.default_rng(6)
    J = np.column_stack([np.ones(5000), rng.standard_normal(5000)])
    r = 2.0 * rng.standard_normal(5000)
    cov = sandwich(J, r, np.ones(5000, bool), 0)
    assert np.allclose(cov, 4.0 * np.linalg.inv(J.T @ J), rtol=0.1)


def test_rdf_interval_against_the_seed_to_seed_spread():
    """Case 1 at 10 dB, 12 seeds: the interval's standard deviation (half width / 1.645) is the
    spread of mu_k over the seeds within the sampling error of 12 seeds, and most intervals
    hold the truth."""
    rec = harness.simulate({"mu_s": 0.34, "mu_k": 0.187}, 120.0)
    ests = [rdf_estimate(harness.add_noise(rec, 10.0, 100 + s)) for s in range(12)]
    mu = np.array([e.mu_k for e in ests])
    sd = np.array([(e.intervals["mu_k"][1] - e.intervals["mu_k"][0]) / (2 * Z) for e in ests])
    assert 0.6 < np.mean(sd) / np.std(mu, ddof=1) < 1.6
    assert sum(lo <= 0.187 <= hi for lo, hi in (e.intervals["mu_k"] for e in ests)) >= 9


def test_shipped_calibrations_are_from_the_calibration_sets_only():
    """The shipped files name their calibration set, whose seeds differ from every test set's
    (coverage is never measured on calibration data)."""
    from workflows.coverage import SETS

    tests = [s for s in SETS.values() if s.role == "test"]
    for cal in (shipped("observer"),
                IntervalCalibration.load(_sidecar("reference_well")),
                IntervalCalibration.load(_sidecar("case_depth_2500m"))):
        prov = cal.provenance
        src = SETS[prov["set"]]
        assert src.role == "calibration" and prov["sampling_seed"] == src.sampling_seed
        for t in tests:
            assert t.sampling_seed != src.sampling_seed
            lo, hi = prov["noise_seeds"]
            assert hi < t.noise_seed0 or lo > t.noise_seed0 + t.n - 1
        for p in cal.parameters.values():
            assert p.q_low <= 0.0 <= p.q_high and p.n >= 100 and math.isfinite(p.q_high)


def _sidecar(name: str):
    from estimators.ml.estimator import CALIBRATION_SUFFIX
    from estimators.ml.model_io import MODELS_DIR

    return MODELS_DIR / f"{name}{CALIBRATION_SUFFIX}"


def test_the_cross_well_sets_draw_a_well_each_and_never_join_well_b_s_calibration(tmp_path):
    """wells-test draws its own well per record from the prior of wells (other bit depths,
    surveys and strings, a 600 s record for the observer), is left out of the default study,
    and a calibration of the observer from Well B's set and the cross-well set at once is
    refused before any work, naming both."""
    from workflows.coverage import SETS, fit_calibrations

    spec = SETS["wells-test"].spec()
    runs = spec.runs()[:6]
    depths = {r.start_values["bitDepth"] for r in runs}
    assert len(runs) == 6 and len(depths) == 6 and spec.stop_time == 600.0
    assert all(1000.0 <= d <= 6000.0 for d in depths)
    with pytest.raises(ValueError, match="observer's calibration would be fitted from two "
                                         "sets, calibration and wells-calibration"):
        fit_calibrations(tmp_path, sets=["calibration", "wells-calibration"])


def test_the_accuracy_cells_count_errors_withheld_and_refused_values_by_class():
    """coverage_cells / class_cells on hand-made run documents: the median and 90th
    percentile of |estimate - true| / true over the returned values, the share withheld
    among those estimated, and one cell per class."""
    from estimators.base import EstimateDocument
    from workflows.coverage import accuracy_table, class_cells, coverage_cells

    def doc(mu_k, true, cls, ok=True):
        est = EstimateDocument(ok=ok, mu_k=mu_k,
                               intervals={} if mu_k is None else {"mu_k": (mu_k - 0.01,
                                                                           mu_k + 0.01)},
                               reasons={} if mu_k is not None or not ok else
                               {"mu_k": "withheld: steady"},
                               error=None if ok else "refused")
        return {"true": {"mu_k": true}, "classes": {"trajectory": cls},
                "estimates": {"rdf": est.to_dict()}}

    docs = [doc(0.11, 0.10, "vertical"), doc(0.19, 0.20, "vertical"),
            doc(0.33, 0.30, "horizontal"), doc(None, 0.2, "horizontal"),
            doc(None, 0.2, "horizontal", ok=False)]
    cell = next(c for c in coverage_cells(docs, "s") if c.parameter == "mu_k")
    rel = np.array([0.1, 0.05, 0.1])  # |0.11-0.1|/0.1, |0.19-0.2|/0.2, |0.33-0.3|/0.3
    assert (cell.returned, cell.refused, cell.not_identified) == (3, 1, 1)
    assert cell.median_rel_error == pytest.approx(np.median(rel))
    assert cell.p90_rel_error == pytest.approx(np.percentile(rel, 90))
    assert cell.not_identified_share == pytest.approx(1 / 4)
    by = {c.set: c for c in class_cells(docs, "s") if c.parameter == "mu_k"}
    assert by["s (trajectory vertical, 2 draws)"].median_rel_error == pytest.approx(0.075)
    assert by["s (trajectory horizontal, 3 draws)"].returned == 1
    assert "| s | rdf | mu_k | 3 | 10.0% | 10.0% | 25.0% |" in accuracy_table([cell])
