"""The wells of a campaign: the spec's ``wells`` key (docs/harness.md, docs/well-prior.md).

A campaign over many wells gives ``"wells"`` instead of ``"well"``:

- ``{"prior": {"n": 300, "seed": 3}}``: ``n`` wells drawn from the prior of wells
  (:mod:`harness.well_prior`) with ``seed``; any other key of ``prior`` replaces that range of
  :class:`~harness.well_prior.WellPrior` (``"bit_depth": [1000, 3000]``). The drawn well files
  are written into ``"dir"`` when the key gives one (relative to the spec file), else into a
  folder of this machine's temporary folder named by the prior, its ``n`` and ``seed``;
- ``["a.toml", "b.toml"]`` (or ``{"files": [...]}``): well files (relative to the spec file).

Each run takes its well's start values (:meth:`harness.well_file.WellFile.simulation_start_values`:
string, survey, normal force, omega_c, k_t, top drive, and the friction pair and set-point the
well gives); the spec's ``fixed``, ``grid`` and ``random`` override them (a sampled ``f_rat``
replaces the well's mu_k). The runs are wells (outer) x points x seeds.

A run's id hashes its survey's content, not the survey file's path, so the same prior gives
the same ids wherever its files are; the run carries the survey's text, and a worker that does
not find the file (a machine of its own) writes it at the same path before simulating.
"""

from __future__ import annotations

import getpass
import hashlib
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .fmu import StartValue
from .record import atomic_write_bytes, to_json
from .well_prior import DrawnWell, WellPrior, write_sample

#: Where the drawn wells of a prior go when the spec gives no ``dir``.
WELLS_DIR = Path(tempfile.gettempdir()) / f"drillstring-wells-{getpass.getuser()}"


@dataclass(frozen=True)
class CampaignWell:
    """One well of a campaign.

    Attributes
    ----------
    start_values : dict
        The well file's :meth:`~harness.well_file.WellFile.simulation_start_values`.
    survey_text : str
        The survey file's content (its digest is in the run id).
    meta : dict
        What a record of it carries as ``meta["well"]``: the file's
        :meth:`~harness.well_file.WellFile.describe`, and for a drawn well its ``index``,
        ``seed`` and ``classes``.
    """

    start_values: dict[str, StartValue]
    survey_text: str
    meta: dict[str, Any]

    @property
    def survey_sha256(self) -> str:
        return hashlib.sha256(self.survey_text.encode()).hexdigest()


