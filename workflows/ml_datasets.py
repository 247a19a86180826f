"""FMU-generated datasets for the ML estimator (paper section VI-C; docs/design.md section 5).

A dataset is a noise-free :mod:`harness.campaign` (one FMU run per parameter point, stored in
``DIR/runs/``) plus a feature table ``DIR/features.npz`` and ``DIR/dataset.json``. Noise is
added when the features are computed, with its own seed per point (``noise_seed0 + index``):
a campaign's noise seeds are shared by all of its points, so one seed for a whole dataset
would give every record the same noise vector (scaled); per-point seeds give independent
noise, and the noise-free record stays available. The estimator sees the noisy ``tau_m``.

Run classes (from the ground truth, never seen by the estimator):

- **excluded**: the FMU rejected the run (recorded in ``DIR/failed/``), or the bit never leaves
  the stick phase (``max(omega_bit) < omega_c`` over the whole record), or the spectral features
  cannot be computed.
- **steady** (kept, flagged): the bit does not stick during the last ``steady_window`` seconds
  (``min(omega_bit) > omega_c`` there): steady rotation instead of stick-slip. Their spectra
  carry information too (docs/design.md section 5).
- **stick-slip**: the rest.

Datasets of the paper (:data:`PAPER_DATASETS`): DS1 (1000 points, mu_s in [0.2, 0.83],
f_rat = mu_k/mu_s in [0.2, 0.65], depth 2500-2770 m), DS2 (same, depth 1700-2870 m), TS
(125 points, mu_s in [0.21, 0.76], f_rat in [0.23, 0.6], depth 1760-2752 m); omega_c 14 rpm,
set-point 60 rpm (the FMU default), 120 s records from rest at 100 Hz, 10 dB SNR.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from harness.cluster import ComputeOptions
from harness.campaign import CampaignSpec, run_campaign
from harness.campaign_folder import CampaignFolder
from harness.noise import add_noise
from harness.record import GroundTruth, Record, load_run, to_json

from estimators.base import EstimationError
from estimators.ml.domain import TrainingDomain
from estimators.ml.features import FEATURE_NAMES, record_features

from .cases import OMEGA_C

DATASET_FORMAT = "ml-dataset/1"


@dataclass(frozen=True)
class DatasetSpec:
    """A dataset: the sampled ranges, the record, the noise and the run classification.

    Attributes
    ----------
    name : str
        Dataset (and campaign) name.
    n : int
        Number of parameter points.
    mu_s : (float, float)
        Range of the static friction factor [-].
    f_rat : (float, float)
        Range of mu_k / mu_s [-].
    depth : (float, float)
        Range of the bit depth (MD) [m]; low == high fixes it.
    seed : int
        Seed of the sampling (uniform, one generator per name: datasets with the same seed
        share their mu_s and f_rat samples).
    noise_seed0 : int
        Point i gets noise seed ``noise_seed0 + i``.
    noise_copies : int
        Noisy copies per point (independent seeds ``noise_seed0 + i + k*n``); 1 = the paper.
    snr_db : float
        SNR [dB] on tau_m and omega_td; ``inf`` for noise-free features.
    stop_time, sample_rate : float
        Record length [s] and sample rate [Hz].
    fixed : dict
        Further FMU start values (``omega_c`` is always set to 14 rpm unless given here).
    steady_window : float
        Length [s] of the end of the record where a bit that never sticks means steady rotation.
    """

    name: str
    n: int
    mu_s: tuple[float, float]
    f_rat: tuple[float, float]
    depth: tuple[float, float]
    seed: int = 1
    noise_seed0: int = 100_000
    noise_copies: int = 1
    snr_db: float = 10.0
    stop_time: float = 120.0
    sample_rate: float = 100.0
    fixed: dict[str, Any] = field(default_factory=dict)
    steady_window: float = 60.0
    description: str = ""

    def campaign(self) -> CampaignSpec:
        """The noise-free campaign that simulates this dataset's points."""
        ranges: dict[str, list[float]] = {"mu_s": list(self.mu_s), "f_rat": list(self.f_rat)}
        fixed: dict[str, Any] = {"omega_c": OMEGA_C, **self.fixed}
        if self.depth[0] == self.depth[1]:
            fixed["bitDepth"] = float(self.depth[0])
        else:
            ranges["bitDepth"] = list(self.depth)
        return CampaignSpec.from_dict({
            "name": self.name,
            "description": self.description or f"ML dataset {self.name} (noise added per point "
                                                "when the features are computed)",
            "fixed": fixed,
            "random": {"n": self.n, "seed": self.seed, "ranges": ranges},
            "seeds": [0],
            "stop_time": self.stop_time,
            "sample_rate": self.sample_rate,
            "tau_surface": False,
        })

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["snr_db"] = None if math.isinf(self.snr_db) else self.snr_db
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "DatasetSpec":
        d = dict(d)
        for k in ("mu_s", "f_rat", "depth"):
            d[k] = tuple(float(x) for x in d[k])
        d["snr_db"] = math.inf if d.get("snr_db") is None else float(d["snr_db"])
        return cls(**d)


