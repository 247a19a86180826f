"""Campaigns: many FMU runs from a declarative spec, on dask.distributed or serially.

A :class:`CampaignSpec` (a JSON or TOML file) names the runs: fixed start values, a parameter
grid (full factorial) and/or random sampling from ranges, noise settings, noise seeds, record
length and sample rate. :func:`run_campaign` runs them and writes, in the output folder::

    DIR/spec.json             the spec (canonical JSON), saved before the first run
    DIR/runs/<id>.npz         one file per finished run: Record + GroundTruth (harness.record format)
    DIR/failed/<id>.json      one file per failed run: its parameters and the error message
    DIR/summary.json          counts, rate, FMU GUID, project version, the list of failures

Each run has a stable id ``<index>-<hash>``: its position in the spec's run list and a hash of
everything that determines its result (start values, sampled point, seed, noise, length, rate).
A finished run is written (to a temporary name, then renamed) as soon as the client receives it;
running the same spec into the same folder again skips the runs already there. The folder's
layout and states (done, failed, pending) are :class:`harness.campaign_folder.CampaignFolder`'s.

With a ``process`` function (:class:`RunProcessor`), each worker hands the run's noise-free
record to it instead of returning the record, and the JSON document it returns is the run's
result, written to ``DIR/runs/<id>.json`` (the comparison, :mod:`workflows.compare`, estimates
on the workers this way and keeps only the estimates). Everything else (batches, resume, failures, progress) is
the same.

Workers: a LocalCluster with one single-threaded worker process per core by default, or an
existing scheduler (:func:`harness.cluster.dask_client`). The FMU and the processor are sent to
the workers with the tasks (:class:`harness.cluster.ShippedFile`), so workers on other machines
need the project installed but not the client's files. Each worker process loads the FMU once
(:func:`harness.fmu.get_runner`) and loops over its runs (reset, set start values, simulate). Runs go to workers in small
batches; runs that share a parameter point (several noise seeds) share one simulation.
"""

from __future__ import annotations

import _thread
import itertools
import math
import os
import shutil
import signal
import threading
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Protocol, Sequence

from .campaign_folder import (DOCUMENT_SUFFIX, RECORD_SUFFIX, CampaignFolder, FolderLocked,
                              SpecMismatch, folder_lock)
from .campaign_spec import F_RAT, CampaignSpec, CampaignSpecError, RandomSampling, RunSpec
from .campaign_wells import ensure_survey
from .cluster import (ComputeOptions, ShippedFile, dask_client, installed_assets, local_cluster,
                      worker_assets)
from .fmu import (FmuError, check_fmi2, discard_runner, enumeration_items, get_runner,
                  read_fmu_description, require_variables)
from .record import MEASURED_CHANNELS, PROJECT_VERSION, TRUTH_CHANNELS, GroundTruth, Record
from .simulation import simulate_with_truth

__all__ = [
    "F_RAT", "Campaign", "CampaignFolder", "CampaignSpec", "CampaignSpecError", "CampaignSummary",
    "RandomSampling",
    "FolderLocked", "RunProcessor", "RunResult", "RunSpec", "SpecMismatch", "execute_runs",
    "local_cluster",
    "make_batches", "run_campaign",
]


class RunProcessor(Protocol):
    """Worker-side work on one run's simulation: ``process(run, record, truth) -> document``.

    ``record`` is the run's noise-free record (the run's campaign metadata in ``record.meta``),
    ``truth`` its ground truth; the processor adds noise itself (``run.noise``, ``run.seed``)
    as it needs. The returned JSON-able dict is written to ``DIR/runs/<id>.json``. An exception
    makes the run a recorded failure. It must be picklable (a module-level function or a
    dataclass instance) to reach dask workers.
    """

    def __call__(self, run: RunSpec, record: Record, truth: GroundTruth) -> dict[str, Any]: ...

# ---- worker side ------------------------------------------------------------------------------
@dataclass
class RunResult:
    """The outcome of one run, as sent back from a worker."""

    id: str
    ok: bool
    record: Record | None = None
    truth: GroundTruth | None = None
    error: str | None = None
    error_type: str | None = None
    fmu_messages: list[str] = field(default_factory=list)
    traceback: str | None = None
    elapsed: float = 0.0
    worker_pid: int = 0
    payload: dict[str, Any] | None = None


