"""The generalisation study of section VI-C and the ML rows of Tables II/III.

``run_study(out)`` (the CLI: ``python -m harness ml-study --out DIR``):

1. generates DS1, DS2, TS and the case-depth training set (:data:`PAPER_DATASETS`) through
   campaigns (resuming what is there) and their feature tables;
2. trains NN1 on DS1, NN2 on DS2 and NN-case on the case-depth set, each with its
   architecture chosen by k-fold CV (:mod:`estimators.ml.training`);
3. scores NN1 and NN2 on TS: R^2 and MAE per target, over all of TS and split by whether the
   bit depth lies inside DS1's range (2500-2770 m); scatter plots (Figures 2 and 3);
4. runs the 75 noisy runs of cases 1, 2 and 1-text at 2500 m (one simulation per case, noise
   seeds 0..74 on tau_m and omega_td; only the noise differs between the runs of a case) and
   applies NN-case (and NN2) to each: mean and standard deviation of the estimates;
5. writes ``DIR/report.md``, ``DIR/metrics.json``, ``DIR/models/{nn1,nn2,nn_case}.{npz,json}``
   and the figures; with ``ship=True`` also copies NN2 to ``estimators/ml/models/reference_well``
   and NN-case to ``estimators/ml/models/case_depth_2500m``.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import cases as _cases
from harness.campaign import CampaignSpec, run_campaign
from harness.campaign_folder import CampaignFolder
from harness.cluster import ComputeOptions
from harness.plots import save_figure
from harness.record import to_json

from estimators.base import EstimationError
from .ml_datasets import OMEGA_C, PAPER_DATASETS, Dataset, DatasetSpec, generate
from estimators.ml.estimator import estimate
from estimators.ml.model_io import MODELS_DIR, load_model, save_model
from estimators.ml.network import PEAKS_ONLY_INPUTS, Metrics, TrainConfig, TrainedNetwork, fit, metrics
from estimators.ml.training import DEFAULT_CANDIDATES, train_model

#: Test cases of Tables II/III: name -> (mu_s, mu_k) (workflows.cases, docs/design.md section 6).
CASES: dict[str, tuple[float, float]] = {n: (c.mu_s, c.mu_k) for n, c in _cases.CASES.items()}
CASE_DEPTH = _cases.CASE_DEPTH
N_CASE_RUNS = _cases.N_RUNS
#: The paper's ML rows (mean (std)) for the report.
PAPER_ML = {n: (t["ml"]["mu_s"], t["ml"]["mu_k"]) for n, t in _cases.PAPER.items()}
DS1_DEPTH = PAPER_DATASETS["ds1"].depth


@dataclass
class StudyConfig:
    """Settings of :func:`run_study`.

    Attributes
    ----------
    out : Path
        Output folder.
    compute : ComputeOptions
        Where the campaigns run (default two local dask workers; ``workers=0``: serial) and
        whether they show progress.
    scale : float
        Fraction of the paper's dataset sizes (1.0 = DS1/DS2 1000 points, TS 125); a smaller
        value gives a quick, less accurate study (into another folder).
    config : TrainConfig
        Optimiser settings.
    k : int
        Folds of the cross-validation.
    retrain : bool
        Train again even when ``out/models`` holds models of the same feature tables.
    ship : bool
        Copy NN2 and NN-case into ``estimators/ml/models``.
    n_case_runs : int
        Noisy runs per test case (75 in the paper).
    """

    out: Path
    compute: ComputeOptions = ComputeOptions(workers=2)
    scale: float = 1.0
    config: TrainConfig = field(default_factory=TrainConfig)
    k: int = 5
    retrain: bool = False
    ship: bool = False
    n_case_runs: int = N_CASE_RUNS


def _say(msg: str) -> None:
    print(msg, flush=True)


def dataset_specs(scale: float) -> dict[str, DatasetSpec]:
    """The study's datasets, their sizes scaled by ``scale`` (at least 20 points each)."""
    if scale == 1.0:
        return dict(PAPER_DATASETS)
    return {k: replace(s, n=max(20, int(round(s.n * scale))), name=f"{s.name}-x{scale:g}")
            for k, s in PAPER_DATASETS.items()}


