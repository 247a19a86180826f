"""Campaign specs: the declarative description of a campaign's runs.

A :class:`CampaignSpec` is read from a JSON or TOML file (keys in docs/harness.md): fixed start
values, a parameter grid (full factorial) and/or random sampling from ranges, noise settings,
noise seeds, record length and sample rate. :meth:`CampaignSpec.runs` lists its runs, each a
:class:`RunSpec` with a stable id ``<index>-<hash>``: its position in the list and a hash of
everything that determines its result. Running them is :mod:`harness.campaign`'s job.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from fmpy.model_description import ModelDescription

from .fmu import StartValue, default_fmu
from .noise import NoiseSpec, channel_key
from .record import atomic_write_bytes, to_json
from .simulation import sample_step
from .fmu import EnumerationItems
from .start_values import check_range, check_start_values
from .campaign_wells import CampaignWell, CampaignWells, hashed_start_values

#: Sampled pseudo-parameter: the friction ratio f_rat = mu_k / mu_s (mu_k = f_rat * mu_s).
F_RAT = "f_rat"
#: Most runs one campaign may list: its run list takes about 0.5 kB and 20 us per run to
#: build (0.5 GB and 20 s here at this many), before the first run starts.
MAX_RUNS = 1_000_000
#: Bytes a finished run's record file takes per sample and channel (float64).
BYTES_PER_VALUE = 8
SPEC_KEYS = {
    "name", "description", "fmu", "well", "wells", "fixed", "grid", "random", "seeds", "noise",
    "stop_time", "sample_rate", "tau_surface",
}


class CampaignSpecError(ValueError):
    """A campaign spec that cannot be run (too many runs, runs too long for the memory or the
    disk); the message names the key, the size and the limit."""


def _check_f_rat(where: str, low: Any, high: Any) -> None:
    try:
        lo, hi = float(low), float(high)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: f_rat = {low!r}: expected a number") from None
    if not (0.0 < lo <= hi <= 1.0):
        raise ValueError(f"{where}: f_rat = mu_k/mu_s must lie in (0, 1] (mu_k <= mu_s), "
                         f"got {low!r}" + (f" .. {high!r}" if high != low else ""))


def _seed_list(seeds: Any) -> list[int]:
    """``seeds`` as a list: a count N means 0..N-1 (refused above :data:`MAX_RUNS` before the
    list is made), a list is kept (its values are checked by :class:`CampaignSpec`)."""
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds > MAX_RUNS:
            raise CampaignSpecError(f"seeds = {seeds}: a campaign lists at most {MAX_RUNS:.0e} "
                                    "runs; split it into several campaigns")
        return list(range(seeds))
    if not isinstance(seeds, list):
        raise CampaignSpecError(f"seeds = {seeds!r}: expected a count (75 means 0..74) or a list "
                                "of whole numbers")
    return seeds


@dataclass(frozen=True)
class RandomSampling:
    """``n`` points drawn from ``ranges`` {name: [low, high]} (SI units).

    ``method`` "uniform": each name is drawn independently from a generator seeded by
    (seed, name), so adding a range or raising n keeps the points already drawn.
    ``method`` "lhs": a Latin hypercube over the names in sorted order (scipy.stats.qmc).
    """

    n: int
    ranges: dict[str, tuple[float, float]]
    seed: int = 0
    method: str = "uniform"

    def __post_init__(self) -> None:
        if self.n < 1:
            raise ValueError(f"random.n must be at least 1, got {self.n}")
        if self.method not in ("uniform", "lhs"):
            raise ValueError(f"random.method must be 'uniform' or 'lhs', got {self.method!r}")
        for name, (lo, hi) in self.ranges.items():
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ValueError(f"random.ranges.{name}: need finite low <= high, got [{lo}, {hi}]")

    def points(self) -> list[dict[str, float]]:
        names = sorted(self.ranges)
        if self.method == "lhs":
            from scipy.stats import qmc

            u = qmc.LatinHypercube(d=len(names), seed=self.seed).random(self.n)
            cols = {name: u[:, j] for j, name in enumerate(names)}
        else:
            cols = {
                name: np.random.default_rng([self.seed, channel_key(name)]).random(self.n)
                for name in names
            }
        out: list[dict[str, float]] = []
        for i in range(self.n):
            p = {}
            for name in names:
                lo, hi = self.ranges[name]
                p[name] = float(lo + (hi - lo) * cols[name][i])
            out.append(p)
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"n": self.n, "seed": self.seed, "method": self.method,
                "ranges": {k: [lo, hi] for k, (lo, hi) in sorted(self.ranges.items())}}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "RandomSampling":
        unknown = set(data) - {"n", "seed", "method", "ranges"}
        if unknown:
            raise ValueError(f"random: unknown key(s) {sorted(unknown)}; expected n, ranges, seed, method")
        ranges = {}
        for k, v in dict(data.get("ranges", {})).items():
            if not isinstance(v, Sequence) or len(v) != 2:
                raise ValueError(f"random.ranges.{k}: expected [low, high], got {v!r}")
            ranges[str(k)] = (float(v[0]), float(v[1]))
        if not ranges:
            raise ValueError("random.ranges is empty: give {name: [low, high], ...}")
        return cls(n=int(data["n"]), ranges=ranges, seed=int(data.get("seed", 0)),
                   method=str(data.get("method", "uniform")))


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: what to simulate and how to name it."""

    index: int
    id: str
    start_values: dict[str, StartValue]
    point: dict[str, StartValue]
    seed: int | None
    noise: NoiseSpec | None
    stop_time: float
    sample_rate: float
    tau_surface: bool
    campaign: str
    #: The run's well (a campaign over ``wells``): its ``meta`` (record.meta["well"])
    well: dict[str, Any] | None = None
    #: ... and its survey's text, which a worker writes if it lacks the file
    survey_text: str | None = field(default=None, repr=False)

    @property
    def simulation_key(self) -> str:
        """Runs with the same key share one (noise-free) simulation."""
        return to_json([self.start_values, self.stop_time, self.sample_rate, self.tau_surface],
                       sort_keys=True)

    def describe(self) -> dict[str, Any]:
        return {
            "id": self.id, "index": self.index, "campaign": self.campaign,
            "start_values": self.start_values, "point": self.point, "seed": self.seed,
            "noise": self.noise.to_dict() if self.noise else None,
            "stop_time": self.stop_time, "sample_rate": self.sample_rate,
            **({"well": self.well} if self.well is not None else {}),
        }


