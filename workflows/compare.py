"""The main job: Tables II and III of the paper, the three estimators on the same noisy runs.

``run_compare(config, out)`` (the CLI: ``python -m harness compare --case 1 --case 2 --runs N
--out DIR``). What one run is, for a case and a noise seed s (docs/design.md sections 3-6;
definitions in :mod:`workflows.cases`):

1. The plant is simulated from rest for ``observer_duration`` (600 s) at 100 Hz, noise-free
   (once per case and worker process: the plant is deterministic and the noise does not feed
   back into it).
2. Long record: that record with white noise at ``snr_db`` (10 dB) and seed s on tau_m,
   omega_td and tau_surface, the noise power set from the whole record. The adaptive observer
   estimates from it (tau_m and omega_td).
3. Short record: the first ``short_duration`` (120 s) of the noise-free record (bit for bit the
   record of a 120 s simulation from rest), with noise at the same SNR and the same seed s,
   the noise power set from those 120 s. The noise is the same standard-normal draw as the
   first 120 s of the long record's (same seed and channel), scaled by the short record's own
   power. The RDF (tau_surface and omega_td) and the ML estimator (tau_m, the network for the
   case depth) estimate from it.

So each method sees the data of its own 75-run study (benchmarks/observer_accuracy.py,
benchmarks/rdf_speed.py --accuracy, the ML study's case runs) and the three see the same noise.

The runs are campaigns (:mod:`harness.campaign`), one per case in ``DIR/cases/<case>/``, run on
one dask cluster: the estimates are made on the workers (a :class:`EstimateRun` processor) and
each finished run is written at once as ``runs/<id>.json``; a re-run resumes; a run whose
simulation fails goes to ``failed/<id>.json``; an estimator that fails on a run
(``EstimationError``, an FMU error) is recorded in that run's document and the other
estimators' results stand. ``DIR/compare.json`` aggregates them (:func:`aggregate`);
``DIR/report.md`` and the figures are written by :mod:`workflows.report`.
"""

from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import asdict, dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from harness.campaign import CampaignSpec, RunSpec, run_campaign
from harness.campaign_folder import CampaignFolder, folder_lock
from harness.cluster import ComputeOptions
from harness.noise import NoiseSpec, empirical_snr_db
from harness.record import PROJECT_VERSION, GroundTruth, Record, atomic_write_bytes, to_json

from estimators.base import EstimateDocument
from estimators.methods import method

from .cases import (ALL_METHODS, CASES, METHODS, N_RUNS, OBSERVER_DURATION, OMEGA_C,
                    PARAMETERS, SAMPLE_RATE, SHORT_DURATION, SNR_DB, case as get_case, paper)
from .method_runs import ShippedSetup, estimate_one

FORMAT = "drillstring-compare/1"


def default_ml_model() -> str:
    """The shipped network for the case depth (estimators/ml/models/case_depth_2500m)."""
    from estimators.ml.estimator import CASE_DEPTH_MODEL

    return str(CASE_DEPTH_MODEL)


@dataclass(frozen=True)
class CompareConfig:
    """What the comparison runs.

    Attributes
    ----------
    cases : tuple of str
        Case names (:data:`workflows.cases.CASES`: "1", "2", "1-text").
    runs : int
        Noisy runs per case (noise seeds ``first_seed .. first_seed + runs - 1``).
    first_seed : int
        The first noise seed.
    snr_db : float
        SNR of the noise on every measured channel [dB].
    observer_duration : float
        Length of the simulated record, the observer's record [s].
    short_duration : float
        Length of the RDF's and the ML estimator's record, the first part of it [s].
    sample_rate : float
        [Hz].
    methods : tuple of str
        Estimators to run (default the paper's three; any of
        :data:`workflows.cases.ALL_METHODS`: "hybrid" gets the long record, "baseline" the
        short one, like the RDF whose mu_k it is compared with).
    ml_model : str or None
        The ML estimator's network (None: :func:`default_ml_model`).
    """

    cases: tuple[str, ...] = tuple(CASES)
    runs: int = N_RUNS
    first_seed: int = 0
    snr_db: float = SNR_DB
    observer_duration: float = OBSERVER_DURATION
    short_duration: float = SHORT_DURATION
    sample_rate: float = SAMPLE_RATE
    methods: tuple[str, ...] = METHODS
    ml_model: str | None = None

    def __post_init__(self) -> None:
        for c in self.cases:
            get_case(c)
        if len(set(self.cases)) != len(self.cases) or not self.cases:
            raise ValueError(f"cases must be distinct and not empty, got {self.cases}")
        if self.runs < 1 or self.first_seed < 0:
            raise ValueError("need runs >= 1 and first_seed >= 0")
        bad = [m for m in self.methods if m not in ALL_METHODS]
        if bad or not self.methods:
            raise ValueError(f"methods must be among {ALL_METHODS}, got {self.methods}")
        if not 0.0 < self.short_duration <= self.observer_duration:
            raise ValueError("need 0 < short_duration <= observer_duration")

    @property
    def seeds(self) -> list[int]:
        return list(range(self.first_seed, self.first_seed + self.runs))

    def model(self) -> str:
        return self.ml_model if self.ml_model is not None else default_ml_model()

    def experiment(self) -> dict[str, Any]:
        """Everything that determines a run's result, except which cases and how many seeds
        (a folder can be resumed with more runs or cases, never with other settings)."""
        return {"snr_db": self.snr_db, "observer_duration": self.observer_duration,
                "short_duration": self.short_duration, "sample_rate": self.sample_rate,
                "methods": sorted(self.methods), "ml_model": Path(self.model()).name}

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["cases"], d["methods"], d["ml_model"] = list(self.cases), list(self.methods), self.model()
        return d