@dataclass(frozen=True)
class CampaignWells:
    """The ``wells`` key of a campaign spec: well files, or draws of the prior of wells.

    Attributes
    ----------
    files : tuple of str
        Well files (absolute once the spec is loaded from a file).
    prior : WellPrior or None
        The prior to draw from (then ``files`` is empty).
    n, seed : int
        How many wells to draw, and the seed.
    dir : str or None
        Where the drawn wells are written (default: under :data:`WELLS_DIR`).
    """

    files: tuple[str, ...] = ()
    prior: WellPrior | None = None
    n: int = 0
    seed: int = 0
    dir: str | None = None
    _cache: list = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if (self.prior is None) == (not self.files):
            raise ValueError("wells: give either well files or a prior, not both or neither")
        if self.prior is not None and (self.n < 1 or self.seed < 0):
            raise ValueError(f"wells.prior: n = {self.n} must be >= 1 and seed = {self.seed} "
                             ">= 0")

    @classmethod
    def from_value(cls, value: Any) -> "CampaignWells":
        """From the spec's value: a list of files, ``{"files": [...]}`` or ``{"prior": {...},
        "dir": ...}``."""
        if isinstance(value, (list, tuple)):
            value = {"files": value}
        if not isinstance(value, Mapping):
            raise ValueError(f"wells = {value!r}: expected a list of well files or "
                             '{"prior": {"n": N, "seed": S}}')
        unknown = set(value) - {"files", "prior", "dir"}
        if unknown:
            raise ValueError(f"wells: unknown key(s) {sorted(unknown)}; known: files, prior, dir")
        files = value.get("files", [])
        if not isinstance(files, (list, tuple)) or not all(isinstance(f, str) for f in files):
            raise ValueError(f"wells.files = {files!r}: expected a list of well-file paths")
        if "prior" not in value:
            return cls(files=tuple(files))
        if not isinstance(value["prior"], Mapping):
            raise ValueError(f"wells.prior = {value['prior']!r}: expected a table "
                             '{"n": N, "seed": S, ...}')
        prior = dict(value["prior"])
        for key in ("n", "seed"):
            if key in prior and (isinstance(prior[key], bool) or not isinstance(prior[key], int)):
                raise ValueError(f"wells.prior.{key} = {prior[key]!r}: expected a whole number")
        if "n" not in prior:
            raise ValueError("wells.prior: give n, the number of wells to draw")
        n, seed = int(prior.pop("n")), int(prior.pop("seed", 0))
        return cls(files=tuple(files), prior=WellPrior.from_dict(prior, "wells.prior"), n=n,
                   seed=seed, dir=value.get("dir"))

    def to_dict(self) -> dict[str, Any]:
        """The spec's value (the whole prior, so the spec says every range it drew from)."""
        if self.prior is None:
            return {"files": list(self.files)}
        out: dict[str, Any] = {"prior": {"n": self.n, "seed": self.seed, **self.prior.to_dict()}}
        if self.dir is not None:
            out["dir"] = self.dir
        return out

    def resolved(self, base: Path) -> "CampaignWells":
        """Relative paths taken from ``base`` (the spec file's folder)."""
        files = tuple(str((base / f).resolve()) for f in self.files)
        folder = None if self.dir is None else str((base / self.dir).resolve())
        return CampaignWells(files=files, prior=self.prior, n=self.n, seed=self.seed, dir=folder)

    def folder(self) -> Path:
        """Where the drawn wells are written."""
        if self.dir is not None:
            return Path(self.dir)
        digest = hashlib.sha256(to_json(self.to_dict(), sort_keys=True).encode()).hexdigest()
        return WELLS_DIR / f"prior-n{self.n}-seed{self.seed}-{digest[:12]}"

    def well_files(self) -> list[Path]:
        """The well files: the given ones, or the prior's draws (written if need be)."""
        if self.prior is None:
            return [Path(f) for f in self.files]
        return write_sample(self.n, self.folder(), self.seed, self.prior).files

    def wells(self) -> list[CampaignWell]:
        """Every well, read and validated once (:func:`harness.well_file.read_well_file`)."""
        if not self._cache:
            self._cache.append(self._read())
        return self._cache[0]

    def _read(self) -> list[CampaignWell]:
        from .well_file import read_well_file

        if self.prior is None:
            pairs: list[tuple[Path, DrawnWell | None]] = [(Path(f), None) for f in self.files]
        else:
            drawn = write_sample(self.n, self.folder(), self.seed, self.prior)
            pairs = list(zip(drawn.files, drawn.wells))
        out = []
        for path, w in pairs:
            wf = read_well_file(path)
            meta = wf.describe()
            if w is not None:
                meta.update(index=w.index, seed=w.seed, shape=w.shape, classes=w.classes)
            out.append(CampaignWell(wf.simulation_start_values(), wf.survey.read_text(), meta))
        return out


def hashed_start_values(start: Mapping[str, StartValue],
                        well: CampaignWell) -> dict[str, StartValue]:
    """``start`` as a run id hashes it: the well's survey path replaced by its content's
    digest (the same draws give the same ids wherever the files are)."""
    out = dict(start)
    if out.get("surveyFile") == well.start_values.get("surveyFile"):
        out["surveyFile"] = f"sha256:{well.survey_sha256}"
    return out


def ensure_survey(start_values: Mapping[str, StartValue], survey_text: str | None) -> None:
    """Write a run's survey where its start values say, if it is not there (a worker on a
    machine of its own); a file there with other content is an error, not overwritten."""
    if survey_text is None:
        return
    path = Path(str(start_values.get("surveyFile", "")))
    if path.is_file():
        if path.read_text() != survey_text:
            raise ValueError(f"surveyFile: '{path}' differs from the survey of the campaign's "
                             "well (the files changed after the spec was read?)")
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, lambda f: f.write(survey_text.encode()))


__all__ = ["CampaignWell", "CampaignWells", "WELLS_DIR", "ensure_survey", "hashed_start_values"]