@dataclass
class CampaignSpec:
    """A campaign, as written in its spec file (JSON or TOML; see docs/harness.md).

    Attributes
    ----------
    name : str
        Campaign name (also the progress bar's label).
    fmu : str or None
        FMU file; None means ``dist/DrillString.fmu``. A relative path is taken from the spec
        file's folder when loaded from a file, else from the current directory.
    well : str or None
        A well file (docs/well-file.md): its start values (string, survey, normal force,
        friction and top drive it gives) under ``fixed``; a relative path as for ``fmu``.
    wells : CampaignWells or None
        Many wells instead of one (:mod:`harness.campaign_wells`): well files or draws of the
        prior of wells; each run takes its well's start values under ``fixed``, and the runs
        are wells (outer) x points x seeds.
    fixed : dict
        Start values common to every run (SI units); they override the well file's.
    grid : dict
        {name: [values]}: the full factorial of these lists.
    random : RandomSampling or None
        Random points; combined with the grid as a full product (grid outer, samples inner).
    seeds : list of int
        Noise seeds; every point is run once per seed (one run per point without noise).
    noise : NoiseSpec or None
        SNR [dB] per channel; None for noise-free records.
    stop_time : float
        Record length [s].
    sample_rate : float
        Samples per second [Hz].
    tau_surface : bool
        Record the surface torque channel.

    The name ``f_rat`` in the grid or the ranges is the ratio mu_k / mu_s: each run gets
    ``mu_k = f_rat * mu_s`` (mu_s from the same point or from ``fixed``).
    """

    name: str
    fmu: str | None = None
    well: str | None = None
    wells: CampaignWells | None = None
    fixed: dict[str, StartValue] = field(default_factory=dict)
    grid: dict[str, list[StartValue]] = field(default_factory=dict)
    random: RandomSampling | None = None
    seeds: list[int] = field(default_factory=lambda: [0])
    noise: NoiseSpec | None = None
    stop_time: float = 120.0
    sample_rate: float = 100.0
    tau_surface: bool = True
    description: str = ""

    def __post_init__(self) -> None:
        if not self.name or any(c in self.name for c in "/\\"):
            raise ValueError(f"name must be non-empty and contain no slash, got {self.name!r}")
        if self.well is not None and self.wells is not None:
            raise ValueError("give either well (one well file) or wells, not both")
        if not self.seeds:
            raise ValueError("seeds is empty: give at least one noise seed, e.g. [0]")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct, got {self.seeds}")
        for s in self.seeds:
            if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                raise ValueError(f"seeds must be non-negative integers, got {s!r}")
        for k, v in self.grid.items():
            if not isinstance(v, list) or not v:
                raise ValueError(f"grid.{k}: expected a non-empty list of values, got {v!r}")
        varied = set(self.grid) | (set(self.random.ranges) if self.random else set())
        both = set(self.grid) & (set(self.random.ranges) if self.random else set())
        if both:
            raise ValueError(f"{sorted(both)} appear in both grid and random.ranges")
        if F_RAT in self.fixed:
            raise ValueError("f_rat belongs in grid or random.ranges; in fixed, set mu_k directly")
        if F_RAT in varied:
            if "mu_k" in varied or "mu_k" in self.fixed:
                raise ValueError("f_rat sets mu_k = f_rat * mu_s: do not also give mu_k")
            if "mu_s" not in varied and "mu_s" not in self.fixed:
                raise ValueError("f_rat sets mu_k = f_rat * mu_s: give mu_s (fixed, grid or random)")
        try:
            sample_step(self.stop_time, self.sample_rate)
        except ValueError as exc:
            raise CampaignSpecError(f"stop_time and sample_rate: {exc}") from None
        self._check_count()

    def _check_count(self) -> None:
        """Refuse more than :data:`MAX_RUNS` runs before any is listed (or a well drawn)."""
        sizes = {"wells": self._n_wells()}
        sizes.update({f"grid.{k}": len(v) for k, v in self.grid.items()})
        if self.random is not None:
            sizes["random.n"] = self.random.n
        sizes["seeds"] = len(self.seeds) if self.noise is not None else 1
        total = math.prod(sizes.values())
        if total > MAX_RUNS:
            parts = " x ".join(f"{v} ({k})" for k, v in sizes.items() if v != 1) or str(total)
            raise CampaignSpecError(
                f"the spec makes {total:.3g} runs ({parts}); a campaign lists at most "
                f"{MAX_RUNS:.0e} (its run list alone takes about 0.5 kB per run): split it "
                "into several campaigns")

    def _n_wells(self) -> int:
        """How many wells the runs go over (1 without ``wells``), without drawing them."""
        if self.wells is None:
            return 1
        return len(self.wells.files) if self.wells.files else self.wells.n

    @property
    def n_runs(self) -> int:
        """How many runs :meth:`runs` lists (without listing them)."""
        n = math.prod(len(v) for v in self.grid.values()) * (self.random.n if self.random else 1)
        return self._n_wells() * n * (len(self.seeds) if self.noise is not None else 1)

    def record_bytes(self) -> int:
        """About how many bytes one finished run's record file takes (the measured channels,
        the time, the ground truth and, with noise, the noise-free copies)."""
        samples = round(self.stop_time * self.sample_rate) + 1
        measured = 3 if self.tau_surface else 2
        arrays = 1 + measured + 1 + 3 + (measured if self.noise is not None else 0)
        return samples * arrays * BYTES_PER_VALUE

    # ---- the runs -------------------------------------------------------------------------
    def points(self) -> list[dict[str, StartValue]]:
        """The parameter points: grid (full factorial) x random samples."""
        names = list(self.grid)
        grid_pts = [dict(zip(names, combo)) for combo in itertools.product(*self.grid.values())]
        rand_pts = self.random.points() if self.random else [{}]
        return [{**g, **r} for g in grid_pts for r in rand_pts]

    def runs(self) -> list[RunSpec]:
        """Every run in order: wells (outer, with ``wells``) x points x seeds (inner)."""
        pts = self.points()
        seeds: list[int | None] = list(self.seeds) if self.noise is not None else [None]
        wells: list[CampaignWell | None] = list(self.wells.wells()) if self.wells else [None]
        total = len(wells) * len(pts) * len(seeds)
        width = max(5, len(str(total - 1)))
        out: list[RunSpec] = []
        base = self.well_start_values()
        for i, (w, p, s) in enumerate(itertools.product(wells, pts, seeds)):
            start = {**(w.start_values if w else base), **self.fixed, **p}
            if F_RAT in p:
                start.pop("mu_k", None)  # the well file's assumed mu_k gives way to f_rat
            if F_RAT in start:
                start["mu_k"] = float(start.pop(F_RAT)) * float(start["mu_s"])
            content = {
                "start_values": hashed_start_values(start, w) if w else start, "point": p,
                "seed": s, "noise": self.noise.to_dict() if self.noise else None,
                "stop_time": self.stop_time, "sample_rate": self.sample_rate,
                "tau_surface": self.tau_surface,
            }
            digest = hashlib.sha256(to_json(content, sort_keys=True).encode()).hexdigest()[:10]
            out.append(RunSpec(
                index=i, id=f"{i:0{width}d}-{digest}", start_values=start, point=p, seed=s,
                noise=self.noise, stop_time=self.stop_time, sample_rate=self.sample_rate,
                tau_surface=self.tau_surface, campaign=self.name,
                well=w.meta if w else None, survey_text=w.survey_text if w else None,
            ))
        return out

    def validate(self, md: ModelDescription, items: EnumerationItems | None = None) -> None:
        """Check every name and value against the FMU's model description before any run.

        Fixed and grid values must be of their variable's type and within its limits, both
        ends of a random range within the limits, ``f_rat`` in (0, 1] (mu_k <= mu_s).

        Raises
        ------
        ValueError
            Naming the key, the value and the limit.
        """
        for where, values in (("fixed", self.fixed),
                              *((f"grid.{k}", {k: x}) for k, v in self.grid.items() for x in v)):
            for name, value in values.items():
                if name == F_RAT:
                    _check_f_rat(where, value, value)
                    continue
                try:
                    check_start_values(md, {name: value}, items)
                except ValueError as exc:
                    raise ValueError(f"{where}: {exc}") from None
        for name, (lo, hi) in (self.random.ranges.items() if self.random else ()):
            if name == F_RAT:
                _check_f_rat(f"random.ranges.{name}", lo, hi)
                continue
            try:
                check_range(md, name, lo, hi)
            except ValueError as exc:
                raise ValueError(f"random.ranges.{name} [{lo:g}, {hi:g}]: {exc}") from None

    def well_start_values(self) -> dict[str, StartValue]:
        """The well file's start values (:meth:`harness.well_file.WellFile.simulation_start_values`),
        or none without a well file."""
        if self.well is None:
            return {}
        from .well_file import read_well_file

        return read_well_file(self.well).simulation_start_values()

    def fmu_path(self, base: str | os.PathLike | None = None) -> Path:
        """The FMU file (absolute)."""
        if self.fmu is None:
            return default_fmu()
        p = Path(self.fmu)
        if not p.is_absolute():
            p = Path(base or os.getcwd()) / p
        return p.resolve()

    # ---- (de)serialisation ----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "description": self.description,
            "fmu": self.fmu,
            "well": self.well,
            **({"wells": self.wells.to_dict()} if self.wells is not None else {}),
            "fixed": self.fixed,
            "grid": self.grid,
            "random": self.random.to_dict() if self.random else None,
            "seeds": list(self.seeds),
            "noise": self.noise.to_dict() if self.noise else None,
            "stop_time": self.stop_time,
            "sample_rate": self.sample_rate,
            "tau_surface": self.tau_surface,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "CampaignSpec":
        unknown = set(data) - SPEC_KEYS
        if unknown:
            raise ValueError(f"campaign spec: unknown key(s) {sorted(unknown)}; known: {sorted(SPEC_KEYS)}")
        if "name" not in data:
            raise ValueError("campaign spec: 'name' is required")
        seeds = _seed_list(data.get("seeds", [0]))
        rnd = data.get("random")
        noise = data.get("noise")
        return cls(
            name=str(data["name"]),
            description=str(data.get("description", "")),
            fmu=data.get("fmu"),
            well=data.get("well"),
            wells=CampaignWells.from_value(data["wells"]) if "wells" in data else None,
            fixed=dict(data.get("fixed", {})),
            grid={str(k): list(v) if isinstance(v, (list, tuple)) else v
                  for k, v in dict(data.get("grid", {})).items()},
            random=RandomSampling.from_dict(rnd) if rnd else None,
            seeds=list(seeds),
            noise=NoiseSpec.from_dict(noise) if noise else None,
            stop_time=float(data.get("stop_time", 120.0)),
            sample_rate=float(data.get("sample_rate", 100.0)),
            tau_surface=bool(data.get("tau_surface", True)),
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> "CampaignSpec":
        """Read a spec from a ``.json`` or ``.toml`` file; a relative ``fmu`` becomes absolute
        (taken from the spec file's folder)."""
        path = Path(path)
        text = path.read_text()
        if path.suffix.lower() == ".toml":
            try:
                import tomllib
            except ImportError:  # Python 3.10
                raise ValueError(f"{path}: TOML specs need Python 3.11 or later; use JSON") from None
            data = tomllib.loads(text)
        else:
            data = json.loads(text)
        spec = cls.from_dict(data)
        if spec.fmu is not None and not Path(spec.fmu).is_absolute():
            spec.fmu = str((path.parent / spec.fmu).resolve())
        if spec.well is not None and not Path(spec.well).is_absolute():
            spec.well = str((path.parent / spec.well).resolve())
        if spec.wells is not None:
            spec.wells = spec.wells.resolved(path.parent)
            spec.wells.wells()  # wrong well files are refused at load time (a prior drawn)
        spec.well_start_values()  # a wrong well file is refused at load time
        return spec

    def save(self, path: str | os.PathLike) -> Path:
        text = to_json(self.to_dict(), indent=2, sort_keys=True) + "\n"
        return atomic_write_bytes(Path(path), lambda f: f.write(text.encode()))