def case_spec(case_name: str, cfg: CompareConfig) -> CampaignSpec:
    """The campaign of one case: its start values, the seeds, the noise, the long record."""
    c = get_case(case_name)
    return CampaignSpec(
        name=f"compare-{c.name}",
        description=(f"Tables II/III case {c.label()}: {cfg.observer_duration:g} s from rest "
                     f"(observer), its first {cfg.short_duration:g} s (RDF, ML), "
                     f"{cfg.snr_db:g} dB on every channel"),
        fixed=dict(c.start_values), seeds=cfg.seeds, noise=NoiseSpec(snr_db=cfg.snr_db),
        stop_time=cfg.observer_duration, sample_rate=cfg.sample_rate, tau_surface=True,
    )


# ---- worker side -------------------------------------------------------------------------
def _noise_doc(clean: Record, noisy: Record) -> dict[str, Any]:
    assert noisy.noise is not None
    return {"sigma": noisy.noise["sigma"],
            "empirical_snr_db": {c: empirical_snr_db(clean.channel(c), noisy.channel(c))
                                 for c in noisy.noise["sigma"]}}


@dataclass(frozen=True)
class EstimateRun:
    """The worker-side work of one comparison run (a :class:`harness.campaign.RunProcessor`):
    the long and the short noisy records of the module docstring, each method on the record
    its descriptor asks for (:attr:`estimators.methods.Method.record`).

    It carries the files the estimators load (FrictionObserver.fmu, the ML network's .npz and
    .json: :class:`workflows.method_runs.ShippedSetup`), so workers on other machines need
    none of the client's paths.
    """

    case: str
    short_duration: float
    setups: tuple[ShippedSetup, ...]

    @classmethod
    def make(cls, case: str, short_duration: float, methods: Sequence[str],
             ml_model: str | os.PathLike | None = None,
             fmus: dict[str, str | os.PathLike] | None = None) -> "EstimateRun":
        """The processor of ``case``: each method's config with the network at ``ml_model`` (a
        stem; for the methods that take one) and the FMUs of ``fmus`` (FMU name -> path;
        default the built ones)."""
        return cls(case, short_duration, tuple(
            ShippedSetup.make(m, method(m).setup(network=ml_model, fmus=fmus)) for m in methods))

    @property
    def methods(self) -> tuple[str, ...]:
        return tuple(s.method for s in self.setups)

    def records(self, run: RunSpec, record: Record) -> tuple[Record, Record, Record]:
        """(long noisy, short noise-free, short noisy) records of ``run`` from its noise-free
        record."""
        if run.noise is None or run.seed is None:
            raise ValueError("a comparison run needs noise and a seed")
        short = record.head(self.short_duration)
        return run.noise.apply(record, run.seed), short, run.noise.apply(short, run.seed)

    def __call__(self, run: RunSpec, record: Record, truth: GroundTruth) -> dict[str, Any]:
        long_rec, short_clean, short_rec = self.records(run, record)
        inputs = {"long": long_rec, "short": short_rec}
        wants = {s.method: method(s.method).record for s in self.setups}
        return {
            "case": self.case, "seed": run.seed, "run_id": run.id,
            "true": {k: record.true_friction[k] for k in ("mu_s", "mu_k", "omega_c")}
            if record.true_friction else None,
            "records": {"long": {"duration": long_rec.duration,
                                 **_noise_doc(record, long_rec)},
                        "short": {"duration": short_rec.duration,
                                  **_noise_doc(short_clean, short_rec)}},
            "input": wants,
            "estimates": {s.method: s.document(inputs[wants[s.method]]).to_dict()
                          for s in self.setups},
            "fmu_guid": record.fmu_guid, "worker_pid": os.getpid(),
        }


