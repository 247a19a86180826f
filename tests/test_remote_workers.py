"""Campaigns on a real dask scheduler and two `dask worker` processes that cannot see the
client's files: the FMU (and a processor's files) must reach them with the work.

The test starts ``dask scheduler`` and ``dask worker --nworkers 2`` on localhost. The client's
FMUs are copied into a private folder; where the machine allows a private mount namespace
(``unshare -m``, root), the workers run with an empty tmpfs mounted over that folder, so a
worker that opened the client's path would fail. Without it (no ``unshare``), the workers see
the folder and the test checks the results only.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from harness.campaign import CampaignSpec, run_campaign
from harness.campaign_folder import CampaignFolder
from harness.fmu import default_fmu
from harness.noise import NoiseSpec
from workflows.compare import EstimateRun
from estimators.ml.estimator import CASE_DEPTH_MODEL

DASK = Path(sys.executable).with_name("dask")


def _can_hide_mounts() -> bool:
    try:
        r = subprocess.run(["unshare", "-m", "--propagation", "private", "true"],
                           capture_output=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


@pytest.fixture(scope="module")
def cluster():
    """(scheduler address, private folder the workers cannot see, whether it is hidden)."""
    shared = Path(tempfile.mkdtemp(prefix="remote-workers-"))
    private = Path(tempfile.mkdtemp(prefix="client-only-"))
    for name in ("DrillString", "FrictionObserver"):
        shutil.copy(default_fmu(name), private / f"{name}.fmu")
    sched_file = shared / "scheduler.json"
    procs = []
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False"}
    try:
        procs.append(subprocess.Popen(
            [str(DASK), "scheduler", "--scheduler-file", str(sched_file), "--port", "0",
             "--no-dashboard", "--host", "127.0.0.1"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env))
        for _ in range(300):
            if sched_file.exists() and sched_file.stat().st_size:
                break
            time.sleep(0.1)
        else:
            pytest.fail("dask scheduler did not start")
        worker = [str(DASK), "worker", "--scheduler-file", str(sched_file), "--nworkers", "2",
                  "--nthreads", "1", "--no-dashboard", "--local-directory", str(shared)]
        hidden = _can_hide_mounts()
        if hidden:
            # a private mount namespace in which the client's folder is an empty tmpfs
            worker = ["unshare", "-m", "--propagation", "private", "sh", "-c",
                      f'mount -t tmpfs none "{private}" && exec "$0" "$@"', *worker]
        procs.append(subprocess.Popen(worker, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, env=env, cwd=shared))
        address = json.loads(sched_file.read_text())["address"]
        from distributed import Client

        with Client(address) as c:
            c.wait_for_workers(2, timeout=120)
            if hidden:  # the workers really cannot see it
                assert c.run(os.listdir, str(private)) == {w: [] for w in c.scheduler_info()["workers"]}
        yield address, private, hidden
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
        shutil.rmtree(shared, ignore_errors=True)
        shutil.rmtree(private, ignore_errors=True)


def _spec(fmu: Path) -> CampaignSpec:
    return CampaignSpec(name="remote", fmu=str(fmu), fixed={"nCells": 300},
                        grid={"mu_s": [0.3, 0.36, 0.42], "mu_k": [0.2]}, seeds=[0, 1],
                        noise=NoiseSpec(snr_db=10.0), stop_time=10.0)


def test_campaign_on_remote_workers_equals_serial(cluster, tmp_path):
    address, private, hidden = cluster
    spec = _spec(private / "DrillString.fmu")
    remote = run_campaign(spec, tmp_path / "remote", scheduler=address, progress=False)
    assert (remote.n_done, remote.n_failed, remote.workers) == (6, 0, 2), (remote.failures, hidden)
    serial = run_campaign(spec, tmp_path / "serial", serial=True, progress=False)
    assert serial.n_done == 6
    pairs = zip(CampaignFolder(tmp_path / "remote").records(),
                CampaignFolder(tmp_path / "serial").records())
    for (ra, ta), (rb, tb) in pairs:
        assert np.array_equal(ra.tau_m, rb.tau_m) and np.array_equal(ra.omega_td, rb.omega_td)
        assert np.array_equal(ta.omega_bit, tb.omega_bit)


def test_processor_files_reach_remote_workers(cluster, tmp_path):
    """The comparison's processor brings FrictionObserver.fmu and the ML network along."""
    address, private, hidden = cluster
    spec = CampaignSpec(name="remote-estimates", fmu=str(private / "DrillString.fmu"),
                        fixed={"mu_s": 0.34, "mu_k": 0.187, "nCells": 300}, seeds=[0, 1],
                        noise=NoiseSpec(snr_db=30.0), stop_time=70.0, tau_surface=True)
    proc = EstimateRun.make("1", 70.0, ("observer", "ml"), CASE_DEPTH_MODEL,
                            fmus={"FrictionObserver": private / "FrictionObserver.fmu"})
    s = run_campaign(spec, tmp_path / "est", scheduler=address, progress=False, process=proc,
                     batch_size=1, seeds_per_batch=1)
    assert s.n_done == 2 and s.n_failed == 0, s.failures
    for doc in CampaignFolder(tmp_path / "est").documents():
        for m in ("observer", "ml"):
            e = doc["estimates"][m]
            assert e["ok"], (m, e, hidden)
            if m == "observer":  # ran on the worker; 70 s is too short to identify anything
                assert e["mu_k"] is None and "the record lasts 70 s" in e["reasons"]["mu_k"]
            else:
                assert 0.15 < e["mu_k"] < 0.23, (m, e)
