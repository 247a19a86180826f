"""No failure of the compute cluster costs a run, and one folder takes one campaign at a time.

- The scheduler is killed (SIGKILL) in the middle of a campaign run from the command line on a
  real ``dask scheduler`` with two ``dask worker`` processes: the command ends with status 3,
  records no run as failed, and the same command on a new cluster finishes every run; the
  records equal those of a serial run.
- A second campaign into a folder in use is refused with the owner's pid; a stale lock (its
  process gone) is taken over.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from harness.campaign import CampaignSpec, run_campaign
from harness.campaign_folder import CampaignFolder, FolderLocked, folder_lock

ROOT = Path(__file__).resolve().parent.parent
DASK = Path(sys.executable).with_name("dask")
ENV = {**os.environ, "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False",
       # the client gives up on a dead scheduler after this, not after the default 30 s
       "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "5s"}


def _spec(path: Path, n: int, stop_time: float) -> Path:
    path.write_text(json.dumps({
        "name": "reliability", "fixed": {"nCells": 600},
        "random": {"n": n, "seed": 3, "ranges": {"mu_s": [0.3, 0.45], "f_rat": [0.5, 0.8]}},
        "stop_time": stop_time}))
    return path


def _cli(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "harness", *args], cwd=ROOT, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


class Cluster:
    """``dask scheduler`` and ``dask worker --nworkers 2`` on localhost."""

    def __init__(self, folder: Path):
        self.file = folder / f"scheduler-{time.time_ns()}.json"
        self.scheduler = subprocess.Popen(
            [str(DASK), "scheduler", "--scheduler-file", str(self.file), "--port", "0",
             "--no-dashboard", "--host", "127.0.0.1"], env=ENV,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for _ in range(300):
            if self.file.exists() and self.file.stat().st_size:
                break
            time.sleep(0.1)
        self.address = json.loads(self.file.read_text())["address"]
        self.workers = subprocess.Popen(
            [str(DASK), "worker", "--scheduler-file", str(self.file), "--nworkers", "2",
             "--nthreads", "1", "--no-dashboard", "--local-directory", str(folder)],
            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        from distributed import Client

        with Client(self.address, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)

    def kill_scheduler(self) -> None:
        self.scheduler.send_signal(signal.SIGKILL)
        self.scheduler.wait(timeout=30)

    def close(self) -> None:
        for p in (self.workers, self.scheduler):
            if p.poll() is None:
                p.terminate()
        for p in (self.workers, self.scheduler):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_killing_the_scheduler_loses_no_run(tmp_path):
    spec = _spec(tmp_path / "spec.json", 40, 60.0)
    out = tmp_path / "out"
    scratch = Path(tempfile.mkdtemp(prefix="reliability-"))
    first = Cluster(scratch)
    try:
        proc = _cli("campaign", str(spec), "--out", str(out), "--scheduler", first.address,
                    "--batch-size", "1", "--no-progress")
        deadline = time.time() + 240
        while len(list((out / "runs").glob("*.npz"))) < 4 and time.time() < deadline:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.1)
        first.kill_scheduler()
        stdout, stderr = proc.communicate(timeout=180)
    finally:
        first.close()
    done_before = len(list((out / "runs").glob("*.npz")))
    assert proc.returncode == 3, (stdout, stderr)
    assert "the compute cluster was lost" in stdout and "stay pending" in stdout, stdout
    assert list((out / "failed").glob("*.json")) == []  # nothing recorded as failed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_failed"] == 0 and summary["n_pending"] == 40 - done_before > 0
    assert summary["lost_runs"] > 0

    second = Cluster(scratch)
    try:
        again = _cli("campaign", str(spec), "--out", str(out), "--scheduler", second.address,
                     "--no-progress")
        stdout, stderr = again.communicate(timeout=600)
    finally:
        second.close()
    assert again.returncode == 0, (stdout, stderr)
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["n_done"], summary["n_failed"], summary["n_pending"]) == (40, 0, 0)
    assert summary["skipped"] == done_before
    # the resumed folder holds what an uninterrupted serial run gives, run for run
    ref = run_campaign(CampaignSpec.load(spec), tmp_path / "serial", serial=True, progress=False)
    assert ref.n_done == 40
    for (a, _), (b, _) in zip(CampaignFolder(out).records(),
                              CampaignFolder(tmp_path / "serial").records()):
        assert np.array_equal(a.tau_m, b.tau_m) and a.start_values == b.start_values


def test_a_second_campaign_into_a_folder_in_use_is_refused(tmp_path):
    # the first campaign must outlast the second's start-up (about 1 s): 30 records of 1200 s
    # take about 10 s here, where 30 of 120 s (2 s) had finished first once the plant got faster
    spec = _spec(tmp_path / "spec.json", 30, 1200.0)
    out = tmp_path / "out"
    first = _cli("campaign", str(spec), "--out", str(out), "--workers", "0", "--no-progress")
    try:
        deadline = time.time() + 120
        while not (out / ".lock").exists() and time.time() < deadline:
            time.sleep(0.05)
        owner = json.loads((out / ".lock").read_text())
        assert owner["pid"] == first.pid
        second = _cli("campaign", str(spec), "--out", str(out), "--workers", "0", "--no-progress")
        stdout, stderr = second.communicate(timeout=120)
        assert second.returncode == 2 and stdout == "", (stdout, stderr)
        assert stderr.count("\n") == 1 and f"is in use by another campaign (pid {first.pid}" in stderr
        assert first.poll() is None  # the first was still running when the second was refused
        stdout, stderr = first.communicate(timeout=600)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 0, stderr
    assert not (out / ".lock").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["n_done"], summary["n_failed"]) == (30, 0)


def test_a_stale_lock_is_taken_over_and_a_live_one_is_not(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / ".lock").write_text(json.dumps({"pid": dead.pid, "host": os.uname().nodename,
                                                "started": "earlier", "command": "gone"}))
    with folder_lock(tmp_path):
        assert json.loads((tmp_path / ".lock").read_text())["pid"] == os.getpid()
        with pytest.raises(FolderLocked, match=rf"in use by another campaign \(pid {os.getpid()}"):
            with folder_lock(tmp_path):
                pass
    assert not (tmp_path / ".lock").exists()
    # another machine's lock cannot be checked: it is respected
    (tmp_path / ".lock").write_text(json.dumps({"pid": 1, "host": "elsewhere",
                                                "started": "now", "command": "x"}))
    with pytest.raises(FolderLocked, match="pid 1 on elsewhere"):
        with folder_lock(tmp_path):
            pass


def test_a_ctrl_c_while_the_lock_is_taken_never_leaves_it_empty(tmp_path, monkeypatch):
    """The lock appears with its owner written (a Ctrl-C between creating an empty lock and
    writing it kept the folder shut for 30 s: the 'process starting up' refusal). Interrupted
    right after it appears, it names this process, which a later campaign finds gone."""
    seen = []
    real_link = os.link

    def link_then_interrupt(src, dst):
        real_link(src, dst)
        seen.append(json.loads(Path(dst).read_text())["pid"])
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "link", link_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        with folder_lock(tmp_path):
            pass
    assert seen == [os.getpid()]
    assert json.loads((tmp_path / ".lock").read_text())["pid"] == os.getpid()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".lock"]  # no written copy left
