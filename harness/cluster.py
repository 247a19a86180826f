"""dask.distributed for campaigns: one client/cluster lifecycle, and files shipped to workers.

- :func:`dask_client`: a context manager that yields a ``distributed.Client``: the caller's,
  one connected to a running scheduler, or one on a new :func:`local_cluster`; whatever it
  made it closes.
- :class:`ShippedFile`: a file's bytes, sent with the tasks, so a worker on another machine
  (``--scheduler ADDR``) needs neither the client's paths nor a shared filesystem. On the
  worker, :meth:`ShippedFile.local_path` writes it once per machine into the temporary folder,
  named by its SHA-256, and returns that path.
"""

from __future__ import annotations

import getpass
import hashlib
import os
import sys
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Sequence

from .record import atomic_write_bytes


def _quiet_python() -> Path:
    """The spawned worker processes' interpreter while a local cluster runs: a shell script
    (in :data:`SHIPPED_DIR`, one per interpreter) that ignores SIGINT and runs this Python."""
    text = (f"#!/bin/sh\n# written by harness/cluster.py\ntrap '' INT\n"
            f"exec '{sys.executable}' \"$@\"\n")
    path = SHIPPED_DIR / f"python-ignoring-sigint-{hashlib.sha256(text.encode()).hexdigest()[:12]}"
    if not path.is_file() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, lambda f: f.write(text.encode()))
        path.chmod(0o755)
    return path


@contextmanager
def _workers_ignore_sigint() -> Iterator[None]:
    """While the block runs, processes started by multiprocessing's spawn (dask's worker
    processes, now or as a restart) ignore SIGINT: the terminal's Ctrl-C reaches the whole
    process group, and each worker would print a KeyboardInterrupt traceback; they exit with
    this process instead. A disposition of SIG_IGN survives exec, and Python then installs no
    KeyboardInterrupt handler of its own."""
    import multiprocessing.spawn as spawn

    if os.name != "posix":
        yield
        return
    before = spawn.get_executable()
    spawn.set_executable(str(_quiet_python()))
    try:
        yield
    finally:
        spawn.set_executable(before)


def _start_quiet_resource_tracker() -> None:
    """Start multiprocessing's resource tracker (if it is not running yet) without a stderr.

    The tracker outlives this process by a moment and unlinks the named semaphores its
    clients left, warning about each on its stderr. After Ctrl-C, workers are killed before
    they unregister theirs, so it printed "leaked semaphore objects" lines after the one line
    the command line promises (1 try in 10 in tests/test_interrupt.py). It still cleans up;
    it just says nothing: it is started with fd 2 on the null device (it inherits fds 0-2),
    this process's own fd 2 put back at once."""
    from multiprocessing import resource_tracker

    sys.stderr.flush()
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        resource_tracker.ensure_running()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


def local_cluster(workers: int | None = None) -> Any:
    """A dask LocalCluster for campaigns: ``workers`` single-threaded worker processes (default
    one per core), no dashboard, and the workers' statistical profiler off (it samples every
    10 ms, costs about 3% of a worker's CPU, and nothing reads it without a dashboard).
    The cluster's scheduler runs in this process; its workers ignore SIGINT only while they
    start (a restart later is :func:`dask_client`'s to protect)."""
    import dask
    from distributed import LocalCluster

    n = workers if workers is not None else (os.cpu_count() or 1)
    _start_quiet_resource_tracker()
    with dask.config.set({"distributed.worker.profile.enabled": False}), _workers_ignore_sigint():
        # no dashboard; the scheduler's HTTP endpoints on a free port (not 8787, which another
        # cluster on the machine may hold)
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                            dashboard_address=None,
                            scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"})


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None,
                client: Any = None) -> Iterator[Any]:
    """A ``distributed.Client`` for the duration of a ``with`` block.

    Parameters
    ----------
    workers : int, optional
        Worker processes of a new local cluster (default one per core).
    scheduler : str, optional
        Address of a running scheduler (e.g. ``tcp://10.0.0.5:8786``) instead.
    client : distributed.Client, optional
        Use this one; it (and its cluster) stays open afterwards.
    """
    if client is not None:
        yield client
        return
    from distributed import Client

    with _workers_ignore_sigint():  # the cluster's workers and their restarts
        cluster = None if scheduler else local_cluster(workers)
        own = Client(scheduler) if scheduler else Client(cluster)
        try:
            yield own
        except KeyboardInterrupt:
            # leave at once: a graceful close waits for the running tasks; the workers
            # (ignoring SIGINT) exit with this process
            cluster = own = None
            raise
        finally:
            if own is not None:
                own.close()
            if cluster is not None:
                cluster.close()


