"""Robustness: how each estimator's bias changes when the data differ from what it assumes.

One mismatch at a time, on case 1 (Well B at 2500 m, mu_s 0.34, mu_k 0.187, 60 rpm, the main
job's records: 600 s for the observer, its first 120 s for the RDF and the ML estimator), with
10 dB noise on the same seeds as the baseline: the change of each estimate is the mean over the
seeds of (estimate with the mismatch - estimate without), paired seed by seed, with its
standard error. A mismatch is either

- in the plant: the record is simulated with another value (string stiffness, bit depth,
  top-drive inertia, damping, normal-force model, mud density, a finer grid) while the
  estimators are told the nominal one, as a user with a wrong or rounded well file would;
- in the sensors: the record is changed before the noise (torque scale or offset, a delay of
  the torque channels behind the speed, a lower sample rate), or the noise is band-limited.

Each mismatch is a campaign (:mod:`harness.campaign`) whose processor builds the estimators'
records from the plant's, so the study runs on dask and resumes from its folder.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from harness.campaign import CampaignSpec, RunSpec, run_campaign
from harness.campaign_folder import CampaignFolder
from harness.cluster import ComputeOptions
from harness.noise import NoiseSpec, add_noise
from harness.record import GroundTruth, Record
from harness.simulation import simulate

from .cases import OBSERVER_DURATION, SAMPLE_RATE, SHORT_DURATION, SNR_DB, case as get_case
from estimators.methods import PAPER_METHODS, method

from .method_runs import ShippedSetup

#: (method, parameter) columns of the table.
COLUMNS = (("observer", "mu_s"), ("observer", "mu_k"), ("rdf", "mu_k"), ("ml", "mu_s"),
           ("ml", "mu_k"))


#: Length of the at-rest start of the rows that need one [s].
REST_S = 10.0


def _at_rest_start(t: float) -> dict[str, float]:
    """Set-point 0 for the first REST_S seconds (the top drive at rest), then 60 rpm."""
    return {"omega_sp": 0.0 if t < REST_S else 2.0 * math.pi}


@dataclass(frozen=True)
class Mismatch:
    """One row of the table.

    Attributes
    ----------
    name : str
        Row label.
    size : str
        The size chosen, in words.
    plant : dict
        Start values of the plant besides the case (the estimators are told ``told``).
    told : dict
        What the estimators' records say instead of the plant's values (the nominal ones).
    baseline : str
        The row this one is paired with.
    scale, offset : float
        Torque channels read ``scale * true + offset`` [-, N*m].
    delay : int
        Samples the torque channels lag behind the speed.
    decimate : int
        Keep every ``decimate``-th sample (block means over it: an anti-alias average).
    bandwidth : float or None
        Band-limited noise instead of white [Hz].
    zero : bool
        Correct the torque with its zero from the at-rest start before estimating.
    at_rest : bool
        The record starts with ``REST_S`` seconds at rest (set-point 0).
    advice : str
        What a user can do about it.
    """

    name: str
    size: str
    plant: dict[str, Any] = field(default_factory=dict)
    told: dict[str, Any] = field(default_factory=dict)
    baseline: str = "baseline"
    scale: float = 1.0
    offset: float = 0.0
    delay: int = 0
    decimate: int = 1
    bandwidth: float | None = None
    zero: bool = False
    at_rest: bool = False
    advice: str = ""

    def spec(self, seeds: Sequence[int]) -> CampaignSpec:
        c = get_case("1")
        rest = REST_S if self.at_rest else 0.0
        return CampaignSpec(
            name=f"robustness-{self.name}", description=f"{self.name}: {self.size}",
            fixed={**c.start_values, **self.plant}, seeds=list(seeds),
            noise=NoiseSpec(snr_db=SNR_DB), stop_time=OBSERVER_DURATION + rest,
            sample_rate=SAMPLE_RATE, tau_surface=True)


NOMINAL_J_TD, NOMINAL_K_T, NOMINAL_PIPE_G, NOMINAL_DEPTH = 2900.0, 0.1, 61e9, 2500.0

MISMATCHES: tuple[Mismatch, ...] = (
    Mismatch("baseline", "none: the plant is what the estimators are told"),
    Mismatch("pipe stiffness", "drill-pipe G +5% (61 -> 64.05 GPa; tool joints make the "
             "effective G uncertain by a few percent)", {"pipe.G": 1.05 * NOMINAL_PIPE_G},
             {"pipe.G": NOMINAL_PIPE_G},
             advice="Fit it: the travel time of the torsional wave (a torque step reaches the "
                    "bit after sum L/c) measures c = sqrt(G/rho). The observer's mu_s is the "
                    "most sensitive (its copy's stick-slip cycle runs at another period); "
                    "the mu_k of every estimator moves by under 2%."),
    Mismatch("bit depth", "bit 25 m deeper than told (1%: a tally error)",
             {"bitDepth": NOMINAL_DEPTH + 25.0}, {"bitDepth": NOMINAL_DEPTH},
             advice="Give the measured depth from the tally; mu_k scales with the Coulomb "
                    "integral, so a 1% depth error is about 1% of mu_k for every estimator."),
    Mismatch("top-drive inertia", "J_TD +20% (3480 for 2900 kg m2: rarely known better)",
             {"J_TD": 1.2 * NOMINAL_J_TD}, {"J_TD": NOMINAL_J_TD},
             advice="With a torque sub the RDF does not use J_TD; the observer's top-drive "
                    "model does: identify J_TD from a spin-up off bottom before trusting its "
                    "mu_s."),
    Mismatch("damping", "k_t 0.2 for the told 0.1 1/s (viscous mud drag is poorly known)",
             {"k_t": 0.2}, {"k_t": NOMINAL_K_T},
             advice="The RDF can fit k_t with mu_k (RdfConfig(fit_damping=True)) on records "
                    "with speed variety; otherwise measure the off-bottom torque at two "
                    "speeds."),
    Mismatch("normal-force model", "plant softString (Johancsik, mud 1200 kg/m3), "
             "estimators told gravity", {"normalForceModel": 1}, {"normalForceModel": "gravity"},
             advice="Tell the estimators the model the well follows (normalForceModel, "
                    "mudDensity): the Coulomb integral and so mu_k change by the buoyancy "
                    "and tension terms."),
    Mismatch("softString baseline", "softString plant and estimators, mud 1200 kg/m3",
             {"normalForceModel": 1, "mudDensity": 1200.0}),
    Mismatch("mud density", "mud 1400 for the told 1200 kg/m3 (softString)",
             {"normalForceModel": 1, "mudDensity": 1400.0},
             {"normalForceModel": "softString", "mudDensity": 1200.0},
             baseline="softString baseline",
             advice="Give the mud weight from the mud report: buoyancy scales F_N by "
                    "(1 - rho_mud/rho_steel), so 200 kg/m3 is about 2% of mu_k (measured)."),
    Mismatch("torque scale", "both torque channels read 3% high (a calibration error)",
             scale=1.03,
             advice="A scale is invisible at rest: calibrate the torque (a known load) and "
                    "give it (--torque-scale); every estimator's mu_k moves by about the "
                    "scale."),
    Mismatch("torque offset", "both torque channels read +500 N.m (a zero drift)",
             offset=500.0,
             advice="Start the record with the top drive at rest: the zero is estimated "
                    "there (next rows) and can be subtracted (--torque-offset)."),
    Mismatch("at-rest baseline", f"the record starts with {REST_S:g} s at rest (no mismatch)",
             at_rest=True),
    Mismatch("offset, zero applied", f"+500 N.m, corrected by the zero of the {REST_S:g} s at "
             "rest", offset=500.0, zero=True, at_rest=True, baseline="at-rest baseline",
             advice="What the zero leaves: its standard error (about 0.13 kN.m at 10 dB over "
                    "10 s) over the Coulomb integral."),
    Mismatch("torque delay", "the torque channels lag the speed by 50 ms (5 samples)",
             delay=5,
             advice="Nothing at this size (every change within its standard error but the "
                    "observer's mu_s, -1.4%); larger lags: align the channels, the RDF and "
                    "the observer combine torque and speed sample by sample."),
    Mismatch("50 Hz", "every channel at 50 Hz (block means of 2 samples)", decimate=2,
             advice="Log at 100 Hz where possible; the estimators accept any rate."),
    Mismatch("20 Hz", "20 Hz (block means of 5)", decimate=5,
             advice="Still usable: at 20 Hz the RDF's march step is 143 m and its mu_k moves by "
                    "0.3%."),
    Mismatch("10 Hz", "10 Hz (block means of 10)", decimate=10,
             advice="At 10 Hz a wave crosses the BHA in less than a sample; the RDF's mu_k "
                    "still moves by under 1%, the observer's mu_s by 1.5%."),
    Mismatch("coloured noise", "the 10 dB noise band-limited to 5 Hz", bandwidth=5.0,
             advice="The noise estimate sees it (estimators/noise_level.py) and the intervals "
                    "widen: the RDF's mu_k spreads by about 3% a record (1% with white "
                    "noise; its 90% interval, 10-19% wide, held the truth in 19 of 20 "
                    "seeds: benchmarks/coloured_noise.py), its mean moves by -1.7% +- 1.1%; "
                    "the network's mu_s by -1.5%; noise band-limited below 3 Hz is not "
                    "seen by it, and the RDF refuses such a record by its torque balance "
                    "(estimators/noise_check.py)."),
    Mismatch("finer plant grid", "the plant on 4000 cells (the estimators' model on the "
             "default 1000)", {"nCells": 4000}, {"nCells": 1000},
             advice="Nothing: this is the model error of the default grid, within 0.13% "
                    "(docs/model.md)."),
)
BY_NAME = {m.name: m for m in MISMATCHES}


def _decimated(rec: Record, k: int) -> Record:
    if k == 1:
        return rec
    n = (rec.time.size // k) * k
    chans = {c: np.asarray(getattr(rec, c)[:n], dtype=float).reshape(-1, k).mean(axis=1)
             for c in ("tau_m", "omega_td", "tau_surface") if getattr(rec, c) is not None}
    return replace(rec, time=rec.time[:n:k].copy(), sample_rate=rec.sample_rate / k, **chans)


def view(m: Mismatch, rec: Record) -> Record:
    """The record the estimators get from the plant's noise-free record (before noise)."""
    params = {**rec.parameters, **m.told}
    out = replace(rec, parameters=params, start_values={**rec.start_values, **m.told})
    chans: dict[str, np.ndarray] = {}
    for c in ("tau_m", "tau_surface"):
        x = getattr(out, c)
        if x is not None:
            chans[c] = m.scale * np.asarray(x, dtype=float) + m.offset
    if m.delay:
        d = m.delay
        chans = {c: np.concatenate([np.full(d, x[0]), x[:-d]]) for c, x in chans.items()}
    return _decimated(replace(out, **chans), m.decimate)