# ---- aggregation -------------------------------------------------------------------------
@dataclass
class ParamStats:
    """One cell of Table II/III: the estimates of one parameter by one method on one case."""

    n: int
    true: float
    mean: float | None
    std: float | None
    bias: float | None
    rmse: float | None
    min: float | None
    max: float | None
    paper_mean: float | None = None
    paper_std: float | None = None
    paper_bias: float | None = None
    better_bias: bool | None = None
    better_std: bool | None = None
    coverage: float | None = None
    mean_width: float | None = None
    mean_interval: tuple[float, float] | None = None
    n_unidentified: int = 0
    reasons: list[str] = field(default_factory=list)

    @classmethod
    def of(cls, values: Sequence[float], true: float,
           paper_cell: tuple[float, float] | None,
           intervals: Sequence[Sequence[float]] = (),
           reasons: Sequence[str] = ()) -> "ParamStats":
        """The cell's statistics; ``intervals`` (low, high) of the runs that returned the
        parameter give its coverage (share holding the truth) and mean width, ``reasons`` those
        of the runs that returned it as not identified."""
        x = np.asarray(values, dtype=float)
        n = int(x.size)
        st = cls(n=n, true=true, mean=None, std=None, bias=None, rmse=None, min=None, max=None,
                 n_unidentified=len(reasons), reasons=sorted(set(reasons))[:3])
        iv = np.asarray(intervals, dtype=float).reshape(-1, 2)
        if iv.size:
            st.coverage = float(np.mean((iv[:, 0] <= true) & (true <= iv[:, 1])))
            st.mean_width = float(np.mean(iv[:, 1] - iv[:, 0]))
            st.mean_interval = (float(iv[:, 0].mean()), float(iv[:, 1].mean()))
        if n:
            st.mean = float(x.mean())
            st.std = float(x.std(ddof=1)) if n > 1 else None
            st.bias = st.mean - true
            st.rmse = float(np.sqrt(np.mean((x - true) ** 2)))
            st.min, st.max = float(x.min()), float(x.max())
        if paper_cell is not None:
            st.paper_mean, st.paper_std = paper_cell
            st.paper_bias = paper_cell[0] - true
            if st.bias is not None:
                st.better_bias = abs(st.bias) < abs(st.paper_bias)
            if st.std is not None:
                st.better_std = st.std < st.paper_std
        return st


@dataclass
class MethodStats:
    """One method on one case: its parameters' cells, failures, runtime per estimate."""

    method: str
    n_ok: int
    n_failed: int
    params: dict[str, ParamStats]
    runtime_mean: float | None
    runtime_median: float | None
    runtime_max: float | None
    errors: list[dict[str, Any]] = field(default_factory=list)
    omega_c_identified: int | None = None


@dataclass
class CaseStats:
    """One case: its truth, the runs found and the methods' statistics."""

    case: str
    true: dict[str, float]
    n_runs: int
    n_done: int
    n_failed_runs: int
    methods: dict[str, MethodStats]
    failed_runs: list[dict[str, Any]] = field(default_factory=list)
    snr_db_empirical: dict[str, dict[str, float]] = field(default_factory=dict)


def _runtimes(rt: Sequence[float]) -> dict[str, float | None]:
    x = np.asarray(rt, dtype=float)
    return {"runtime_mean": float(x.mean()) if x.size else None,
            "runtime_median": float(np.median(x)) if x.size else None,
            "runtime_max": float(x.max()) if x.size else None}


def _row_stats(case_name: str, row: str, source: str,
               ok: Sequence[EstimateDocument]) -> "MethodStats":
    """A method's candidate (:attr:`estimators.methods.Method.rows`: the hybrid's mu_s
    candidates) as a row of its own: its mu_s over the runs where the method ran."""
    c = get_case(case_name)
    cands = [x for e in ok for x in e.diagnostics.get("candidates", []) if x["source"] == source]
    vals = [x["value"] for x in cands if x["value"] is not None]
    ivs = [x["interval"] for x in cands if x["value"] is not None]
    why = [x["reason"] for x in cands if x["value"] is None]
    return MethodStats(method=row, n_ok=len(vals), n_failed=0,
                       params={"mu_s": ParamStats.of(vals, c.true["mu_s"], None, ivs, why)},
                       **_runtimes([x["runtime"] for x in cands]), errors=[])


