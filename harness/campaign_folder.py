"""The output folder of a campaign: which runs are done, failed or pending, written in one place.

Layout (the same for plain campaigns, the comparison's processed campaigns and ML datasets)::

    DIR/spec.json          the campaign's spec (canonical JSON), saved before the first run
    DIR/runs/<id>.npz      a finished run of a plain campaign: Record + GroundTruth
    DIR/runs/<id>.json     a finished run of a processed campaign: the processor's document
    DIR/failed/<id>.json   a run the FMU (or the processor) rejected: its parameters and error
    DIR/summary.json       counts, rate, FMU GUID, the failures

A run is *done* when its result file exists, *failed* when only its failure file does, and
*pending* otherwise. Every file is written to a temporary name and renamed, so a file that
exists is complete whatever happened to the process that wrote it.

Only runs the FMU or the processor rejected are *failed*. A run lost with the compute cluster
(its scheduler gone, the task cancelled) is not written at all and stays pending, so running
the same command again runs it; a failure file of such a loss written by an older version
(error type ``CancelledError``) also counts as pending.

``DIR/.lock`` (:func:`folder_lock`) keeps a second campaign out of a folder in use: it holds
the owner's pid, host, start time and command; a lock whose process is gone (same host) is
stale and taken over.
"""

from __future__ import annotations

import itertools
import json
import os
import socket
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

from .record import GroundTruth, Record, atomic_write_bytes, load_run, save_record, to_json

#: Suffix of a plain campaign's results (records) and of a processed campaign's (documents).
RECORD_SUFFIX = ".npz"
DOCUMENT_SUFFIX = ".json"


#: Error types of failure files that record a loss of the cluster, not a rejected run
#: (written by versions before infrastructure losses were kept pending).
LOST_WITH_THE_CLUSTER = ("CancelledError",)


class SpecMismatch(RuntimeError):
    """The output folder holds a different campaign's spec."""


class FolderLocked(RuntimeError):
    """Another live process is writing into the folder."""


@dataclass(frozen=True)
class RunStatus:
    """The ids of a campaign's runs, split by their state in the folder."""

    done: list[str]
    failed: list[str]
    pending: list[str]


@dataclass(frozen=True)
class CampaignFolder:
    """A campaign's output folder (layout in the module docstring).

    Attributes
    ----------
    root : Path
        The folder.
    """

    root: Path

    def __init__(self, root: str | os.PathLike) -> None:
        object.__setattr__(self, "root", Path(root))

    # ---- paths -------------------------------------------------------------------------------
    @property
    def runs_dir(self) -> Path:
        return self.root / "runs"

    @property
    def failed_dir(self) -> Path:
        return self.root / "failed"

    @property
    def spec_file(self) -> Path:
        return self.root / "spec.json"

    @property
    def summary_file(self) -> Path:
        return self.root / "summary.json"

    def result_path(self, run_id: str, suffix: str = RECORD_SUFFIX) -> Path:
        return self.runs_dir / f"{run_id}{suffix}"

    def failure_path(self, run_id: str) -> Path:
        return self.failed_dir / f"{run_id}.json"

    # ---- set-up ------------------------------------------------------------------------------
    def prepare(self) -> None:
        """Create the folders and remove temporary files a killed writer left behind."""
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        self.failed_dir.mkdir(parents=True, exist_ok=True)
        for stale in itertools.chain(self.runs_dir.glob(".*.tmp"), self.failed_dir.glob(".*.tmp")):
            stale.unlink(missing_ok=True)

    def claim_spec(self, spec: Mapping[str, Any], force: bool = False) -> None:
        """Save ``spec`` as the folder's spec; refuse a folder that holds another one.

        Raises
        ------
        SpecMismatch
            When ``spec.json`` exists, differs from ``spec`` and ``force`` is false.
        """
        new_text = to_json(spec, sort_keys=True)
        if self.spec_file.exists() and not force:
            old = json.loads(self.spec_file.read_text())
            if to_json(old, sort_keys=True) != new_text:
                raise SpecMismatch(
                    f"{self.root} holds a different campaign (its spec.json differs from this "
                    "spec); use another --out folder, or --force to continue here")
        self.write_json(self.spec_file, spec, indent=2, sort_keys=True)

    # ---- state -------------------------------------------------------------------------------
    def done_ids(self, suffix: str | None = None) -> set[str]:
        """Ids with a result file (of ``suffix``, or of either kind)."""
        suffixes = (suffix,) if suffix else (RECORD_SUFFIX, DOCUMENT_SUFFIX)
        return {p.stem for s in suffixes for p in self.runs_dir.glob(f"*{s}")}

    def failed_ids(self, suffix: str | None = None) -> set[str]:
        """Ids with a failure file (of a rejected run) and no result."""
        failed = set()
        for p in self.failed_dir.glob("*.json"):
            try:
                kind = json.loads(p.read_text()).get("error_type")
            except (OSError, ValueError):
                kind = None
            if kind not in LOST_WITH_THE_CLUSTER:
                failed.add(p.stem)
        return failed - self.done_ids(suffix)

    def status(self, ids: Sequence[str], suffix: str | None = None) -> RunStatus:
        """``ids`` split into done, failed and pending, each in the given order."""
        done, failed = self.done_ids(suffix), self.failed_ids(suffix)
        return RunStatus([i for i in ids if i in done], [i for i in ids if i in failed],
                         [i for i in ids if i not in done and i not in failed])

    # ---- writing -----------------------------------------------------------------------------
    @staticmethod
    def write_json(path: Path, doc: Any, **kwargs: Any) -> None:
        """``doc`` as JSON into ``path``, atomically (NaN allowed: run documents carry them)."""
        text = to_json(doc, allow_nan=True, **kwargs) + "\n"
        atomic_write_bytes(path, lambda f: f.write(text.encode()))

    def write_record(self, run_id: str, record: Record, truth: GroundTruth | None) -> Path:
        """A plain campaign's result; clears an earlier failure of the run."""
        path = save_record(self.result_path(run_id), record, truth)
        self.failure_path(run_id).unlink(missing_ok=True)
        return path

    def write_document(self, run_id: str, doc: Mapping[str, Any]) -> Path:
        """A processed campaign's result; clears an earlier failure of the run."""
        path = self.result_path(run_id, DOCUMENT_SUFFIX)
        self.write_json(path, doc, indent=1)
        self.failure_path(run_id).unlink(missing_ok=True)
        return path

    def write_failure(self, run_id: str, doc: Mapping[str, Any]) -> Path:
        path = self.failure_path(run_id)
        self.write_json(path, doc, indent=2)
        return path

    def write_summary(self, doc: Mapping[str, Any]) -> None:
        self.write_json(self.summary_file, doc, indent=2)

    # ---- reading -----------------------------------------------------------------------------
    def failure(self, run_id: str) -> dict[str, Any]:
        """The failure document of a run."""
        return json.loads(self.failure_path(run_id).read_text())

    def failures(self, ids: Iterable[str] | None = None,
                 suffix: str | None = None) -> dict[str, dict[str, Any]]:
        """Failure documents (of ``ids``, in id order) of runs without a result."""
        keep = self.failed_ids(suffix)
        if ids is not None:
            keep &= set(ids)
        return {rid: self.failure(rid) for rid in sorted(keep)}

    def record_files(self, ids: Iterable[str] | None = None) -> list[Path]:
        """Result files of a plain campaign (of ``ids``), in id order."""
        files = sorted(self.runs_dir.glob(f"*{RECORD_SUFFIX}"))
        if ids is None:
            return files
        wanted = set(ids)
        return [p for p in files if p.stem in wanted]

    def records(self, ids: Iterable[str] | None = None) -> Iterator[tuple[Record, GroundTruth | None]]:
        """(record, truth) of the finished runs (of ``ids``), in id order."""
        for p in self.record_files(ids):
            yield load_run(p)

    def documents(self, ids: Iterable[str] | None = None) -> Iterator[dict[str, Any]]:
        """The documents of a processed campaign's finished runs (of ``ids``), in id order."""
        wanted = None if ids is None else set(ids)
        for p in sorted(self.runs_dir.glob(f"*{DOCUMENT_SUFFIX}")):
            if wanted is None or p.stem in wanted:
                yield json.loads(p.read_text())


