"""Coverage of the estimators' 90% intervals over a prior, and the calibration behind them.

The prior (issue 13): Well B at 60 rpm, mu_s uniform in [0.25, 0.5], mu_k/mu_s in [0.5,
0.85], bit depth in [1800, 2900] m, omega_c 14 rpm, 10 dB white noise on every channel with
its own seed per draw. Each draw is simulated from rest for 600 s (the observer's record, for
the first ``observer_n`` draws) or 120 s; the RDF and the ML estimator (the shipped Well B
network) get its first 120 s, as in the main job.

Two independent sets are drawn (other sampling seeds, other noise seeds):

- ``calibration`` (the observer, 300 draws of 600 s) and ``calibration-ml`` (the network, 300
  draws of 120 s): the estimators run with unit intervals (estimate +- scale);
  :func:`fit_calibrations` turns their scores into the shipped calibration files
  (``estimators/calibration/observer.json``, ``<network>.intervals.json``);
- ``test``: every estimator runs as shipped; :func:`coverage_table` counts how many returned
  parameters' intervals hold the truth. The calibration never sees these draws.

The case-depth network (the main job's) has its own pair at a fixed 2500 m. Each set is a
campaign folder (resumable); the test folders are named after the calibration files' digest,
so that a new calibration measures into a new folder.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from harness.campaign import CampaignSpec, RandomSampling, RunSpec, run_campaign
from harness.campaign_folder import CampaignFolder
from harness.cluster import ComputeOptions
from harness.noise import NoiseSpec
from harness.record import GroundTruth, Record

from estimators.base import EstimateDocument
from estimators.methods import METHODS, method

from .cases import OBSERVER_DURATION, OMEGA_C, SAMPLE_RATE, SHORT_DURATION, SNR_DB
from .method_runs import ShippedSetup

#: The prior of the coverage study (f_rat = mu_k/mu_s).
PRIOR: dict[str, tuple[float, float]] = {"mu_s": (0.25, 0.5), "f_rat": (0.5, 0.85),
                                         "bitDepth": (1800.0, 2900.0)}


def _default_model(wells: bool) -> str:
    """The network of a set: on the Well B prior the Well B network (NN2, reference_well), on
    the prior of wells the every-well network (what ``estimate`` chooses for such records)."""
    from estimators.ml.estimator import EVERY_WELL_MODEL, REFERENCE_WELL_MODEL

    return str(EVERY_WELL_MODEL if wells else REFERENCE_WELL_MODEL)


def _case_depth_model() -> str:
    from estimators.ml.estimator import CASE_DEPTH_MODEL

    return str(CASE_DEPTH_MODEL)


@dataclass(frozen=True)
class CoverageSet:
    """One set of prior draws.

    Attributes
    ----------
    name : str
        Folder name.
    role : str
        ``"calibration"`` or ``"test"``.
    n : int
        Draws.
    sampling_seed, noise_seed0 : int
        Seed of the prior sampling; draw i gets noise seed ``noise_seed0 + i``.
    observer_n : int
        The first ``observer_n`` draws also go to the observer (600 s records).
    methods : tuple of str
        Estimators to run.
    depth : float or None
        A fixed bit depth [m] instead of the prior's range.
    ml_model : str or None
        The ML network (None: the shipped Well B network, or the every-well network for a set
        drawn from the prior of wells).
    """

    name: str
    role: str
    n: int
    sampling_seed: int
    noise_seed0: int
    observer_n: int
    methods: tuple[str, ...]
    depth: float | None = None
    ml_model: str | None = None
    wells: bool = False

    def model(self) -> str:
        return self.ml_model if self.ml_model is not None else _default_model(self.wells)

    def spec(self) -> CampaignSpec:
        if self.wells:
            return self._wells_spec()
        ranges = dict(PRIOR)
        fixed: dict[str, Any] = {"omega_c": OMEGA_C}
        if self.depth is not None:
            ranges.pop("bitDepth")
            fixed["bitDepth"] = self.depth
        long = self.observer_n > 0 and any(method(m).record == "long" for m in self.methods)
        return CampaignSpec(
            name=f"coverage-{self.name}",
            description=(f"interval {self.role} set: {self.n} draws of mu_s {PRIOR['mu_s']}, "
                         f"mu_k/mu_s {PRIOR['f_rat']}, depth "
                         f"{self.depth if self.depth is not None else PRIOR['bitDepth']} m, "
                         f"{SNR_DB:g} dB"),
            fixed=fixed, random=RandomSampling(self.n, ranges, seed=self.sampling_seed),
            seeds=[0], noise=NoiseSpec(snr_db=SNR_DB),
            stop_time=OBSERVER_DURATION if long else SHORT_DURATION, sample_rate=SAMPLE_RATE,
            tau_surface=True)


    def _wells_spec(self) -> CampaignSpec:
        """Draws of the prior of wells (:data:`WELLS_PRIOR`): each its own well, friction pair
        and set-point."""
        from harness.campaign_wells import CampaignWells

        long = self.observer_n > 0 and any(method(m).record == "long" for m in self.methods)
        prior = {"n": self.n, "seed": self.sampling_seed, **WELLS_PRIOR}
        return CampaignSpec(
            name=f"coverage-{self.name}",
            description=(f"interval {self.role} set: {self.n} draws of the prior of wells "
                         f"(harness.well_prior, seed {self.sampling_seed}), {SNR_DB:g} dB"),
            wells=CampaignWells.from_value({"prior": prior}), seeds=[0],
            noise=NoiseSpec(snr_db=SNR_DB),
            stop_time=OBSERVER_DURATION if long else SHORT_DURATION, sample_rate=SAMPLE_RATE,
            tau_surface=True)


#: The prior of wells of the cross-well sets: harness.well_prior's, the steel's shear modulus
#: widened to the effective 61-67 GPa of the project's own wells (examples/, Well B).
WELLS_PRIOR: dict[str, Any] = {"shear_modulus": [60e9, 81e9]}
#: Every method with an interval, for the cross-well sets.
INTERVAL_METHODS = ("observer", "rdf", "ml", "hybrid", "startup", "baseline")

#: The study's sets: independent sampling and noise seeds, never the main job's noise seeds
#: 0..74 nor the ML datasets' (100000-400000 + i).
SETS: dict[str, CoverageSet] = {s.name: s for s in (
    CoverageSet("calibration", "calibration", 300, 1301, 700_000, 300, ("observer",)),
    CoverageSet("calibration-ml", "calibration", 300, 1305, 720_000, 0, ("ml",)),
    CoverageSet("test", "test", 300, 1302, 800_000, 150, ("observer", "rdf", "ml")),
    CoverageSet("calibration-case-depth", "calibration", 300, 1303, 710_000, 0, ("ml",), 2500.0,
                "case_depth"),
    CoverageSet("test-case-depth", "test", 300, 1304, 810_000, 0, ("ml",), 2500.0, "case_depth"),
    CoverageSet("wells-calibration", "calibration", 300, 1311, 730_000, 300, ("observer",),
                wells=True),
    CoverageSet("wells-test", "test", 300, 1312, 830_000, 300, INTERVAL_METHODS, wells=True),
)}


def resolve(cset: CoverageSet) -> CoverageSet:
    """The set with its network as a path ("case_depth" names the shipped case-depth one)."""
    if cset.ml_model == "case_depth":
        return CoverageSet(**{**cset.__dict__, "ml_model": _case_depth_model()})
    return cset


@dataclass(frozen=True)
class CoverageRun:
    """The worker-side work of one draw (a :class:`harness.campaign.RunProcessor`): each
    method on its record (short: the first 120 s; long: the whole 600 s, for the first
    ``observer_n`` draws), with unit intervals in a calibration set."""

    cset: CoverageSet
    setups: tuple[ShippedSetup, ...]

    @classmethod
    def make(cls, cset: CoverageSet) -> "CoverageRun":
        from estimators.calibration import unit_calibration

        setups = []
        for name in cset.methods:
            m = method(name)
            fields: dict[str, Any] = {}
            if cset.role == "calibration" and m.calibrated is not None:
                fields[m.calibrated.field] = unit_calibration(name, m.returns)
            setups.append(ShippedSetup.make(name, m.setup(network=cset.model(), **fields)))
        return cls(cset, tuple(setups))

    def __call__(self, run: RunSpec, record: Record, truth: GroundTruth) -> dict[str, Any]:
        assert run.noise is not None
        seed = self.cset.noise_seed0 + run.index
        short = record.head(SHORT_DURATION) if record.duration > SHORT_DURATION else record
        inputs = {"short": run.noise.apply(short, seed),
                  "long": run.noise.apply(record, seed) if run.index < self.cset.observer_n
                  else None}
        late = truth.time >= truth.time[-1] - 60.0
        estimates = {}
        for s in self.setups:
            rec = inputs[method(s.method).record]
            if rec is not None:
                estimates[s.method] = s.document(rec).to_dict()
        return {"index": run.index, "seed": seed, "point": run.point,
                "true": record.true_friction, "duration": record.duration,
                "classes": (record.meta.get("well") or {}).get("classes"),
                "bit_min_late": float(np.min(truth.omega_bit[late])),
                "string_min_late": float(np.min(truth.min_omega[late])),
                "estimates": estimates}


def calibration_digest() -> str:
    """Digest of every shipped calibration file (names a test folder)."""
    from estimators.calibration import CALIBRATION_DIR
    from estimators.ml.model_io import MODELS_DIR

    h = hashlib.sha256()
    for p in sorted(list(CALIBRATION_DIR.glob("*.json")) + list(MODELS_DIR.glob("*.intervals.json"))):
        h.update(p.name.encode() + p.read_bytes())
    return h.hexdigest()[:10]


def set_folder(out: Path, cset: CoverageSet) -> Path:
    return out / (cset.name if cset.role == "calibration" else f"{cset.name}-{calibration_digest()}")


def run_set(cset: CoverageSet, out: str | os.PathLike, *, client: Any = None,
            compute: ComputeOptions = ComputeOptions()) -> list[dict[str, Any]]:
    """Run (or resume) one set (on ``client``, else as ``compute`` says); its documents."""
    cset = resolve(cset)
    folder = set_folder(Path(out), cset)
    spec = cset.spec()
    run_campaign(spec, folder, client=client, process=CoverageRun.make(cset), seeds_per_batch=1,
                 compute=replace(compute, batch_size=1, force=True))
    return documents(folder, spec)


def documents(folder: Path, spec: CampaignSpec) -> list[dict[str, Any]]:
    return list(CampaignFolder(folder).documents([r.id for r in spec.runs()]))


# ---- calibration --------------------------------------------------------------------------
def _estimates(docs: Sequence[dict[str, Any]], name: str
               ) -> list[tuple[dict[str, Any], EstimateDocument]]:
    """(run document, method ``name``'s estimate) of every run that ran it."""
    return [(d, EstimateDocument.from_dict(d["estimates"][name])) for d in docs
            if name in d["estimates"]]


def scores(docs: Sequence[dict[str, Any]], name: str) -> dict[str, np.ndarray]:
    """(true - estimate)/scale of every returned parameter of method ``name`` in calibration
    documents (the scale: :meth:`estimators.methods.Method.calibration_scale`)."""
    m = method(name)
    out: dict[str, list[float]] = {}
    for d, e in _estimates(docs, name):
        for p in m.returns:
            value = e.value(p) if e.ok else None
            if value is not None:
                out.setdefault(p, []).append(
                    (d["true"][p] - value) / m.calibration_scale(e.diagnostics, p))
    return {p: np.asarray(v) for p, v in out.items()}


def fit_calibrations(out: str | os.PathLike, command: str | None = None,
                     say: Callable[[str], None] = print,
                     sets: Sequence[str] | None = None) -> list[Path]:
    """Fit the observer's and the ML networks' calibrations from the calibration sets in
    ``out`` (all, or those named in ``sets``) and write them where the estimators read them."""
    from estimators.calibration import IntervalCalibration
    from estimators.domain import TrainingDomain

    written = []
    chosen = [resolve(s) for s in SETS.values()
              if s.role == "calibration" and (s.name in sets if sets is not None else not s.wells)]
    fitted: dict[str, str] = {}
    for cset in chosen:
        for name in cset.methods:
            if name in fitted and method(name).calibrated is not None:
                raise ValueError(f"{name}'s calibration would be fitted from two sets, "
                                 f"{fitted[name]} and {cset.name}: name one with --set")
            fitted[name] = cset.name
    for cset in chosen:
        docs = documents(set_folder(Path(out), cset), cset.spec())
        for name in cset.methods:
            m = method(name)
            if m.calibrated is None:
                continue
            sc = scores(docs, name)
            prov = {"set": cset.name, "prior": {"wells": WELLS_PRIOR} if cset.wells else PRIOR,
                    "depth": cset.depth, "draws": len(docs),
                    "sampling_seed": cset.sampling_seed, "noise_seeds": [
                        cset.noise_seed0, cset.noise_seed0 + cset.n - 1], "snr_db": SNR_DB,
                    "record_s": m.record_length, "command": command,
                    "well": ("the prior of wells (harness.well_prior)" if cset.wells
                             else "Well B, 60 rpm, omega_c 14 rpm")}
            if not cset.wells:  # the one well it holds for (estimators.observer checks it)
                prov["domain"] = TrainingDomain.from_campaign(cset.spec().to_dict()).to_dict()
            cal = IntervalCalibration.fit(name, sc, {p: m.calibrated.scale_text for p in sc},
                                          provenance=prov)
            path = m.calibration_path(m.setup(network=cset.model()))
            written.append(cal.save(path))
            say(f"{path}: " + ", ".join(f"{p} [{c.q_low:+.4g}, {c.q_high:+.4g}] x scale (n={c.n})"
                                        for p, c in cal.parameters.items()))
    return written


# ---- coverage -----------------------------------------------------------------------------
@dataclass
class CoverageCell:
    """One estimator's one parameter over a test set."""

    set: str
    method: str
    parameter: str
    records: int
    refused: int
    returned: int
    not_identified: int
    covered: int
    mean_width: float | None
    median_width: float | None
    rmse: float | None
    reasons: dict[str, int] = field(default_factory=dict)
    #: Median and 90th percentile of |estimate - true| / true over the returned values [-].
    median_rel_error: float | None = None
    p90_rel_error: float | None = None

    @property
    def coverage(self) -> float | None:
        return self.covered / self.returned if self.returned else None

    @property
    def not_identified_share(self) -> float | None:
        """The share of the records estimated (not refused) whose value was withheld."""
        estimated = self.records - self.refused
        return self.not_identified / estimated if estimated else None


def _cell(set_name: str, name: str, p: str,
          ests: Sequence[tuple[dict[str, Any], EstimateDocument]]) -> CoverageCell:
    """One method's one parameter over a set's estimates."""
    ok = [(d, e) for d, e in ests if e.ok]
    ret = [(d, e) for d, e in ok if e.value(p) is not None]
    why: dict[str, int] = {}
    for _, e in ok:
        if e.value(p) is None and p in e.reasons:
            key = e.reasons[p].split(":")[0][:90]
            why[key] = why.get(key, 0) + 1
    width = np.array([e.intervals[p][1] - e.intervals[p][0] for _, e in ret])
    err = np.array([e.value(p) - d["true"][p] for d, e in ret])
    rel = np.abs(err) / np.array([d["true"][p] for d, _ in ret]) if err.size else err
    cov = sum(1 for d, e in ret if e.intervals[p][0] <= d["true"][p] <= e.intervals[p][1])
    return CoverageCell(
        set_name, name, p, len(ests), len(ests) - len(ok), len(ret), sum(why.values()),
        cov, float(width.mean()) if width.size else None,
        float(np.median(width)) if width.size else None,
        float(np.sqrt(np.mean(err**2))) if err.size else None, why,
        float(np.median(rel)) if rel.size else None,
        float(np.percentile(rel, 90)) if rel.size else None)


def coverage_cells(docs: Sequence[dict[str, Any]], set_name: str) -> list[CoverageCell]:
    """Every method's every returned parameter over a test set."""
    cells = []
    for m in METHODS:
        ests = _estimates(docs, m.name)
        if ests:
            cells += [_cell(set_name, m.name, p, ests) for p in m.returns]
    return cells


def class_cells(docs: Sequence[dict[str, Any]], set_name: str) -> list[CoverageCell]:
    """:func:`coverage_cells` of each well class of a cross-well set (``set (class)``): the
    draws' ``classes`` (trajectory vertical / deviated / horizontal, depth shallow / deep,
    normal force gravity / softString, :mod:`harness.well_prior`)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for d in docs:
        for key, value in (d.get("classes") or {}).items():
            groups.setdefault(f"{key} {value}", []).append(d)
    return [c for name, group in sorted(groups.items())
            for c in coverage_cells(group, f"{set_name} ({name}, {len(group)} draws)")]


def coverage_table(cells: Sequence[CoverageCell]) -> str:
    """The coverage table (Markdown)."""
    L = ["| set | estimator | parameter | records | refused | returned | not identified | "
         "coverage of the 90% intervals | mean width | median width | RMSE of the estimate |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in cells:
        cov = "-" if c.coverage is None else f"**{100 * c.coverage:.1f}%** ({c.covered}/{c.returned})"
        f = (lambda x: "-" if x is None else f"{x:.4f}")  # noqa: E731
        L.append(f"| {c.set} | {c.method} | {c.parameter} | {c.records} | {c.refused} | "
                 f"{c.returned} | {c.not_identified} | {cov} | {f(c.mean_width)} | "
                 f"{f(c.median_width)} | {f(c.rmse)} |")
    return "\n".join(L)


def accuracy_table(cells: Sequence[CoverageCell]) -> str:
    """Accuracy of the returned values (Markdown): median and 90th percentile of the relative
    error, the share withheld as not identified, the coverage."""
    pct = (lambda x: "-" if x is None else f"{100 * x:.1f}%")  # noqa: E731
    L = ["| set | estimator | parameter | returned | median abs. error | 90th pct | "
         "not identified | coverage |", "|---|---|---|---|---|---|---|---|"]
    for c in cells:
        L.append(f"| {c.set} | {c.method} | {c.parameter} | {c.returned} | "
                 f"{pct(c.median_rel_error)} | {pct(c.p90_rel_error)} | "
                 f"{pct(c.not_identified_share)} | {pct(c.coverage)} |")
    return "\n".join(L)


def run_study(out: str | os.PathLike, *, calibrate: bool = False,
              compute: ComputeOptions = ComputeOptions(), sets: Sequence[str] | None = None,
              command: str | None = None,
              say: Callable[[str], None] = print,
              draws: int | None = None) -> list[CoverageCell]:
    """``calibrate``: run the calibration sets and fit the calibration files; then (always)
    run the test sets and return their coverage cells. ``draws``: only each test set's first
    ``draws`` draws (a set of its own, ``{name}-first{draws}``: a quicker look, not the
    study)."""
    out = Path(out)
    # the cross-well sets only when named: their calibration would replace Well B's
    names = list(sets) if sets else [n for n, s in SETS.items()
                                     if (calibrate or s.role == "test") and not s.wells]
    if draws is not None and calibrate:
        raise ValueError("draws: a part of the test sets only, never a calibration")
    cells: list[CoverageCell] = []
    with compute.client() as client:
        if calibrate:
            for n in names:
                if SETS[n].role == "calibration":
                    run_set(SETS[n], out, client=client, compute=compute)
            fit_calibrations(out, command, say,
                             [n for n in names if SETS[n].role == "calibration"])
        for n in names:
            if SETS[n].role == "test":
                cset = SETS[n] if draws is None else replace(
                    SETS[n], name=f"{n}-first{draws}", n=min(draws, SETS[n].n),
                    observer_n=min(draws, SETS[n].observer_n))
                docs = run_set(cset, out, client=client, compute=compute)
                cells += coverage_cells(docs, cset.name)
                if cset.wells:
                    cells += class_cells(docs, cset.name)
    (out / "coverage.json").write_text(json.dumps(
        {"command": command, "calibration_digest": calibration_digest(),
         "cells": [dict(c.__dict__, coverage=c.coverage) for c in cells]}, indent=1) + "\n")
    return cells


__all__ = ["PRIOR", "SETS", "CoverageCell", "CoverageRun", "CoverageSet", "class_cells",
           "coverage_cells",
           "coverage_table", "fit_calibrations", "run_set", "run_study", "scores"]
