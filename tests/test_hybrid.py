"""The hybrid estimator (paper VI-D): mu_k from the RDF fixed into the observer and into a
network for mu_s given mu_k, the mu_s candidates combined by their intervals.

The combination is checked against its analytic form (precision weights 1/sigma^2); the
estimator on records where each candidate applies or not, with the sources it reports; the
noise-free accuracy on case 1 against the truth (the figures for every case and three other
depths: benchmarks/hybrid_accuracy.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import harness
from harness.cluster import ComputeOptions
from estimators import EstimationError, get_estimator
from estimators.hybrid import HYBRID_MODEL, Candidate, HybridConfig, combine, estimate
from estimators.hybrid.combine import Z90
from estimators.hybrid.estimator import ML_SOURCE, OBSERVER_SOURCE
from estimators.hybrid.replay import REPLAY_SOURCE
from estimators.ml.estimator import estimate as ml_estimate
from estimators.ml.model_io import load_model, save_model
from workflows.cases import CASES


def test_combination_is_the_precision_weighted_mean():
    a = Candidate("a", 0.30, (0.30 - Z90 * 0.01, 0.30 + Z90 * 0.01))
    b = Candidate("b", 0.33, (0.33 - Z90 * 0.02, 0.33 + Z90 * 0.02))
    c = combine([a, b])
    # sigma 0.01 and 0.02: weights 4/5 and 1/5
    assert c.weights == pytest.approx({"a": 0.8, "b": 0.2})
    assert c.value == pytest.approx(0.8 * 0.30 + 0.2 * 0.33)
    assert c.interval == pytest.approx((0.8 * a.interval[0] + 0.2 * b.interval[0],
                                        0.8 * a.interval[1] + 0.2 * b.interval[1]))
    assert c.source == "a + b"


def test_contradicting_candidates_give_none_with_both_values():
    a = Candidate("a", 0.30, (0.29, 0.31))
    b = Candidate("b", 0.40, (0.38, 0.42))
    c = combine([a, b])
    assert c.value is None and c.interval is None
    assert "contradict" in c.reason and "0.3000" in c.reason and "0.4000" in c.reason


def test_a_decisive_candidate_is_used_alone_and_none_needs_a_reason():
    a = Candidate("a", 0.34, (0.2, 0.45), decisive=True)
    b = Candidate("b", 0.36, (0.355, 0.365))
    c = combine([a, b])
    assert c.value == 0.34 and c.interval == (0.2, 0.45) and c.weights == {"a": 1.0}
    none = combine([Candidate("a", None, None, "too short"), Candidate("b", None, None, "steady")])
    assert none.value is None and "a: too short" in none.reason and "b: steady" in none.reason
    with pytest.raises(ValueError, match="reason"):
        Candidate("x", None, None)


def test_the_network_given_mu_k_round_trips_and_is_refused_by_the_ml_estimator(tmp_path):
    net = load_model(HYBRID_MODEL)
    assert net.given == ("mu_k",) and net.targets == ("mu_s",)
    row = np.array([12500.0, 6000.0, 0.166, 2000.0, 0.666, 2500.0, 0.5, 0.187])
    save_model(net, tmp_path / "copy")
    again = load_model(tmp_path / "copy")
    assert again.predict(row)[0, 0] == net.predict(row)[0, 0]
    rec = harness.simulate(CASES["1"].start_values, 120.0)
    with pytest.raises(EstimationError, match="given mu_k"):
        ml_estimate(rec, HYBRID_MODEL)


@pytest.fixture(scope="module")
def case1_600():
    return harness.simulate(CASES["1"].start_values, 600.0)


def test_noise_free_case_1_mu_s_from_the_breakaway_within_1_percent(case1_600):
    case = CASES["1"]
    est = get_estimator("hybrid")(case1_600)
    assert est.method == "hybrid"
    assert est.mu_k == pytest.approx(case.mu_k, rel=0.003)
    assert est.mu_s == pytest.approx(case.mu_s, rel=0.01)
    src = est.diagnostics["sources"]
    # both fits of the start-up are decisive on a clean record and combined by their intervals
    assert src["mu_k"] == "rdf" and src["mu_s"] == f"{REPLAY_SOURCE} + {OBSERVER_SOURCE}"
    cands = {c["source"]: c for c in est.diagnostics["candidates"]}
    assert cands[OBSERVER_SOURCE]["decisive"] and cands[REPLAY_SOURCE]["decisive"]
    assert cands[ML_SOURCE]["value"] is not None and not cands[ML_SOURCE]["decisive"]
    for p in ("mu_s", "mu_k"):
        lo, hi = est.intervals[p]
        assert lo <= getattr(case, p) <= hi
    # mu_k is the RDF's on the first 120 s, to the digit
    rdf = get_estimator("rdf")(case1_600.head(120.0))
    assert est.mu_k == rdf.mu_k and est.intervals["mu_k"] == rdf.intervals["mu_k"]


def test_a_short_noisy_record_takes_mu_s_from_the_network_alone():
    """Without the replay (a record without its set-point has none), a 120 s record at 10 dB
    has only the network's mu_s."""
    rec = harness.add_noise(harness.simulate(CASES["1"].start_values, 120.0), 10.0, 0)
    est = estimate(replace(rec, meta={}))
    cands = {c["source"]: c for c in est.diagnostics["candidates"]}
    assert cands[OBSERVER_SOURCE]["value"] is None
    assert "540 s" in cands[OBSERVER_SOURCE]["reason"]
    assert est.diagnostics["sources"]["mu_s"] == ML_SOURCE
    assert est.mu_s == cands[ML_SOURCE]["value"]
    assert est.intervals["mu_s"] == pytest.approx(tuple(cands[ML_SOURCE]["interval"]))
    assert est.mu_k == pytest.approx(CASES["1"].mu_k, rel=0.02)
    assert "set-point" in cands[REPLAY_SOURCE]["reason"]