@dataclass(frozen=True)
class ComputeOptions:
    """Where and how a job runs its work: built once (the command line, from its flags) and
    handed to every campaign and study.

    Attributes
    ----------
    workers : int, optional
        Worker processes of a local dask cluster (default one per core); 0: serial, in this
        process.
    scheduler : str, optional
        Address of a running dask scheduler (e.g. ``tcp://10.0.0.5:8786``) instead.
    progress : bool
        Show progress bars.
    retry_failed : bool
        Re-run runs recorded as failed (by default they count as done).
    force : bool
        Continue in an output folder made with other settings.
    batch_size : int, optional
        Parameter points per dask task (default: automatic).
    """

    workers: int | None = None
    scheduler: str | None = None
    progress: bool = True
    retry_failed: bool = False
    force: bool = False
    batch_size: int | None = None

    def __post_init__(self) -> None:
        if self.workers is not None and self.workers < 0:
            raise ValueError(f"workers = {self.workers}: a whole number >= 0 (0: serial)")
        if self.workers is not None and self.scheduler is not None:
            raise ValueError(f"workers = {self.workers} and scheduler = {self.scheduler!r}: "
                             "give one (the scheduler's workers do the work)")
        if self.batch_size is not None and self.batch_size < 1:
            raise ValueError(f"batch_size = {self.batch_size}: a whole number >= 1")

    @property
    def serial(self) -> bool:
        """Runs in this process, without dask."""
        return self.workers == 0

    @contextmanager
    def client(self, client: Any = None) -> Iterator[Any]:
        """The dask client for a ``with`` block (``client`` if given; None when serial)."""
        if self.serial and client is None:
            yield None
            return
        with dask_client(self.workers, self.scheduler, client) as c:
            yield c


#: Where workers keep shipped files (one copy per machine, user and content).
SHIPPED_DIR = Path(tempfile.gettempdir()) / f"drillstring-friction-shipped-{getpass.getuser()}"


@dataclass(frozen=True)
class ShippedFile:
    """A file's content, for a worker that may not see the client's filesystem.

    Attributes
    ----------
    name : str
        The file's name (kept on the worker: an FMU's name, a model's stem and suffix).
    sha256 : str
        Hex digest of ``data``.
    data : bytes
        The content.
    """

    name: str
    sha256: str
    data: bytes = field(repr=False)

    @classmethod
    def read(cls, path: str | os.PathLike) -> "ShippedFile":
        """The file at ``path`` (on the client)."""
        p = Path(path)
        data = p.read_bytes()
        return cls(p.name, hashlib.sha256(data).hexdigest(), data)

    def local_path(self, group: str | None = None) -> Path:
        """This file on this machine: written once under :data:`SHIPPED_DIR` and reused.

        ``group`` puts files that must sit side by side (a model's .npz and .json) into one
        folder; by default the folder is named by this file's digest.
        """
        folder = SHIPPED_DIR / (group or self.sha256[:32])
        path = folder / self.name
        if not path.is_file() or path.stat().st_size != len(self.data):
            folder.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(path, lambda f: f.write(self.data))
        return path


def ship_together(paths: Sequence[str | os.PathLike]) -> tuple[ShippedFile, ...]:
    """Files that must stay side by side on the worker (see :func:`local_group`)."""
    return tuple(ShippedFile.read(p) for p in paths)


def local_group(files: Sequence[ShippedFile]) -> Path:
    """Write files shipped by :func:`ship_together` into one folder; return the folder."""
    group = hashlib.sha256("".join(f.sha256 for f in files).encode()).hexdigest()[:32]
    for f in files:
        f.local_path(group)
    return SHIPPED_DIR / group


# ---- worker assets ----------------------------------------------------------------------------
@contextmanager
def installed_assets(client: Any, key: str, assets: Any) -> Iterator[str]:
    """Put ``assets`` (any picklable object: a campaign's FMU, its processor) into every present
    and future worker process of ``client`` under ``key`` for the ``with`` block; tasks carry
    only the key and read them with :func:`worker_assets`.

    Why not task arguments or ``scatter``: data a task receives that way lives on one worker and
    is lost with it (a crash in the FMU kills the worker); a worker plugin is installed again
    on the worker that replaces it.
    """
    from .worker_assets import WorkerAssets

    name = f"drillstring-assets-{key}"
    client.register_plugin(WorkerAssets(key, assets), name=name)
    try:
        yield key
    except KeyboardInterrupt:
        raise  # leave at once (see dask_client): no call to the scheduler on the way out
    except BaseException:
        _unregister(client, name)
        raise
    else:
        _unregister(client, name)


def _unregister(client: Any, name: str) -> None:
    try:
        client.unregister_worker_plugin(name)
    except Exception:  # the cluster is gone (closed or lost): nothing left to remove
        pass


def worker_assets(key: str) -> Any:
    """The assets :func:`installed_assets` put into this worker process under ``key``."""
    from .worker_assets import installed

    return installed(key)


__all__ = ["ComputeOptions", "SHIPPED_DIR", "ShippedFile", "dask_client", "installed_assets", "local_cluster",
           "local_group", "ship_together", "worker_assets"]