# The last noise-free simulation of this process: the next batch of the same point (its other
# noise seeds) reuses it. (key, record, truth)
_LAST_SIMULATION: tuple[str, Record, GroundTruth] | None = None


def _simulation(fmu_path: str, run: RunSpec) -> tuple[Record, GroundTruth]:
    global _LAST_SIMULATION
    key = fmu_path + "\n" + run.simulation_key
    if _LAST_SIMULATION is not None and _LAST_SIMULATION[0] == key:
        return _LAST_SIMULATION[1], _LAST_SIMULATION[2]
    _LAST_SIMULATION = None
    ensure_survey(run.start_values, run.survey_text)
    rec, truth = simulate_with_truth(run.start_values, run.stop_time, run.sample_rate,
                                     fmu=get_runner(fmu_path), tau_surface=run.tau_surface)
    _LAST_SIMULATION = (key, rec, truth)
    return rec, truth


def execute_runs(fmu: str | ShippedFile, runs: Sequence[RunSpec],
                 process: RunProcessor | None = None) -> list[RunResult]:
    """Run a batch in this process (a dask worker, or the client in serial mode).

    ``fmu`` is the FMU's path, or its content shipped from the client (written once into this
    machine's temporary folder). The process's cached runner is used (the FMU is loaded once
    per process); runs of the same
    parameter point share one simulation (also across consecutive batches in one process).
    With ``process``, the noise-free record goes to it and its document is the result
    (``RunResult.payload``; no record is returned). An exception in one run is caught and
    returned as a failed :class:`RunResult`; the batch goes on.
    """
    fmu_path = str(fmu.local_path()) if isinstance(fmu, ShippedFile) else fmu
    results: list[RunResult] = []
    for run in runs:
        t0 = time.perf_counter()
        try:
            rec, truth = _simulation(fmu_path, run)
            meta = {"campaign": run.campaign, "run_id": run.id, "index": run.index,
                    "point": run.point, **({"well": run.well} if run.well is not None else {})}
            if process is not None:
                payload = process(run, replace(rec, meta={**rec.meta, **meta}), truth)
                results.append(RunResult(run.id, True, payload=payload,
                                         elapsed=time.perf_counter() - t0,
                                         worker_pid=os.getpid()))
                continue
            if run.noise is not None and run.seed is not None:
                noisy = run.noise.apply(rec, run.seed)
                truth = GroundTruth(truth.time, truth.omega_bit, truth.min_omega,
                                    truth.stuck_fraction,
                                    clean={c: rec.channel(c) for c in noisy.noise["snr_db"]})
                rec = noisy
            rec = replace(rec, meta={**rec.meta, **meta})
            results.append(RunResult(run.id, True, rec, truth, elapsed=time.perf_counter() - t0,
                                     worker_pid=os.getpid()))
        except Exception as exc:  # a failing run is recorded; the batch goes on
            results.append(RunResult(
                run.id, False, error=str(exc), error_type=type(exc).__name__,
                fmu_messages=list(getattr(exc, "messages", [])),
                traceback=None if isinstance(exc, FmuError) else traceback.format_exc(),
                elapsed=time.perf_counter() - t0, worker_pid=os.getpid(),
            ))
            if isinstance(exc, FmuError):
                discard_runner(fmu_path)  # a fresh instance for the next run, whatever state this left
    return results


def execute_shipped_runs(key: str, runs: Sequence[RunSpec]) -> list[RunResult]:
    """:func:`execute_runs` on a dask worker, with the FMU and processor a campaign installed
    under ``key`` (:func:`harness.cluster.installed_assets`)."""
    fmu, process = worker_assets(key)
    return execute_runs(fmu, runs, process)