@dataclass(frozen=True)
class RobustnessRun:
    """The worker-side work of one (mismatch, seed)."""

    mismatch: Mismatch
    setups: tuple[ShippedSetup, ...]

    def __call__(self, run: RunSpec, record: Record, truth: GroundTruth) -> dict[str, Any]:
        from estimators.sensor import TorqueCorrection, correct_torque, torque_zero

        assert run.seed is not None
        m = self.mismatch
        rest = REST_S if m.at_rest else 0.0
        if m.at_rest:  # the campaign simulates without inputs: the record with its rest here
            record = simulate(run.start_values, run.stop_time, run.sample_rate,
                              inputs=_at_rest_start)
        long = view(m, record)
        short = view(m, record.head(SHORT_DURATION + rest))
        recs = {}
        for name, r in (("long", long), ("short", short)):
            noisy = add_noise(r, SNR_DB, run.seed, bandwidth=m.bandwidth)
            if m.zero:
                z = torque_zero(noisy)
                if z is not None:
                    noisy = correct_torque(noisy, TorqueCorrection.from_zero(z))
            recs[name] = noisy
        est = {s.method: s.document(recs[method(s.method).record]).to_dict()
               for s in self.setups}
        return {"mismatch": m.name, "seed": run.seed, "estimates": est}