def _param_cells(case_name: str, m: str, ok: Sequence[EstimateDocument]) -> dict[str, ParamStats]:
    """The cells of method ``m``'s tabulated parameters."""
    truth = {**get_case(case_name).true, "omega_c": OMEGA_C}
    params: dict[str, ParamStats] = {}
    for p in method(m).table:
        vals = [e.value(p) for e in ok if e.value(p) is not None]
        ivs = [e.intervals[p] for e in ok if e.value(p) is not None and p in e.intervals]
        why = [e.reasons[p] for e in ok if e.value(p) is None and p in e.reasons]
        if vals or why or paper(case_name, m, p) is not None:
            params[p] = ParamStats.of(vals, truth[p], paper(case_name, m, p), ivs, why)
    return params


def aggregate_case(case_name: str, docs: Iterable[dict[str, Any]], methods: Sequence[str],
                   n_runs: int, failed_runs: Sequence[dict[str, Any]] = ()) -> CaseStats:
    """The statistics of one case from its run documents (those of :class:`EstimateRun`)."""
    c = get_case(case_name)
    docs = list(docs)
    out: dict[str, MethodStats] = {}
    for m in methods:
        ests = [(d, EstimateDocument.from_dict(d["estimates"][m]))
                for d in docs if m in d["estimates"]]
        ok = [e for _, e in ests if e.ok]
        errors = [{"seed": d["seed"], "error_type": e.error_type, "error": e.error}
                  for d, e in ests if not e.ok]
        out[m] = MethodStats(
            method=m, n_ok=len(ok), n_failed=len(errors), params=_param_cells(case_name, m, ok),
            **_runtimes([e.runtime for e in ok]), errors=errors,
            omega_c_identified=sum(1 for e in ok if e.omega_c is not None)
            if "omega_c" in method(m).table else None,
        )
        for row, source in method(m).rows.items():
            out[row] = _row_stats(case_name, row, source, ok)
    snr: dict[str, dict[str, float]] = {}
    for which in ("long", "short"):
        vals: dict[str, list[float]] = {}
        for d in docs:
            for ch, v in d["records"][which]["empirical_snr_db"].items():
                vals.setdefault(ch, []).append(v)
        snr[which] = {ch: float(np.mean(v)) for ch, v in vals.items()}
    return CaseStats(case=case_name, true=c.true, n_runs=n_runs, n_done=len(docs),
                     n_failed_runs=len(failed_runs), methods=out,
                     failed_runs=list(failed_runs), snr_db_empirical=snr)


def case_documents(case_dir: Path, spec: CampaignSpec) -> tuple[list[dict[str, Any]],
                                                                 list[dict[str, Any]]]:
    """(run documents, failure documents) of this spec's runs in a case folder."""
    folder = CampaignFolder(case_dir)
    ids = [r.id for r in spec.runs()]
    docs = list(folder.documents(ids))
    fails = [{"id": rid, "seed": f.get("seed"), "error": f.get("error")}
             for rid, f in folder.failures(ids).items()]
    return docs, fails


# ---- the job -----------------------------------------------------------------------------
class ExperimentMismatch(RuntimeError):
    """The output folder holds a comparison made with other settings."""


@dataclass
class CompareResult:
    """What :func:`run_compare` returns: the aggregated document and where it went."""

    doc: dict[str, Any]
    out: Path
    report: Path | None
    figures: list[Path]

    @property
    def cases(self) -> dict[str, Any]:
        return self.doc["cases"]


def _check_experiment(out: Path, cfg: CompareConfig, force: bool) -> None:
    path = out / "experiment.json"
    new = cfg.experiment()
    if path.exists() and not force:
        old = json.loads(path.read_text())
        if old != json.loads(to_json(new)):
            raise ExperimentMismatch(
                f"{out} holds a comparison with other settings ({old}); use another --out "
                f"folder, or --force to continue there")
    out.mkdir(parents=True, exist_ok=True)
    text = to_json(new, indent=2, sort_keys=True) + "\n"
    atomic_write_bytes(path, lambda f: f.write(text.encode()))


def _load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def run_compare(
    cfg: CompareConfig,
    out_dir: str | os.PathLike,
    *,
    compute: ComputeOptions = ComputeOptions(),
    figures: bool = True,
    command: str | None = None,
    say: Callable[[str], None] | None = None,
) -> CompareResult:
    """Run (or resume) the comparison into ``out_dir``; aggregate; write the report.

    Parameters
    ----------
    cfg : CompareConfig
        Cases, runs, noise, record lengths, methods.
    out_dir : path
        ``DIR/cases/<case>/`` (one campaign folder per case), ``DIR/experiment.json``,
        ``DIR/compare.json``, ``DIR/report.md``, ``DIR/figures/*.png``.
    compute : ComputeOptions
        Workers (0: serial) or a scheduler, progress bars (one per case), ``retry_failed``
        (re-run recorded failures), ``force`` (continue in a folder made with other settings).
    figures : bool
        Write the report's figures (and the report).
    command : str, optional
        The command line, recorded in compare.json and the report.
    """
    out = Path(out_dir)
    with folder_lock(out):
        return _run_compare_in(out, cfg, compute=compute, figures=figures, command=command,
                               say=say)


