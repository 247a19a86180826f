"""Ctrl-C on a campaign: it stops within 2 s with one line and no traceback, every time, and a
re-run resumes (issue 28).

A terminal's Ctrl-C sends SIGINT to the whole foreground process group: the command and its
dask worker processes. Each try here starts ``python -m harness campaign`` in a process group
of its own, sends SIGINT to the group at another moment (while the command starts, while the
cluster starts, after the 1st, 3rd ... new run is written) and checks: exit status 130 within 2 s, stderr exactly
``error: interrupted...`` (one line, no "Traceback", nothing from the workers or from
multiprocessing's resource tracker), no worker process left behind. Then the same command
runs to the end: every run done, none of those already written run again.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TRIES = 10
#: When each try sends its SIGINT: seconds after the start (the command's imports, the local
#: cluster starting), or, as ("runs", k), once k more runs are written (runs coming in).
MOMENTS: list[float | tuple[str, int]] = [1.0, 2.0, 3.0, 4.0, ("runs", 1), ("runs", 2),
                                          ("runs", 3), ("runs", 5), ("runs", 8), ("runs", 12)]
#: Runs of the campaign: more than the tries can finish.
RUNS = 480


def _spec(tmp_path: Path) -> Path:
    """A campaign long enough that no try finishes it: :data:`RUNS` runs of 40 s on a coarse
    grid."""
    spec = {"name": "ctrl-c", "fixed": {"nCells": 200},
            "grid": {"mu_s": [round(0.3 + 0.0005 * i, 5) for i in range(RUNS)]},
            "stop_time": 40.0}
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def _command(spec: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "harness", "campaign", str(spec), "--out", str(out),
            "--workers", "2", "--no-progress"]


def _written(out: Path) -> int:
    runs = out / "runs"
    return len(list(runs.glob("*.npz"))) if runs.is_dir() else 0


def _wait(moment: float | tuple[str, int], out: Path, proc: subprocess.Popen) -> None:
    """Until the moment of a try (module docstring); at most 120 s for runs to come in."""
    if not isinstance(moment, tuple):
        time.sleep(moment)
        return
    target, give_up = _written(out) + moment[1], time.monotonic() + 120.0
    while _written(out) < target and proc.poll() is None and time.monotonic() < give_up:
        time.sleep(0.02)


def _interrupt(spec: Path, out: Path,
               moment: float | tuple[str, int]) -> tuple[int, float, str, str, int]:
    """(exit status, seconds from SIGINT to exit, stdout, stderr, processes of the group
    still alive 1 s later) of one try."""
    proc = subprocess.Popen(_command(spec, out), cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    _wait(moment, out, proc)
    sent = time.monotonic()
    if proc.poll() is not None:  # ended before the SIGINT: say how, the try fails
        stdout, stderr = proc.communicate()
        return proc.returncode, 0.0, stdout, "ended before the SIGINT: " + stderr, 0
    os.killpg(proc.pid, signal.SIGINT)
    try:
        stdout, stderr = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        stdout, stderr = proc.communicate()
    took = time.monotonic() - sent
    time.sleep(1.0)
    return proc.returncode, took, stdout, stderr, _alive_in_group(proc.pid)


def _alive_in_group(pgid: int) -> int:
    """Processes of process group ``pgid`` still running (zombies, dead and waiting for
    their reaper, do not count)."""
    n = 0
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        n += fields[0] != "Z" and int(fields[2]) == pgid
    return n


@pytest.mark.slow
@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a process group is POSIX")
def test_ctrl_c_stops_a_campaign_every_time_and_a_rerun_resumes(tmp_path):
    spec, out = _spec(tmp_path), tmp_path / "out"
    bad, done_before = [], 0
    for k, moment in enumerate(MOMENTS[:TRIES]):
        status, took, stdout, stderr, left = _interrupt(spec, out, moment)
        lines = stderr.strip().splitlines()
        ok = (status == 130 and took < 2.0 and len(lines) == 1
              and lines[0].startswith("error: interrupted") and "Traceback" not in stderr
              and left == 0)
        if not ok:
            bad.append(f"try {k} (SIGINT at {moment}): status {status}, {took:.2f} s, "
                       f"{left} processes left, stderr {stderr[-1500:]!r}")
        now = _written(out)
        assert now >= done_before  # a try never loses what an earlier one wrote
        done_before = now
    assert bad == [], "\n".join(bad)
    assert 0 < done_before < RUNS, done_before  # the tries did some of the work, not all
    final = subprocess.run(_command(spec, out), cwd=ROOT, capture_output=True, text=True,
                           timeout=600)
    assert final.returncode == 0, final.stderr[-2000:]
    assert f"{RUNS} runs: {RUNS} done, 0 failed, 0 pending" in final.stdout, final.stdout
    # the re-run ran only what the tries had not written
    assert f"{RUNS - done_before} ok, 0 failed, {done_before} already there" in final.stdout


@pytest.mark.skipif(os.name != "posix", reason="named semaphores and fds are POSIX")
def test_the_resource_tracker_cleans_up_after_killed_workers_without_a_word():
    """A killed worker leaves its named semaphore registered: Python's own tracker then warns
    after the command's last line; the cluster's tracker (started with its stderr on the null
    device) says nothing, and still unlinks the semaphore."""
    def run(mode: str) -> str:
        before = set(os.listdir("/dev/shm")) if os.path.isdir("/dev/shm") else set()
        res = subprocess.run([sys.executable, str(ROOT / "tests" / "tracker_worker.py"), mode],
                             capture_output=True, text=True, timeout=120)
        time.sleep(1.0)  # the tracker outlives the process by a moment
        after = set(os.listdir("/dev/shm")) if os.path.isdir("/dev/shm") else set()
        assert not {n for n in after - before if n.startswith("sem.mp")}, mode
        return res.stderr

    assert "leaked semaphore" in run("plain")  # what the Ctrl-C test saw in 1 try of 10
    assert run("quiet").strip() == "parent done"