def run_mismatch(m: Mismatch, out: Path, seeds: Sequence[int], client: Any = None,
                 compute: ComputeOptions = ComputeOptions()) -> list[dict[str, Any]]:
    from estimators.ml.estimator import CASE_DEPTH_MODEL

    spec = m.spec(seeds)
    folder = out / m.name.replace(" ", "-").replace(",", "")
    setups = tuple(ShippedSetup.make(name, method(name).setup(network=CASE_DEPTH_MODEL))
                   for name in PAPER_METHODS)
    run_campaign(spec, folder, client=client, process=RobustnessRun(m, setups),
                 seeds_per_batch=1, compute=replace(compute, batch_size=1, force=True))
    return list(CampaignFolder(folder).documents([r.id for r in spec.runs()]))


@dataclass
class Change:
    """Paired change of one column over the seeds both rows estimated."""

    mean: float | None
    se: float | None
    n: int
    failed: int
    not_identified: int
    note: str = ""


def paired_change(docs: Sequence[dict[str, Any]], base: Sequence[dict[str, Any]],
                  method: str, param: str) -> Change:
    b = {d["seed"]: d["estimates"][method] for d in base}
    diffs, failed, unid, notes = [], 0, 0, set()
    for d in docs:
        e, e0 = d["estimates"][method], b.get(d["seed"])
        if e0 is None:
            continue
        if not e["ok"]:
            failed += 1
            notes.add(e["error"].split(":")[0][:70])
            continue
        if e[param] is None:
            unid += 1
            continue
        if e0["ok"] and e0[param] is not None:
            diffs.append(e[param] - e0[param])
    x = np.asarray(diffs)
    return Change(float(x.mean()) if x.size else None,
                  float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else None,
                  int(x.size), failed, unid, "; ".join(sorted(notes)))