def _run_cases(out: Path, cfg: CompareConfig, specs: dict[str, CampaignSpec],
               compute: ComputeOptions, say: Callable[[str], None]) -> dict[str, Any]:
    """Each case's campaign with the estimates on the workers; the campaign summaries."""
    summaries = {}
    model = cfg.model()
    # runs are matched by id (content); this folder's settings were checked before
    per_case = replace(compute, force=True, batch_size=1)
    with compute.client() as client:
        for c, spec in specs.items():
            proc = EstimateRun.make(c, cfg.short_duration, cfg.methods, model)
            summaries[c] = s = run_campaign(spec, out / "cases" / c, client=client,
                                            compute=per_case, process=proc, seeds_per_batch=1)
            say(f"case {c}: {s.n_done} of {s.n_runs} runs done ({s.session_ok} now, "
                f"{s.skipped} already there), {s.n_failed} failed, {s.elapsed:.0f} s")
    return summaries


def _run_compare_in(out: Path, cfg: CompareConfig, *, compute: ComputeOptions, figures: bool,
                    command: str | None,
                    say: Callable[[str], None] | None) -> CompareResult:
    """:func:`run_compare` in a locked output folder."""
    _check_experiment(out, cfg, compute.force)
    say = say or (lambda s: None)
    t0 = time.perf_counter()
    load0 = _load()
    specs = {c: case_spec(c, cfg) for c in cfg.cases}
    summaries = _run_cases(out, cfg, specs, compute, say)
    run_wall = time.perf_counter() - t0

    cases: dict[str, Any] = {}
    run_docs: dict[str, list[dict[str, Any]]] = {}
    for c, spec in specs.items():
        run_docs[c], fails = case_documents(out / "cases" / c, spec)
        cases[c] = asdict(aggregate_case(c, run_docs[c], cfg.methods, len(spec.runs()), fails))
    n_workers = max((s.workers for s in summaries.values()), default=0)
    doc: dict[str, Any] = {
        "format": FORMAT,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "command": command,
        "config": cfg.to_dict(),
        "experiment": cfg.experiment(),
        "cases": cases,
        "campaigns": {c: {"elapsed_s": s.elapsed, "session_ok": s.session_ok,
                          "skipped": s.skipped, "fmu_guid": s.fmu_guid,
                          "lost_runs": s.lost_runs, "cluster_lost": s.cluster_lost}
                      for c, s in summaries.items()},
        "wall_s": run_wall,
        "workers": n_workers,
        "machine": {"cpus": os.cpu_count(), "load_avg_start": load0, "load_avg_end": _load(),
                    "platform": platform.platform()},
        "version": PROJECT_VERSION,
    }
    figs: list[Path] = []
    report_path = None
    if figures:
        from .report import write_report

        report_path, figs = write_report(doc, run_docs, out, say=say)
        doc["figures"] = [str(p.relative_to(out)) for p in figs]
    doc["total_wall_s"] = time.perf_counter() - t0
    text = to_json(doc, indent=1, allow_nan=True) + "\n"
    atomic_write_bytes(out / "compare.json", lambda f: f.write(text.encode()))
    return CompareResult(doc=doc, out=out, report=report_path, figures=figs)


def load_compare(path: str | os.PathLike) -> dict[str, Any]:
    """Read a compare.json (a folder or the file)."""
    p = Path(path)
    if p.is_dir():
        p = p / "compare.json"
    doc = json.loads(p.read_text())
    if doc.get("format") != FORMAT:
        raise ValueError(f"{p} is not a {FORMAT} document")
    return doc


def cell(doc: dict[str, Any], case_name: str, method: str, param: str) -> dict[str, Any] | None:
    """A cell of compare.json: ``doc["cases"][case]["methods"][method]["params"][param]``."""
    try:
        return doc["cases"][case_name]["methods"][method]["params"][param]
    except KeyError:
        return None


__all__ = ["CaseStats", "CompareConfig", "CompareResult", "EstimateRun", "ExperimentMismatch",
           "MethodStats", "ParamStats", "aggregate_case", "case_documents", "case_spec", "cell",
           "estimate_one", "load_compare", "run_compare"]