def train_or_load(name: str, ds: Dataset, cfg: StudyConfig) -> TrainedNetwork:
    """Train a network on ``ds`` (CV included) unless ``out/models/name`` is one of this table."""
    stem = cfg.out / "models" / name
    table_sha = ds.table.digest()
    if not cfg.retrain and stem.with_suffix(".json").exists():
        model = load_model(stem)
        if model.info.get("dataset", {}).get("table_sha256") == table_sha:
            _say(f"{name}: reusing {stem} (same feature table)")
            return model
    _say(f"{name}: {len(DEFAULT_CANDIDATES)} candidates x {cfg.k} folds on {len(ds.table)} rows")
    prov = {**ds.provenance, "spec": ds.spec.to_dict(), "counts": asdict(ds.counts),
            "table_sha256": table_sha}
    model = train_model(ds.table.X, ds.table.y, config=cfg.config, k=cfg.k,
                        groups=ds.table.run_ids, provenance=prov,
                        progress=(lambda m: _say(f"  {name} {m}")) if cfg.compute.progress else None)
    model.info["name"] = name
    save_model(model, stem)
    _say(f"{name}: chosen {model.architecture.label()} (CV {model.info['cv_time_s']:.0f} s)")
    return model


def case_campaign(name: str, mu_s: float, mu_k: float, n_runs: int) -> CampaignSpec:
    """75 noisy runs of one test case at the case depth (noise seeds 0..n_runs-1)."""
    return CampaignSpec.from_dict({
        "name": f"case-{name}",
        "description": f"Table II/III case {name}: mu_s {mu_s}, mu_k {mu_k} at {CASE_DEPTH} m, "
                       f"{n_runs} noise seeds at 10 dB (tau_m, omega_td)",
        "fixed": {"mu_s": mu_s, "mu_k": mu_k, "omega_c": OMEGA_C, "bitDepth": CASE_DEPTH},
        "seeds": n_runs,
        "noise": {"snr_db": _cases.SNR_DB, "channels": ["tau_m", "omega_td"]},
        "stop_time": _cases.SHORT_DURATION, "sample_rate": _cases.SAMPLE_RATE,
        "tau_surface": False,
    })


@dataclass
class CaseResult:
    """Estimates of one network over the noisy runs of one case."""

    case: str
    network: str
    true: tuple[float, float]
    n: int
    n_failed: int
    mean: tuple[float, float]
    std: tuple[float, float]
    infer_time: float

    def to_dict(self) -> dict[str, Any]:
        return self.__dict__.copy()


def evaluate_case(records: list[Any], model: TrainedNetwork, case: str, network: str) -> CaseResult:
    """Mean and (sample) standard deviation of the estimates over a case's records."""
    est, failed = [], 0
    t0 = time.perf_counter()
    for rec in records:
        try:
            e = estimate(rec, model)
            est.append((e.mu_s, e.mu_k))
        except EstimationError:
            failed += 1
    dt = (time.perf_counter() - t0) / max(1, len(records))
    a = np.array(est, dtype=float).reshape(-1, 2)
    mean = a.mean(axis=0) if len(a) else np.full(2, np.nan)
    std = a.std(axis=0, ddof=1) if len(a) > 1 else np.full(2, np.nan)
    return CaseResult(case, network, CASES[case], len(a), failed, (float(mean[0]), float(mean[1])),
                      (float(std[0]), float(std[1])), dt)


def split_metrics(model: TrainedNetwork, ds: Dataset) -> dict[str, Metrics]:
    """Metrics on all rows, on rows with depth inside DS1's range, and outside it."""
    pred = model.predict(ds.table.X)
    d = ds.table.depth
    inside = (d >= DS1_DEPTH[0]) & (d <= DS1_DEPTH[1])
    return {"all": metrics(ds.table.y, pred), "inside_ds1_depth": metrics(ds.table.y[inside], pred[inside]),
            "outside_ds1_depth": metrics(ds.table.y[~inside], pred[~inside])}