PAPER_DATASETS: dict[str, DatasetSpec] = {
    "ds1": DatasetSpec("ds1", 1000, (0.2, 0.83), (0.2, 0.65), (2500.0, 2770.0), seed=1,
                       noise_seed0=100_000, description="DS1 of the paper: depth 2500-2770 m"),
    "ds2": DatasetSpec("ds2", 1000, (0.2, 0.83), (0.2, 0.65), (1700.0, 2870.0), seed=1,
                       noise_seed0=200_000, description="DS2 of the paper: depth 1700-2870 m"),
    "ts": DatasetSpec("ts", 125, (0.21, 0.76), (0.23, 0.6), (1760.0, 2752.0), seed=3,
                      noise_seed0=300_000, description="TS of the paper: depth 1760-2752 m"),
    # Tables II/III: a network for the considered well at the case depth (item 5 of the issue)
    "case_depth": DatasetSpec("case_depth", 1000, (0.2, 0.83), (0.2, 0.65), (2500.0, 2500.0),
                              seed=5, noise_seed0=400_000,
                              description="DS1 ranges of mu_s and f_rat at the case depth 2500 m"),
}

#: The hybrid estimator's network (mu_s with mu_k given; estimators/hybrid): Well B at the case
#: depth, f_rat up to 0.85 so that the paper's text case (0.29/0.42 = 0.69) lies inside, two
#: noise copies per point (the network learns mu_s from a 1-D family of spectra per mu_k).
HYBRID_DATASET = DatasetSpec(
    "hybrid_case_depth", 1500, (0.2, 0.83), (0.2, 0.85), (2500.0, 2500.0), seed=7,
    noise_seed0=700_000, noise_copies=2,
    description="mu_s 0.2-0.83, f_rat 0.2-0.85 at the case depth 2500 m, two noise copies")


@dataclass(frozen=True)
class RunClass:
    """Classification of one run from its ground truth.

    Attributes
    ----------
    excluded : bool
        The bit never leaves the stick phase (max omega_bit < omega_c).
    steady : bool
        The bit does not stick in the last ``steady_window`` seconds.
    max_omega_bit : float
        Largest bit speed of the record [rad/s].
    min_omega_bit_end : float
        Smallest bit speed in the last window [rad/s].
    tau_m_p2p_end : float
        Peak-to-peak noise-free motor torque in the last window [N*m].
    """

    excluded: bool
    steady: bool
    max_omega_bit: float
    min_omega_bit_end: float
    tau_m_p2p_end: float


def classify_run(record: Record, truth: GroundTruth, steady_window: float = 60.0) -> RunClass:
    """Stick phase never left (exclude) / steady rotation (flag) / stick-slip, from the truth."""
    omega_c = float(record.parameter("omega_c"))
    t = np.asarray(truth.time)
    end = t >= t[-1] - steady_window
    w = np.asarray(truth.omega_bit)
    tau = truth.clean.get("tau_m", record.tau_m)
    max_w = float(np.max(w))
    min_end = float(np.min(w[end]))
    return RunClass(excluded=max_w < omega_c, steady=bool(min_end > omega_c),
                    max_omega_bit=max_w, min_omega_bit_end=min_end,
                    tau_m_p2p_end=float(np.ptp(tau[end])))