# ---- the folder lock ------------------------------------------------------------------------
LOCK_NAME = ".lock"


def _lock_owner(path: Path) -> dict[str, Any] | None:
    """The lock's owner, or None while its writer has not yet written it."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _is_stale(owner: dict[str, Any] | None, path: Path) -> bool:
    if owner is None:  # created but never written: its writer died between the two steps
        try:
            return time.time() - path.stat().st_mtime > 30.0
        except OSError:
            return True
    if owner.get("host") != socket.gethostname():
        return False  # cannot see another machine's processes
    try:
        os.kill(int(owner["pid"]), 0)
    except ProcessLookupError:
        return True
    except (PermissionError, KeyError, ValueError, TypeError):
        return False
    return False


def _create_lock(written: Path, path: Path, owner: dict[str, Any]) -> None:
    """Create ``path`` holding ``owner``, or raise FileExistsError: a hard link of the written
    file where the file system has them, else an exclusive create and a write."""
    try:
        os.link(written, path)
        return
    except FileExistsError:
        raise
    except OSError:  # no hard links here (some network and FAT file systems)
        pass
    fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    with os.fdopen(fd, "w") as f:
        json.dump(owner, f)


@contextmanager
def folder_lock(root: str | os.PathLike) -> Iterator[Path]:
    """Hold ``root/.lock`` for the ``with`` block; refuse a folder another live process holds.

    Raises
    ------
    FolderLocked
        With the owner's pid, host, start time and command, and what to do.
    """
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    path = root / LOCK_NAME
    me = {"pid": os.getpid(), "host": socket.gethostname(),
          "started": datetime.now(timezone.utc).isoformat(timespec="seconds"),
          "command": " ".join(sys.argv)}
    # the lock appears with its owner already written (a hard link of a written file): a
    # Ctrl-C between creating and writing it would otherwise leave an empty lock that keeps
    # the folder shut for 30 s
    tmp = root / f"{LOCK_NAME}.{me['pid']}"
    tmp.write_text(json.dumps(me))
    try:
        for _ in range(3):
            try:
                _create_lock(tmp, path, me)
            except FileExistsError:
                owner = _lock_owner(path)
                if _is_stale(owner, path):
                    path.unlink(missing_ok=True)
                    continue
                who = (f"pid {owner.get('pid')} on {owner.get('host')}, since "
                       f"{owner.get('started')}: {owner.get('command')}") if owner else \
                    "a process starting up"
                raise FolderLocked(
                    f"{root} is in use by another campaign ({who}); wait for it to finish or "
                    f"use another --out folder (if that process is gone, delete {path})"
                ) from None
            break
        else:  # pragma: no cover - three stale locks in a row
            raise FolderLocked(f"{root}: could not take {path}")
    finally:
        tmp.unlink(missing_ok=True)
    try:
        yield path
    finally:
        if (_lock_owner(path) or {}).get("pid") == me["pid"]:
            path.unlink(missing_ok=True)


__all__ = ["CampaignFolder", "DOCUMENT_SUFFIX", "FolderLocked", "LOCK_NAME", "RECORD_SUFFIX",
           "RunStatus", "SpecMismatch", "folder_lock"]