def scatter_plot(model: TrainedNetwork, ds: Dataset, title: str, path: Path) -> Path:
    """Predicted versus true friction on TS (mu_s blue, mu_k red; hollow: depth outside DS1)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pred = model.predict(ds.table.X)
    d = ds.table.depth
    inside = (d >= DS1_DEPTH[0]) & (d <= DS1_DEPTH[1])
    m = split_metrics(model, ds)["all"]
    fig, ax = plt.subplots(figsize=(5.6, 5.2), dpi=120)
    for j, (label, color) in enumerate((("$\\mu_s$", "tab:blue"), ("$\\mu_k$", "tab:red"))):
        ax.scatter(ds.table.y[inside, j], pred[inside, j], s=22, color=color,
                   label=f"{label}, depth in DS1 range")
        ax.scatter(ds.table.y[~inside, j], pred[~inside, j], s=22, facecolors="none",
                   edgecolors=color, label=f"{label}, depth outside DS1 range")
    lo = 0.0
    hi = max(0.9, float(np.nanmax(pred)) * 1.05, float(ds.table.y.max()) * 1.05)
    ax.plot([lo, hi], [lo, hi], "k--", lw=1)
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel("true friction factor [-]")
    ax.set_ylabel("predicted friction factor [-]")
    ax.set_title(f"{title}\nR$^2$ on TS: $\\mu_s$ {m.r2[0]:.2f}, $\\mu_k$ {m.r2[1]:.2f}; "
                 f"MAE {m.mae[0]:.3f}, {m.mae[1]:.3f}", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    return save_figure(fig, path, dpi="figure")


def _fmt_metrics(name: str, split: dict[str, Metrics]) -> list[str]:
    rows = []
    for part, m in split.items():
        rows.append(f"| {name} | {part} | {m.n} | {m.r2[0]:.3f} | {m.mae[0]:.4f} | {m.r2[1]:.3f} | "
                    f"{m.mae[1]:.4f} |")
    return rows


def run_study(cfg: StudyConfig, say: Callable[[str], None] = _say) -> dict[str, Any]:
    """Run the whole study (see the module docstring); returns the metrics document."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    specs = dataset_specs(cfg.scale)
    t_all = time.perf_counter()
    data: dict[str, Dataset] = {}
    gen_time: dict[str, float] = {}
    for key in ("ds1", "ds2", "ts", "case_depth"):
        t0 = time.perf_counter()
        say(f"dataset {specs[key].name}: {specs[key].n} points")
        data[key] = generate(specs[key], out / key, compute=cfg.compute)
        gen_time[key] = time.perf_counter() - t0
        say(f"  {asdict(data[key].counts)}")

    models = {"nn1": train_or_load("nn1", data["ds1"], cfg),
              "nn2": train_or_load("nn2", data["ds2"], cfg),
              "nn_case": train_or_load("nn_case", data["case_depth"], cfg)}

    # ablation: the chosen architectures without the mean torque (the literal features)
    for n, key in (("nn1", "ds1"), ("nn2", "ds2"), ("nn_case", "case_depth")):
        t = data[key].table
        abl = fit(t.X, t.y, models[n].architecture, cfg.config, PEAKS_ONLY_INPUTS)
        abl.info = {"feature_range": models[n].info["feature_range"], "dataset": {}}
        models[f"{n}_peaks_only"] = abl
    ts_metrics = {n: split_metrics(models[n], data["ts"])
                  for n in ("nn1", "nn2", "nn1_peaks_only", "nn2_peaks_only")}
    fig2 = scatter_plot(models["nn1"], data["ts"], "NN1 (trained on DS1, 2500-2770 m) on TS",
                        out / "fig2_nn1_ts_scatter.png")
    fig3 = scatter_plot(models["nn2"], data["ts"], "NN2 (trained on DS2, 1700-2870 m) on TS",
                        out / "fig3_nn2_ts_scatter.png")

    cases: list[CaseResult] = []
    for cname, (mu_s, mu_k) in CASES.items():
        spec = case_campaign(cname, mu_s, mu_k, cfg.n_case_runs)
        cdir = out / "cases" / f"case-{cname}"
        run_campaign(spec, cdir, workers=0, serial=True, progress=False)
        recs = [r for r, _ in CampaignFolder(cdir).records()]
        for net in ("nn_case", "nn2", "nn_case_peaks_only"):
            cases.append(evaluate_case(recs, models[net], cname, net))

    doc: dict[str, Any] = {
        "datasets": {k: {"spec": d.spec.to_dict(), "counts": asdict(d.counts),
                         "fmu_guid": d.provenance.get("fmu_guid"),
                         "timing": d.timing, "wall_s_this_call": gen_time[k]}
                     for k, d in data.items()},
        "models": {n: {"architecture": m.architecture.to_dict(), "inputs": list(m.inputs),
                       "cv": m.info.get("cv"), "cv_time_s": m.info.get("cv_time_s"),
                       "train_time_s": m.train_time}
                   for n, m in models.items()},
        "ts_metrics": {n: {p: mm.to_dict() for p, mm in s.items()} for n, s in ts_metrics.items()},
        "cases": [c.to_dict() for c in cases],
        "figures": [fig2.name, fig3.name],
        "wall_s": time.perf_counter() - t_all,
    }
    (out / "metrics.json").write_text(to_json(doc, indent=2, allow_nan=True) + "\n")
    (out / "report.md").write_text(render_report(doc, data, models, ts_metrics, cases))
    if cfg.ship:
        ship(out / "models" / "nn2", "reference_well")
        ship(out / "models" / "nn_case", "case_depth_2500m")
        say(f"shipped nn2 -> {MODELS_DIR / 'reference_well'}, nn_case -> "
            f"{MODELS_DIR / 'case_depth_2500m'}")
    say(f"wrote {out / 'report.md'}, {out / 'metrics.json'}, {fig2.name}, {fig3.name}")
    return doc


