"""The comparison job (workflows.compare) and the estimators' accuracy regression.

The regression test runs a reduced comparison, the full job's first CI_RUNS noise seeds (every
case, the paper's three estimators and the hybrid, the full job's records: 600 s for the
observer and the hybrid, its first 120 s for the RDF and the ML estimator, 10 dB), on two dask
workers, and checks every cell of Tables
II/III against thresholds derived from MEASURED below. The runs are deterministic (fixed seeds,
deterministic plant and estimators), so the measured figures reproduce exactly on this
machine; the margins let a change through that moves the estimates by less than their
sampling error, and fail one that makes any estimator's bias or spread worse than that.

Re-measure (after a deliberate change of an estimator, e.g. the observer):

    .venv/bin/python tests/test_compare.py                    # runs the reduced comparison
    .venv/bin/python tests/test_compare.py out/compare-full   # or reads seeds 0..5 of a full run

prints a new MEASURED table to paste here, with the date.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import harness  # noqa: E402
from harness.campaign import CampaignSpec, run_campaign  # noqa: E402
from workflows.cases import CASES, METHODS  # noqa: E402
from workflows.compare import (CompareConfig, EstimateRun, ParamStats, aggregate_case,  # noqa: E402
                             case_documents, case_spec, estimate_one, run_compare)
from harness.cluster import ComputeOptions  # noqa: E402
from harness.noise import NoiseSpec  # noqa: E402

#: The reduced comparison of CI: seeds 0..CI_RUNS-1 of every case, the full job's settings, the
#: paper's three estimators and the hybrid.
CI_RUNS = 6
CI_METHODS = METHODS + ("hybrid",)
CI_CONFIG = CompareConfig(runs=CI_RUNS, methods=CI_METHODS)

#: Measured (bias, std) of the reduced comparison, per (case, method, parameter).
#: Provenance: 2026-12-12, `.venv/bin/python tests/test_compare.py out/compare-full`, i.e.
#: seeds 0..5 of the full 75-run job of the README (`benchmarks/compare_speed.py`), whose run
#: files are those of the reduced run; observer of main at 387ba8c. The observer's start-up
#: stage (issue #4) has weight 0 at 10 dB, so its 10 dB figures are those of 5346aa1; its twins'
#: vectorised step (after 3631de7) changed no digit (full run of 11:10 UTC, same table). The
#: hybrid's cells: 2026-12-18, the same command on out/compare8 (the 75-run job of
#: docs/hybrid.md, its start-up replay at 6207022; the later interval rule for flat costs moves
#: no estimate). For reference, the 75-run figures are in the README ("Comparison with the
#: paper").
MEASURED: dict[tuple[str, str, str], tuple[float, float]] = {
    ('1', 'observer', 'mu_s'): (-0.00655, 0.01429),
    ('1', 'observer', 'mu_k'): (-0.00203, 0.00056),
    ('1', 'rdf', 'mu_k'): (-0.00013, 0.00240),
    ('1', 'ml', 'mu_s'): (+0.01894, 0.00355),
    ('1', 'ml', 'mu_k'): (+0.00033, 0.00056),
    ('1', 'hybrid', 'mu_s'): (-0.00180, 0.00115),
    ('1', 'hybrid', 'mu_k'): (-0.00020, 0.00227),
    ('2', 'observer', 'mu_s'): (-0.02164, 0.01316),
    ('2', 'observer', 'mu_k'): (-0.00026, 0.00104),
    ('2', 'rdf', 'mu_k'): (+0.00163, 0.00285),
    ('2', 'ml', 'mu_s'): (+0.00538, 0.00519),
    ('2', 'ml', 'mu_k'): (-0.00348, 0.00085),
    ('2', 'hybrid', 'mu_s'): (+0.00135, 0.00385),
    ('2', 'hybrid', 'mu_k'): (+0.00151, 0.00294),
    ('1-text', 'observer', 'mu_s'): (-0.00621, 0.00398),
    ('1-text', 'observer', 'mu_k'): (+0.00087, 0.00068),
    ('1-text', 'rdf', 'mu_k'): (+0.00107, 0.00192),
    ('1-text', 'ml', 'mu_s'): (+0.04381, 0.00472),
    ('1-text', 'ml', 'mu_k'): (-0.00527, 0.00111),
    ('1-text', 'hybrid', 'mu_s'): (+0.00183, 0.00232),
    ('1-text', 'hybrid', 'mu_k'): (+0.00124, 0.00192),
}


def thresholds(bias: float, std: float, n: int = CI_RUNS) -> tuple[float, float]:
    """(max |bias|, max std) from a measured (bias, std) over n runs.

    bias: the measured |bias| plus 1.5 standard errors of the mean (1.5*std/sqrt(n)), at
    least 0.001 (0.5% of the smallest mu_k): a change that shifts the mean by more than its
    sampling error fails. std: 1.5 times the measured std plus 0.0005 (the std of 6 runs
    scatters by about 30%).
    """
    return abs(bias) + max(1.5 * std / math.sqrt(n), 0.001), 1.5 * std + 0.0005


def _measured_from(doc_cases: dict[str, Any]) -> dict[tuple[str, str, str], tuple[float, float]]:
    out = {}
    for c, cs in doc_cases.items():
        for m, ms in cs["methods"].items():
            for p, cell in ms["params"].items():
                if cell["mean"] is not None:
                    out[(c, m, p)] = (cell["bias"], cell["std"])
    return out


def _measured_table(measured: dict[tuple[str, str, str], tuple[float, float]]) -> str:
    lines = ["MEASURED: dict[tuple[str, str, str], tuple[float, float]] = {"]
    for (c, m, p), (b, s) in measured.items():
        lines.append(f"    ({c!r}, {m!r}, {p!r}): ({b:+.5f}, {s:.5f}),")
    return "\n".join(lines + ["}"])


# ---- the reduced comparison (one run for the module) ---------------------------------------
@pytest.fixture(scope="module")
def reduced(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("compare")
    res = run_compare(CI_CONFIG, out, compute=ComputeOptions(workers=2, progress=False),
                      command="tests/test_compare.py")
    # as written (a later test resumes into the same folder with fewer cases)
    on_disk = json.loads((out / "compare.json").read_text())
    return out, res, on_disk


CELLS = [(c, m, p) for c in CASES for m in CI_METHODS for p in ("mu_s", "mu_k")
         if not (m == "rdf" and p == "mu_s")]


def test_reduced_comparison_is_complete(reduced):
    _, res, _ = reduced
    for c in CASES:
        cs = res.cases[c]
        assert cs["n_done"] == CI_RUNS and cs["n_failed_runs"] == 0
        for m in CI_METHODS:
            assert cs["methods"][m]["n_ok"] == CI_RUNS, cs["methods"][m]["errors"]
    # the RDF reports no mu_s (N.A. in the paper too)
    assert "mu_s" not in res.cases["1"]["methods"]["rdf"]["params"]
    # runtimes are recorded per estimate; the observer's 600 s record costs seconds
    assert res.cases["1"]["methods"]["observer"]["runtime_median"] > 0.5
    assert 0 < res.cases["1"]["methods"]["ml"]["runtime_median"] < 1.0


@pytest.mark.parametrize("cell", CELLS, ids=["-".join(x) for x in CELLS])
def test_accuracy_regression(reduced, cell):
    """Bias and spread of every cell within the thresholds from MEASURED."""
    case_name, method, param = cell
    if cell not in MEASURED:
        pytest.fail(f"no measured figure for {cell}: re-measure (module docstring)")
    _, res, _ = reduced
    got = res.cases[case_name]["methods"][method]["params"][param]
    max_bias, max_std = thresholds(*MEASURED[cell])
    assert got["n"] == CI_RUNS
    assert abs(got["bias"]) <= max_bias, (
        f"{cell}: |bias| {abs(got['bias']):.5f} > {max_bias:.5f} (measured {MEASURED[cell]})")
    assert got["std"] <= max_std, (
        f"{cell}: std {got['std']:.5f} > {max_std:.5f} (measured {MEASURED[cell]})")


def test_resume_makes_no_new_run(reduced):
    out, res, _ = reduced
    again = run_compare(CI_CONFIG, out, compute=ComputeOptions(workers=0, progress=False),
                        figures=False)
    assert all(c["session_ok"] == 0 and c["skipped"] == CI_RUNS
               for c in again.doc["campaigns"].values())
    assert _measured_from(again.cases) == _measured_from(res.cases)
    # fewer runs than are on disk: only those seeds are aggregated
    fewer = run_compare(CompareConfig(runs=2, cases=("1",), methods=CI_METHODS), out,
                        compute=ComputeOptions(workers=0, progress=False), figures=False)
    assert fewer.cases["1"]["methods"]["rdf"]["params"]["mu_k"]["n"] == 2


def test_report_and_json(reduced):
    out, _, doc = reduced
    cell = doc["cases"]["1"]["methods"]["observer"]["params"]["mu_s"]
    assert {"mean", "std", "bias", "rmse", "n", "paper_mean", "paper_std"} <= set(cell)
    assert (cell["paper_mean"], cell["paper_std"]) == (0.358, 0.02)
    assert doc["cases"]["1-text"]["methods"]["ml"]["params"]["mu_s"]["paper_mean"] is None
    # every returned estimate has its interval; the cell its coverage and mean width
    assert 0.0 <= cell["coverage"] <= 1.0 and cell["mean_width"] > 0
    lo, hi = cell["mean_interval"]
    assert lo < cell["mean"] < hi
    for case_doc in doc["cases"].values():
        rdf = case_doc["methods"]["rdf"]["params"]
        assert rdf["omega_c"]["n_unidentified"] == CI_RUNS and rdf["omega_c"]["reasons"]
    text = (out / "report.md").read_text()
    assert "Table II" in text and "Table III" in text and "0.1892 (0.03)" in text
    assert "90% interval coverage" in text and "not identified in 6 runs" in text
    names = {p.name for p in (out / "figures").glob("*.png")}
    assert {"observer_convergence.png", "estimates_scatter.png",
            "timeseries_case-1.png", "rdf_omega_c_search_case-2.png"} <= names
    assert all((out / "figures" / n).stat().st_size > 10_000 for n in names)


# ---- failures are recorded, the job goes on ------------------------------------------------
def test_failures_are_recorded(tmp_path):
    """A run the FMU rejects goes to failed/; an estimator that refuses its record is recorded
    in the run's document and the other estimators' results stand."""
    spec = CampaignSpec(name="compare-failures", fixed={"mu_s": 0.34, "nCells": 200},
                        grid={"mu_k": [0.187, 0.5]}, seeds=[0], noise=NoiseSpec(snr_db=10.0),
                        stop_time=50.0)
    proc = EstimateRun.make("1", 50.0, METHODS, CI_CONFIG.model())
    summary = run_campaign(spec, tmp_path, serial=True, progress=False, process=proc)
    assert summary.n_done == 1 and summary.n_failed == 1
    assert "mu_k" in summary.failures[0]["error"]
    docs, fails = case_documents(tmp_path, spec)
    assert len(fails) == 1
    est = docs[0]["estimates"]
    # 50 s: too short for the observer (60 s at least) and for the ML features (40 s after
    # the first 20 s); the RDF estimates
    for m in ("observer", "ml"):
        assert not est[m]["ok"] and est[m]["error_type"] == "EstimationError", est[m]
    assert est["rdf"]["ok"] and abs(est["rdf"]["mu_k"] - 0.187) < 0.02
    stats = aggregate_case("1", docs, METHODS, 2, fails)
    assert stats.methods["observer"].n_failed == 1 and stats.methods["observer"].n_ok == 0
    assert stats.methods["rdf"].n_ok == 1 and stats.n_failed_runs == 1
    assert stats.methods["ml"].errors[0]["seed"] == 0


def test_estimate_one_unknown_method_is_an_error():
    record = harness.simulate({}, stop_time=1.0)
    from estimators.methods import NAMES

    with pytest.raises(ValueError, match=f"unknown method .kalman.: {', '.join(NAMES)}$"):
        estimate_one("kalman", record)


def test_param_stats_against_numpy():
    x = np.array([0.33, 0.35, 0.36, 0.34])
    st = ParamStats.of(x, 0.34, (0.358, 0.02))
    assert st.mean == pytest.approx(x.mean()) and st.std == pytest.approx(x.std(ddof=1))
    assert st.bias == pytest.approx(x.mean() - 0.34)
    assert st.rmse == pytest.approx(np.sqrt(np.mean((x - 0.34) ** 2)))
    assert st.paper_bias == pytest.approx(0.018)
    assert st.better_bias is True and st.better_std is True
    worse = ParamStats.of([0.30, 0.40], 0.34, (0.358, 0.02))
    assert worse.better_std is False
    none = ParamStats.of([], 0.29, None)
    assert none.n == 0 and none.mean is None and none.better_bias is None


def test_case_spec_shares_the_definitions():
    spec = case_spec("2", CompareConfig(runs=3, first_seed=5))
    assert spec.fixed == {"mu_s": 0.45, "mu_k": 0.28} and spec.seeds == [5, 6, 7]
    assert spec.stop_time == 600.0 and spec.noise is not None and spec.noise.snr_db == 10.0
    # a larger job's first seeds are the same runs (same ids): a folder resumes with more runs
    assert [r.id for r in case_spec("2", CompareConfig(runs=2)).runs()] == \
        [r.id for r in case_spec("2", CompareConfig(runs=75)).runs()][:2]


def test_cli_compare_prints_the_table_and_refuses_other_settings(tmp_path, capsys):
    from workflows.cli import main as cli

    out = tmp_path / "c"
    args = ["compare", "--case", "1", "--runs", "1", "--method", "rdf", "--method", "ml",
            "--observer-duration", "120", "--workers", "0", "--no-progress", "--out", str(out)]
    assert cli(args) == 0
    text = capsys.readouterr().out
    assert "| 1 (0.34 / 0.187) | recursive dynamics (n=1) |" in text and "0.1892 (0.03)" in text
    assert (out / "report.md").exists() and (out / "compare.json").exists()
    assert "adaptive observer" not in (out / "report.md").read_text().split("## Summary")[1]
    assert cli(args[:-2] + ["--snr", "20", "--out", str(out)]) == 2
    assert "other settings" in capsys.readouterr().err


def main(argv: list[str]) -> int:
    """Print a new MEASURED table: from DIR's runs of the CI seeds, or a fresh reduced run."""
    if argv:
        out = Path(argv[0])
        cases = {}
        from dataclasses import asdict

        for c in CI_CONFIG.cases:
            docs, fails = case_documents(out / "cases" / c, case_spec(c, CI_CONFIG))
            if len(docs) != CI_RUNS:
                raise SystemExit(f"{out}: case {c} holds {len(docs)} of the {CI_RUNS} CI runs")
            cases[c] = asdict(aggregate_case(c, docs, CI_CONFIG.methods, CI_RUNS, fails))
    else:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            cases = run_compare(CI_CONFIG, tmp, compute=ComputeOptions(workers=2),
                                figures=False).cases
    print(_measured_table(_measured_from(cases)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