@dataclass
class FeatureTable:
    """Features and targets of a dataset's kept runs.

    Attributes
    ----------
    X : ndarray, shape (n, 6)
        Features in :data:`FEATURE_NAMES` order (gains [N*m], frequencies [Hz], bit depth [m],
        mean drill-pipe inclination [rad]).
    y : ndarray, shape (n, 2)
        Targets (mu_s, mu_k) [-].
    steady : ndarray of bool
        Steady-rotation flag per row.
    run_ids : list of str
        Campaign run id per row.
    noise_seeds : ndarray of int
        Noise seed of each row (-1 for noise-free features).
    """

    X: np.ndarray
    y: np.ndarray
    steady: np.ndarray
    run_ids: list[str]
    noise_seeds: np.ndarray

    def __len__(self) -> int:
        return int(self.X.shape[0])

    @property
    def depth(self) -> np.ndarray:
        """Bit depth of each row [m]."""
        return self.X[:, FEATURE_NAMES.index("bit_depth")]

    def digest(self) -> str:
        """SHA-256 of the table's content (features, targets, flags, run ids, noise seeds)."""
        h = hashlib.sha256()
        for a in (self.X, self.y, self.steady, self.noise_seeds):
            h.update(np.ascontiguousarray(a).tobytes())
        h.update("\n".join(self.run_ids).encode())
        return h.hexdigest()

    def subset(self, mask: np.ndarray) -> "FeatureTable":
        idx = np.flatnonzero(mask)
        return FeatureTable(self.X[idx], self.y[idx], self.steady[idx],
                            [self.run_ids[i] for i in idx], self.noise_seeds[idx])

    def save(self, path: str | os.PathLike) -> None:
        np.savez(path, X=self.X, y=self.y, steady=self.steady,
                 run_ids=np.array(self.run_ids, dtype=str), noise_seeds=self.noise_seeds,
                 feature_names=np.array(FEATURE_NAMES, dtype=str))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "FeatureTable":
        with np.load(path, allow_pickle=False) as z:
            names = [str(s) for s in z["feature_names"]]
            if names != list(FEATURE_NAMES):
                raise ValueError(f"{path}: features {names} differ from {list(FEATURE_NAMES)}")
            return cls(z["X"], z["y"], z["steady"].astype(bool), [str(s) for s in z["run_ids"]],
                       z["noise_seeds"])


@dataclass
class DatasetCounts:
    """How many runs of a dataset were kept, flagged or excluded, and why."""

    n_points: int
    n_simulated: int
    n_failed: int
    n_never_slip: int
    n_no_features: int
    n_kept: int
    n_steady: int
    n_rows: int


@dataclass
class Dataset:
    """A generated dataset: its spec, folder, counts, feature table, provenance and timing."""

    spec: DatasetSpec
    path: Path
    table: FeatureTable
    counts: DatasetCounts
    provenance: dict[str, Any]
    timing: dict[str, Any] = field(default_factory=dict)
    excluded: list[dict[str, Any]] = field(default_factory=list)


def features_of_run(record: Record, truth: GroundTruth, spec: DatasetSpec, index: int,
                    copy: int = 0) -> tuple[np.ndarray, int]:
    """Features of one run after adding its noise (seed ``noise_seed0 + index + copy*n``)."""
    if math.isinf(spec.snr_db):
        return record_features(record).as_array(), -1
    seed = spec.noise_seed0 + index + copy * spec.n
    noisy = add_noise(record, spec.snr_db, seed, channels=["tau_m", "omega_td"])
    return record_features(noisy).as_array(), seed


def generate(spec: DatasetSpec, out_dir: str | os.PathLike, *,
             compute: ComputeOptions = ComputeOptions(workers=2)) -> Dataset:
    """Simulate the dataset's points (resuming) and build its feature table.

    Writes ``out_dir/`` (the campaign: spec.json, runs/, failed/, summary.json),
    ``out_dir/features.npz`` and ``out_dir/dataset.json`` (spec, counts, provenance).
    ``compute`` says where the campaign runs (``workers=0``: serially in this process).
    """
    out = Path(out_dir)
    camp = spec.campaign()
    t0 = time.perf_counter()
    summary = run_campaign(camp, out, compute=compute)
    sim_time = time.perf_counter() - t0
    ds = build_table(spec, out)
    # wall time of the simulations, summed over the sessions that simulated runs
    timing = {"simulation_wall_s": 0.0, "simulated_runs": 0}
    doc_path = out / "dataset.json"
    if doc_path.exists():
        timing.update(json.loads(doc_path.read_text()).get("timing", {}))
    session = summary.session_ok + summary.session_failed
    if session:
        timing = {"simulation_wall_s": timing["simulation_wall_s"] + sim_time,
                  "simulated_runs": timing["simulated_runs"] + session,
                  "workers": summary.workers}
    _write_json(doc_path, {"format": DATASET_FORMAT, "spec": spec.to_dict(),
                           "counts": asdict(ds.counts), "provenance": ds.provenance,
                           "timing": timing, "excluded_runs": ds.excluded,
                           "steady_runs": sorted(set(np.array(ds.table.run_ids)[ds.table.steady]
                                                     .tolist())),
                           "campaign_summary": summary.to_dict()})
    ds.timing = timing
    return ds