def make_batches(runs: Sequence[RunSpec], batch_size: int, seeds_per_batch: int = 32) -> list[list[RunSpec]]:
    """Group runs for the workers: up to ``batch_size`` distinct points per batch; the runs of
    one point (its seeds) stay together, up to ``seeds_per_batch`` per batch."""
    groups: list[list[RunSpec]] = []
    for _, grp in itertools.groupby(runs, key=lambda r: r.simulation_key):
        g = list(grp)
        groups.extend(g[i:i + seeds_per_batch] for i in range(0, len(g), seeds_per_batch))
    batches: list[list[RunSpec]] = []
    current: list[RunSpec] = []
    for g in groups:
        if len(g) > 1:
            batches.append(g)
            continue
        current.extend(g)
        if len(current) >= batch_size:
            batches.append(current)
            current = []
    if current:
        batches.append(current)
    return batches


# ---- client side ------------------------------------------------------------------------------
@dataclass
class CampaignSummary:
    """Counts over the whole campaign and over this session, and the failures."""

    name: str
    out_dir: Path
    n_runs: int
    n_done: int
    n_failed: int
    n_pending: int
    session_ok: int
    session_failed: int
    skipped: int
    elapsed: float
    runs_per_minute: float
    workers: int
    fmu: str
    fmu_guid: str
    version: str | None
    failures: list[dict[str, Any]]
    #: runs of this session lost with the cluster (still pending), and why
    lost_runs: int = 0
    cluster_lost: str | None = None

    def to_dict(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d["out_dir"] = str(self.out_dir)
        return d


def _result_suffix(process: RunProcessor | None) -> str:
    return RECORD_SUFFIX if process is None else DOCUMENT_SUFFIX


def _failure_doc(run: RunSpec, res: RunResult) -> dict[str, Any]:
    return {**run.describe(), "error": res.error, "error_type": res.error_type,
            "fmu_messages": res.fmu_messages, "traceback": res.traceback,
            "elapsed": res.elapsed, "worker_pid": res.worker_pid}


class _Progress:
    def __init__(self, total: int, name: str, enabled: bool):
        self.ok = 0
        self.failed = 0
        self.t0 = time.perf_counter()
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=name, unit="run", dynamic_ncols=True)

    def update(self, ok: bool) -> None:
        if ok:
            self.ok += 1
        else:
            self.failed += 1
        if self.bar is not None:
            minutes = (time.perf_counter() - self.t0) / 60.0
            rate = (self.ok + self.failed) / minutes if minutes > 0 else 0.0
            self.bar.set_postfix_str(f"done {self.ok}, failed {self.failed}, {rate:.0f} runs/min",
                                     refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_campaign(
    spec: CampaignSpec | str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    serial: bool = False,
    progress: bool = True,
    max_runs: int | None = None,
    retry_failed: bool = False,
    force: bool = False,
    batch_size: int | None = None,
    on_result: Callable[[RunResult], None] | None = None,
    process: RunProcessor | None = None,
    seeds_per_batch: int = 32,
    compute: ComputeOptions | None = None,
) -> CampaignSummary:
    """Run a campaign into ``out_dir``; resume what a previous call left undone.

    Parameters
    ----------
    spec : CampaignSpec or path
        The campaign (a path is read with :meth:`CampaignSpec.load`).
    out_dir : path
        Output folder (layout in the module docstring).
    compute : ComputeOptions, optional
        Workers, scheduler, progress, retry, force and batch size in one object (what jobs
        pass); the keywords below say the same one by one, for a single call.
    workers : int, optional
        Worker processes of the LocalCluster (default: one per core); 0 means serial.
    scheduler : str, optional
        Address of an existing dask scheduler (e.g. ``tcp://10.0.0.5:8786``) instead of a
        LocalCluster; its workers need this project installed (the FMU and the processor are
        sent to them).
    client : distributed.Client, optional
        Use this client (its cluster is left running).
    serial : bool
        Run in this process, without dask (same code path for the results).
    progress : bool
        Show a tqdm progress bar (runs done, failed, rate).
    max_runs : int, optional
        Run at most this many of the pending runs now (the rest stay pending for a re-run).
    retry_failed : bool
        Also re-run runs recorded as failed (by default they count as done).
    force : bool
        Continue in a folder whose spec.json differs from ``spec`` (runs are matched by id, and
        an id changes whenever its run's content does; the old spec.json is replaced).
    batch_size : int, optional
        Distinct parameter points per task (default: a few, scaled to the work per worker).
    on_result : callable, optional
        Called in the client with each :class:`RunResult` after it is written.
    process : RunProcessor, optional
        Run on the workers on each run's noise-free record; its JSON document is the run's
        result (``runs/<id>.json`` instead of ``runs/<id>.npz``).
    seeds_per_batch : int
        At most this many runs of one parameter point (its noise seeds) per task; smaller
        spreads a point's seeds over the workers when each run costs much more than its
        simulation (a process reuses its last simulation across batches).

    Returns
    -------
    CampaignSummary
        Also written to ``out_dir/summary.json``.
    """
    if compute is None:
        compute = ComputeOptions(workers=0 if serial else workers, scheduler=scheduler,
                                 progress=progress, retry_failed=retry_failed, force=force,
                                 batch_size=batch_size)
    elif (workers, scheduler, serial, progress, retry_failed, force, batch_size) != (
            None, None, False, True, False, False, None):
        raise ValueError("give either compute or the keywords it holds, not both")
    if not isinstance(spec, CampaignSpec):
        spec = CampaignSpec.load(spec)
    # everything is checked before anything is written
    fmu_path = spec.fmu_path()
    if not fmu_path.exists():
        raise FileNotFoundError(f"FMU {fmu_path} does not exist (run ./build.sh?)")
    md = read_fmu_description(fmu_path)
    check_fmi2(md, fmu_path)
    require_variables(md, fmu_path, [*MEASURED_CHANNELS, *TRUTH_CHANNELS],
                      "a campaign of the plant")
    spec.validate(md, enumeration_items(fmu_path, md))
    if process is None:
        check_room(spec, Path(out_dir), max_runs)
    with folder_lock(out_dir):
        folder = CampaignFolder(out_dir)
        folder.prepare()
        folder.claim_spec(spec.to_dict(), force=compute.force)
        return _run_in(folder, spec, fmu_path, md.guid, compute, client=client,
                       max_runs=max_runs, on_result=on_result, process=process,
                       seeds_per_batch=seeds_per_batch)


def check_room(spec: CampaignSpec, out_dir: Path, max_runs: int | None = None) -> None:
    """Refuse a campaign whose pending record files would not fit on the disk of ``out_dir``
    (about :meth:`CampaignSpec.record_bytes` each), before anything is written."""
    done = len(CampaignFolder(out_dir).done_ids(RECORD_SUFFIX)) if out_dir.is_dir() else 0
    pending = max(0, spec.n_runs - done)
    if max_runs is not None:
        pending = min(pending, max_runs)
    each = spec.record_bytes()
    need = pending * each
    where = next(p for p in (out_dir, *out_dir.resolve().parents) if p.exists())
    free = shutil.disk_usage(where).free
    if need > free:
        raise CampaignSpecError(
            f"the {pending} runs to do need about {need / 1e9:.3g} GB ({each / 1e6:.3g} MB "
            f"each: {round(spec.stop_time * spec.sample_rate) + 1} samples), and the disk of "
            f"{where} has {free / 1e9:.3g} GB free: shorten stop_time, lower sample_rate or "
            "run fewer (--limit)")


def _run_in(folder: CampaignFolder, spec: CampaignSpec, fmu_path: Path, guid: str,
            compute: ComputeOptions, *, client: Any, max_runs: int | None,
            on_result: Callable[[RunResult], None] | None, process: RunProcessor | None,
            seeds_per_batch: int) -> CampaignSummary:
    """:func:`run_campaign` in a checked, locked folder."""
    suffix = _result_suffix(process)
    runs = spec.runs()
    by_id = {r.id: r for r in runs}
    state = folder.status([r.id for r in runs], suffix)
    rerun = set(state.pending) | (set(state.failed) if compute.retry_failed else set())
    todo = [r for r in runs if r.id in rerun]
    skipped = len(runs) - len(todo)
    if max_runs is not None:
        todo = todo[:max(0, max_runs)]

    prog = _Progress(len(todo), spec.name, compute.progress and bool(todo))
    t0 = time.perf_counter()

    def handle(res: RunResult) -> None:
        run = by_id[res.id]
        if res.ok and process is not None:
            assert res.payload is not None
            folder.write_document(res.id, res.payload)
        elif res.ok:
            assert res.record is not None
            folder.write_record(res.id, res.record, res.truth)
        else:
            folder.write_failure(run.id, _failure_doc(run, res))
        prog.update(res.ok)
        if on_result is not None:
            on_result(res)

    n_workers = 0
    lost = ClusterLoss()
    try:
        with interrupt_promptly():
            if compute.serial:
                for batch in make_batches(todo, compute.batch_size or 1, seeds_per_batch):
                    for res in execute_runs(str(fmu_path), batch, process):
                        handle(res)
            elif todo:
                n_workers = _run_distributed(
                    todo, str(fmu_path), handle, lost, workers=compute.workers,
                    scheduler=compute.scheduler, client=client, batch_size=compute.batch_size,
                    process=process, seeds_per_batch=seeds_per_batch,
                )
    finally:
        prog.close()
    elapsed = time.perf_counter() - t0

    summary = _summarise(spec, folder, runs, prog, skipped, elapsed, n_workers, fmu_path, guid,
                         suffix)
    summary.lost_runs, summary.cluster_lost = len(lost.ids), lost.reason
    folder.write_summary(summary.to_dict())
    return summary


@contextmanager
def interrupt_promptly() -> Iterator[None]:
    """Ctrl-C (SIGINT) ends the ``with`` block within a second, every time: the first one
    raises KeyboardInterrupt in the main thread as Python's own handler does, and then again
    every 0.5 s until the block is left, since one raised inside a finaliser or a callback of
    the libraries below is only printed and lost. Outside the main thread: no change."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    left = threading.Event()

    def again() -> None:
        while not left.wait(0.5):
            _thread.interrupt_main()

    def on_sigint(signum: int, frame: Any) -> None:
        if not any(t.name == "interrupt again" for t in threading.enumerate()):
            threading.Thread(target=again, name="interrupt again", daemon=True).start()
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        yield
    finally:
        left.set()
        signal.signal(signal.SIGINT, previous)


@dataclass
class ClusterLoss:
    """Runs whose tasks were lost with the cluster (scheduler gone, cancelled): not results,
    not failures; they stay pending. ``reason`` is the first loss's error."""

    ids: list[str] = field(default_factory=list)
    reason: str | None = None

    def add(self, batch: Sequence[RunSpec], exc: BaseException) -> None:
        self.ids.extend(r.id for r in batch)
        if self.reason is None:
            self.reason = f"{type(exc).__name__}: {exc}"


def _lost_with_the_cluster(exc: BaseException) -> bool:
    """Whether a task's exception is a loss of the cluster, not something the run did.

    A task that kills its worker again and again ends in ``KilledWorker`` (the run's doing:
    say, the FMU crashes); a cancelled task, a closed connection or a timeout to the scheduler
    is the infrastructure's.
    """
    from concurrent.futures import CancelledError

    from distributed.comm.core import CommClosedError

    return isinstance(exc, (CancelledError, CommClosedError, TimeoutError, ConnectionError,
                            OSError)) and type(exc).__name__ != "KilledWorker"


def _run_distributed(
    todo: Sequence[RunSpec], fmu_path: str, handle: Callable[[RunResult], None],
    lost: ClusterLoss, *,
    workers: int | None, scheduler: str | None, client: Any, batch_size: int | None,
    process: RunProcessor | None = None, seeds_per_batch: int = 32,
) -> int:
    # the FMU and the processor go to every worker once (and again to a restarted one); the
    # tasks name them by key
    shipped = ShippedFile.read(fmu_path)
    key = f"{shipped.sha256[:16]}-{os.getpid():x}-{time.time_ns():x}"
    with dask_client(workers, scheduler, client) as client, \
            installed_assets(client, key, (shipped, process)):
        n_workers = max(1, len(client.scheduler_info()["workers"]))
        if batch_size is None:
            # a few batches per worker for balance, at most 4 points per task
            batch_size = max(1, min(4, math.ceil(len(todo) / (4 * n_workers))))
        _collect(client, key, make_batches(todo, batch_size, seeds_per_batch), handle, lost)
        return n_workers


def _collect(client: Any, key: str, batches: Sequence[Sequence[RunSpec]],
             handle: Callable[[RunResult], None], lost: ClusterLoss) -> None:
    """Submit the batches and hand every result to ``handle`` as it arrives; batches lost with
    the cluster go to ``lost``."""
    from distributed import as_completed

    futures = {client.submit(execute_shipped_runs, key, b, pure=False): b for b in batches}
    pending = as_completed(list(futures))
    for fut in pending:
        batch = futures.pop(fut)
        try:
            results = fut.result()
        except Exception as exc:
            if _lost_with_the_cluster(exc):
                lost.add(batch, exc)
                continue
            # the task died with its worker (e.g. a crash in the FMU)
            if len(batch) > 1:
                # run the batch's runs one by one, so one bad run does not fail the others
                for r in batch:
                    single = client.submit(execute_shipped_runs, key, [r], pure=False)
                    futures[single] = [r]
                    pending.add(single)
                fut.release()
                continue
            results = [RunResult(r.id, False, error=f"task failed: {exc}",
                                 error_type=type(exc).__name__) for r in batch]
        for res in results:
            handle(res)
        fut.release()


def _summarise(spec: CampaignSpec, folder: CampaignFolder, runs: Sequence[RunSpec],
               prog: _Progress, skipped: int, elapsed: float, n_workers: int, fmu_path: Path,
               guid: str, suffix: str = RECORD_SUFFIX) -> CampaignSummary:
    ids = [r.id for r in runs]
    state = folder.status(ids, suffix)
    failures = [{"id": rid, "error": doc.get("error"), "start_values": doc.get("start_values")}
                for rid, doc in ((rid, folder.failure(rid)) for rid in state.failed)]
    session = prog.ok + prog.failed
    return CampaignSummary(
        name=spec.name, out_dir=folder.root, n_runs=len(ids), n_done=len(state.done),
        n_failed=len(failures), n_pending=len(state.pending), session_ok=prog.ok,
        session_failed=prog.failed, skipped=skipped, elapsed=elapsed,
        runs_per_minute=60.0 * session / elapsed if elapsed > 0 and session else 0.0,
        workers=n_workers, fmu=str(fmu_path), fmu_guid=guid, version=PROJECT_VERSION,
        failures=failures,
    )




class Campaign:
    """A spec bound to its output folder: run it, see what is pending, read its results.

    Example::

        c = Campaign(CampaignSpec.load("ds1.json"), "out/ds1")
        c.run(workers=2)
        for record, truth in c.records():
            ...
    """

    def __init__(self, spec: CampaignSpec | str | os.PathLike, out_dir: str | os.PathLike):
        self.spec = spec if isinstance(spec, CampaignSpec) else CampaignSpec.load(spec)
        self.out_dir = Path(out_dir)
        self.folder = CampaignFolder(self.out_dir)

    def run(self, **kwargs: Any) -> CampaignSummary:
        """:func:`run_campaign` with this spec and folder (same keyword arguments)."""
        return run_campaign(self.spec, self.out_dir, **kwargs)

    def pending(self) -> list[RunSpec]:
        """Runs with neither a result nor a recorded failure."""
        runs = self.spec.runs()
        pending = set(self.folder.status([r.id for r in runs]).pending)
        return [r for r in runs if r.id in pending]

    def failures(self) -> dict[str, dict[str, Any]]:
        """Recorded failures of this spec's runs (without a result): id -> the failure document."""
        return self.folder.failures(r.id for r in self.spec.runs())

    def records(self) -> Iterable[tuple[Record, GroundTruth | None]]:
        """(record, truth) of this spec's finished runs, in id order."""
        return self.folder.records(r.id for r in self.spec.runs())