def ship(stem: Path, name: str, dest: Path = MODELS_DIR) -> None:
    """Copy a model's npz and json into ``dest/name.*`` (default ``estimators/ml/models``)."""
    dest.mkdir(parents=True, exist_ok=True)
    for ext in (".npz", ".json"):
        src = stem.with_suffix(ext)
        dst = (dest / name).with_suffix(ext)
        if ext == ".json":
            doc = json.loads(src.read_text())
            doc["weights_file"] = f"{name}.npz"
            doc["shipped_from"] = str(stem)
            dst.write_text(to_json(doc, indent=2, allow_nan=True) + "\n")
        else:
            shutil.copyfile(src, dst)


def render_report(doc: dict[str, Any], data: dict[str, Dataset], models: dict[str, TrainedNetwork],
                  ts_metrics: dict[str, dict[str, Metrics]], cases: list[CaseResult]) -> str:
    """The study as Markdown."""
    L = ["# ML estimator: generalisation study (paper section VI-C) and Tables II/III", ""]
    L += ["## Datasets", "",
          "| dataset | points | mu_s | f_rat | depth [m] | failed | never slip (excluded) | "
          "no features (excluded) | kept | steady (kept, flagged) | simulation wall [s] |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, d in data.items():
        s, c = d.spec, d.counts
        L.append(f"| {s.name} | {s.n} | {s.mu_s[0]}-{s.mu_s[1]} | {s.f_rat[0]}-{s.f_rat[1]} | "
                 f"{s.depth[0]:g}-{s.depth[1]:g} | {c.n_failed} | {c.n_never_slip} | "
                 f"{c.n_no_features} | {c.n_kept} | {c.n_steady} | "
                 f"{d.timing.get('simulation_wall_s', float('nan')):.0f} |")
    L += ["", "Steady: the bit does not stick (omega_bit > omega_c) in the last 60 s of the record. "
          "Never slip: max omega_bit < omega_c over the record. Noise 10 dB SNR on tau_m and "
          "omega_td, own seed per point, added before the features are computed. Simulation "
          "wall: the campaign's time on its workers (dask start-up included), summed over the "
          "calls that simulated runs.", ""]
    for n, m in models.items():
        if "cv" not in m.info:
            continue
        cv = m.info["cv"]
        L += [f"## {n}: cross-validation ({cv['k']}-fold, {m.info['train_rows']} rows)",
              "", _cv_markdown(cv), "", f"Chosen: {m.architecture.label()}; final fit "
              f"{m.train_time:.1f} s; CV {m.info['cv_time_s']:.0f} s.", ""]
    L += ["## NN1 / NN2 on TS", "",
          "| network | TS part | n | R2 mu_s | MAE mu_s | R2 mu_k | MAE mu_k |",
          "|---|---|---|---|---|---|---|"]
    for n, s in ts_metrics.items():
        L += _fmt_metrics(n.upper(), s)
    L += ["", f"inside_ds1_depth: TS points with depth in {DS1_DEPTH[0]:g}-{DS1_DEPTH[1]:g} m. "
          "*_peaks_only: the same architecture trained without the mean torque (ablation).", "",
          "![NN1 on TS](fig2_nn1_ts_scatter.png) ![NN2 on TS](fig3_nn2_ts_scatter.png)", ""]
    L += ["## Tables II/III: 75 noisy runs per case (2500 m, 10 dB, noise seeds 0..74)", "",
          "| case (mu_s / mu_k) | network | runs | mu_s mean (std) | mu_k mean (std) | paper ML |",
          "|---|---|---|---|---|---|"]
    for c in cases:
        paper = PAPER_ML.get(c.case)
        ptxt = f"{paper[0][0]} ({paper[0][1]}) / {paper[1][0]} ({paper[1][1]})" if paper else "-"
        L.append(f"| {c.case} ({c.true[0]} / {c.true[1]}) | {c.network} | {c.n} | "
                 f"{c.mean[0]:.3f} ({c.std[0]:.3f}) | {c.mean[1]:.3f} ({c.std[1]:.3f}) | {ptxt} |")
    L += ["", "The plant is deterministic: the runs of a case differ only by their noise.", ""]
    return "\n".join(L) + "\n"


def _cv_markdown(cv: dict[str, Any]) -> str:
    lines = ["| architecture | val. loss (std) | R2 mu_s | R2 mu_k | MAE mu_s | MAE mu_k | fit [s] |",
             "|---|---|---|---|---|---|---|"]
    for r in cv["table"]:
        mark = " **(chosen)**" if r["architecture"] == cv["chosen"] else ""
        lines.append(f"| {r['label']}{mark} | {r['loss']:.4f} ({r['loss_std']:.4f}) | "
                     f"{r['r2_mu_s']:.3f} | {r['r2_mu_k']:.3f} | {r['mae_mu_s']:.4f} | "
                     f"{r['mae_mu_k']:.4f} | {r['fit_time']:.1f} |")
    return "\n".join(lines)