def build_table(spec: DatasetSpec, out_dir: str | os.PathLike) -> Dataset:
    """Classify the campaign's finished runs and compute their (noisy) features."""
    out = Path(out_dir)
    camp = spec.campaign()
    runs = camp.runs()
    index_of = {r.id: r.index for r in runs}
    folder = CampaignFolder(out)
    files = folder.record_files(index_of)
    failures = folder.failures(index_of)
    n_failed = len(failures)
    excluded: list[dict[str, Any]] = [
        {"id": rid, "reason": "rejected by the FMU: " + str(doc.get("error"))}
        for rid, doc in failures.items()]
    X, y, steady, ids, seeds = [], [], [], [], []
    never, nofeat, kept, n_steady = 0, 0, 0, 0
    guid, version = None, None
    parameter_sets = []
    for p in files:
        record, truth = load_run(p)
        guid = guid or record.fmu_guid
        version = version or record.version
        parameter_sets.append(record.parameters)
        assert truth is not None
        cls = classify_run(record, truth, spec.steady_window)
        if cls.excluded:
            never += 1
            excluded.append({"id": p.stem, "reason": "never leaves the stick phase "
                             f"(max omega_bit {cls.max_omega_bit:.3f} rad/s < omega_c)"})
            continue
        rows = []
        try:
            for k in range(spec.noise_copies):
                rows.append(features_of_run(record, truth, spec, index_of[p.stem], k))
        except EstimationError as exc:
            nofeat += 1
            excluded.append({"id": p.stem, "reason": f"no features: {exc}"})
            continue
        kept += 1
        n_steady += int(cls.steady)
        tf = record.true_friction or {}
        for x, s in rows:
            X.append(x)
            y.append([tf["mu_s"], tf["mu_k"]])
            steady.append(cls.steady)
            ids.append(p.stem)
            seeds.append(s)
    table = FeatureTable(np.array(X, dtype=float).reshape(-1, len(FEATURE_NAMES)),
                         np.array(y, dtype=float).reshape(-1, 2), np.array(steady, dtype=bool),
                         ids, np.array(seeds, dtype=np.int64))
    counts = DatasetCounts(n_points=len(runs), n_simulated=len(files), n_failed=n_failed,
                           n_never_slip=never, n_no_features=nofeat, n_kept=kept,
                           n_steady=n_steady, n_rows=len(table))
    table.save(out / "features.npz")
    prov = {"dataset": spec.name, "campaign_spec": camp.to_dict(), "fmu_guid": guid,
            "project_version": version, "folder": str(out), "features_file": "features.npz",
            "noise": "10 dB SNR (measured power) on tau_m and omega_td, seed noise_seed0 + index"
                     if not math.isinf(spec.snr_db) else "none"}
    if parameter_sets:  # the well the network learns: estimators.ml.domain checks records on it
        prov["domain"] = TrainingDomain.from_parameter_sets(parameter_sets).to_dict()
    return Dataset(spec, out, table, counts, prov, excluded=excluded)


def load_dataset(out_dir: str | os.PathLike) -> Dataset:
    """A dataset written by :func:`generate` (no simulation)."""
    out = Path(out_dir)
    doc = json.loads((out / "dataset.json").read_text())
    return Dataset(DatasetSpec.from_dict(doc["spec"]), out, FeatureTable.load(out / "features.npz"),
                   DatasetCounts(**doc["counts"]), doc["provenance"], doc.get("timing", {}),
                   doc.get("excluded_runs", []))


def _write_json(path: Path, obj: Any) -> None:
    path.write_text(to_json(obj, indent=2, allow_nan=False) + "\n")


def iter_case_records(out_dir: str | os.PathLike) -> Iterable[Record]:
    """The records of a campaign folder, in id order (no ground truth)."""
    for record, _ in CampaignFolder(out_dir).records():
        yield record