def test_another_depth_refuses_the_network_and_says_why_mu_s_is_missing():
    sv = {**CASES["1"].start_values, "bitDepth": 2000.0}
    rec = harness.add_noise(harness.simulate(sv, 120.0), 10.0, 0)
    est = estimate(rec, HybridConfig(sources=(OBSERVER_SOURCE, ML_SOURCE)))
    assert est.mu_s is None and est.mu_k is not None
    assert "trained on another well" in est.reasons["mu_s"]
    assert "540 s" in est.reasons["mu_s"]
    # the replay needs no training: it runs the record's own string
    with_replay = estimate(rec)
    assert with_replay.diagnostics["sources"]["mu_s"] == REPLAY_SOURCE
    assert with_replay.mu_s == pytest.approx(CASES["1"].mu_s, rel=0.02)
    only_ml = estimate(rec, HybridConfig(sources=(ML_SOURCE,)))
    assert only_ml.mu_s is None and OBSERVER_SOURCE not in only_ml.reasons["mu_s"]


@pytest.mark.parametrize("mode", ["zTorque", "softTorque"])
def test_a_record_under_another_control_mode_refuses_the_network(mode):
    """The network was trained under the PI top drive: a mitigated record's spectrum is not
    one it knows, so its candidate is left out with the control mode named."""
    sv = {**CASES["1"].start_values, "controlMode": mode}
    rec = harness.add_noise(harness.simulate(sv, 120.0), 10.0, 0)
    est = estimate(rec, HybridConfig(sources=(ML_SOURCE,)))
    assert est.mu_s is None and est.mu_k is not None
    assert f"controlMode = {mode}" in est.reasons["mu_s"]
    assert "trained on pi" in est.reasons["mu_s"]


def test_a_record_the_rdf_refuses_is_refused_naming_the_rdf():
    rec = harness.simulate(CASES["1"].start_values, 120.0)
    with pytest.raises(EstimationError, match="takes mu_k from the RDF.*tau_surface"):
        estimate(replace(rec, tau_surface=None))
    with pytest.raises(ValueError, match="sources must be among"):
        HybridConfig(sources=("guess",))


def test_steady_rotation_takes_mu_s_from_the_breakaway_at_the_rdf_mu_k():
    """Case 1's frictions at 1800 m rotate steadily after the start-up: the long run says
    nothing of mu_s (the observer alone returns None, and its own mu_k is 14% low there), but
    the breakaway from rest at the RDF's mu_k pins it."""
    case = CASES["1"]
    rec = harness.simulate({**case.start_values, "bitDepth": 1800.0}, 600.0)
    est = estimate(rec)
    assert est.mu_k == pytest.approx(case.mu_k, rel=0.003)
    assert est.mu_s == pytest.approx(case.mu_s, rel=0.01)
    assert est.diagnostics["sources"]["mu_s"] == f"{REPLAY_SOURCE} + {OBSERVER_SOURCE}"
    cands = {c["source"]: c for c in est.diagnostics["candidates"]}
    assert "trained on another well" in cands[ML_SOURCE]["reason"]
    only_observer = estimate(rec, HybridConfig(sources=(OBSERVER_SOURCE, ML_SOURCE)))
    assert only_observer.mu_s == pytest.approx(case.mu_s, rel=0.01)


def test_the_comparison_reports_the_hybrid_its_candidates_and_the_baseline(tmp_path):
    """One 10 dB run of case 1 with all five methods: every row in compare.json and the report,
    the candidates' rows equal to the hybrid's own candidates, the figure written."""
    import json

    from workflows.compare import CompareConfig, run_compare

    cfg = CompareConfig(cases=("1",), runs=1,
                        methods=("observer", "rdf", "ml", "hybrid", "baseline"))
    run_compare(cfg, tmp_path, compute=ComputeOptions(workers=0, progress=False))
    doc = json.loads((tmp_path / "compare.json").read_text())
    rows = doc["cases"]["1"]["methods"]
    assert {"hybrid", "baseline", "ml_given_mu_k", "observer_given_mu_k",
            "replay_given_mu_k"} <= set(rows)
    run = json.loads(next((tmp_path / "cases" / "1" / "runs").glob("*.json")).read_text())
    run = run.get("result", run)
    cands = {c["source"]: c for c in run["estimates"]["hybrid"]["diagnostics"]["candidates"]}
    assert rows["ml_given_mu_k"]["params"]["mu_s"]["mean"] == cands[ML_SOURCE]["value"]
    # case 1 is stick-slip: the baseline's mean torque is not the kinetic torque, no number
    assert rows["baseline"]["params"]["mu_k"]["n"] == 0
    assert rows["baseline"]["params"]["mu_k"]["n_unidentified"] == 1
    assert "stick-slip" in rows["baseline"]["params"]["mu_k"]["reasons"][0]
    assert rows["baseline"]["params"]["mu_s"]["n_unidentified"] == 1
    report = (tmp_path / "report.md").read_text()
    assert "ML network, mu_k given (hybrid's)" in report and "industry baseline" in report
    assert (tmp_path / "figures" / "estimates_by_method.png").stat().st_size > 10_000