def table(results: Mapping[str, list[dict[str, Any]]]) -> str:
    """The Markdown table: each mismatch's change per column, relative to the truth."""
    true = get_case("1").true
    head = " | ".join(f"{m} {p}" for m, p in COLUMNS)
    L = [f"| mismatch | size | {head} |", "|---|---|" + "---|" * len(COLUMNS)]
    for m in MISMATCHES:
        if m.name not in results or m.baseline == m.name or m.name.endswith("baseline"):
            continue
        cells = []
        for meth, p in COLUMNS:
            ch = paired_change(results[m.name], results[m.baseline], meth, p)
            if ch.mean is None:
                txt = "refused" if ch.failed else ("not identified" if ch.not_identified else "-")
            else:
                rel = 100.0 * ch.mean / true[p]
                txt = f"{ch.mean:+.4f} ({rel:+.1f}%)"
                if ch.se is not None:
                    txt += f" +-{ch.se:.4f}"
            if ch.failed and ch.mean is not None:
                txt += f"; {ch.failed} refused"
            if ch.not_identified and ch.mean is not None:
                txt += f"; {ch.not_identified} n.i."
            cells.append(txt)
        L.append(f"| {m.name} | {m.size} | " + " | ".join(cells) + " |")
    return "\n".join(L)


def advice() -> str:
    """What a user can do about each mismatch (Markdown bullets)."""
    return "\n".join(f"- **{m.name}** ({m.size}): {m.advice}" for m in MISMATCHES if m.advice)


def run_study(out: str | os.PathLike, seeds: Sequence[int], *,
              compute: ComputeOptions = ComputeOptions(),
              names: Sequence[str] | None = None) -> dict[str, list[dict[str, Any]]]:
    out = Path(out)
    chosen = [BY_NAME[n] for n in names] if names else list(MISMATCHES)
    need = {m.name for m in chosen} | {m.baseline for m in chosen}
    results: dict[str, list[dict[str, Any]]] = {}
    with compute.client() as client:
        for m in MISMATCHES:
            if m.name in need:
                results[m.name] = run_mismatch(m, out, seeds, client, compute)
    return results


__all__ = ["MISMATCHES", "Change", "Mismatch", "RobustnessRun", "advice", "paired_change",
           "run_study", "table", "view"]
