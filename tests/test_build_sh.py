"""build.sh's set-up guard: it refuses to start installing .venv on a disk that cannot hold it.

The need (build.sh): 7 GB for .venv on the checkout's disk, 4 GB of pip's downloads in
$TMPDIR plus FREE_SPACE_EXTRA_GB (what runs beside); the sum when both are one disk.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MESSAGE = re.compile(r"installing \.venv needs (\d+) GB free in (\S+); (\d+) MB are free")


def need(name: str) -> int:
    """A disk need [GB] as build.sh defines it."""
    return int(re.search(rf"^{name}=(\d+)", (ROOT / "build.sh").read_text(), re.M).group(1))


VENV_GB, TEMP_GB = need("VENV_FREE_GB"), need("PIP_TEMP_FREE_GB")


def run_build(checkout: Path, tmpdir: Path, extra_gb: int) -> tuple[subprocess.CompletedProcess, re.Match]:
    # a copy of build.sh alone: no .venv beside it, so it would create one
    shutil.copy(ROOT / "build.sh", checkout / "build.sh")
    proc = subprocess.run(["bash", "build.sh"], cwd=checkout, capture_output=True, text=True,
                          env={"PATH": "/usr/bin:/bin", "FREE_SPACE_EXTRA_GB": str(extra_gb),
                               "TMPDIR": str(tmpdir)}, timeout=60)
    assert proc.returncode == 1, (proc.stdout, proc.stderr)
    m = MESSAGE.search(proc.stderr)
    assert m, proc.stderr
    assert not (checkout / ".venv").exists()
    assert "creating .venv" not in proc.stdout
    return proc, m


def test_too_little_disk_fails_before_creating_venv(tmp_path):
    free_gb = shutil.disk_usage(tmp_path).free / 2**30
    extra = int(free_gb) + 1  # more than the disk has, whatever it has
    _, m = run_build(tmp_path, tmp_path, extra)
    assert int(m.group(1)) == VENV_GB + TEMP_GB + extra  # one disk: the .venv's and the downloads' needs add
    assert m.group(2) == str(tmp_path)
    assert abs(int(m.group(3)) / 1024 - free_gb) < 1.0  # reports the real free space


def test_separate_tmpdir_is_checked_for_the_downloads_only(tmp_path):
    shm = Path("/dev/shm")
    if not shm.is_dir() or os.stat(shm).st_dev == os.stat(tmp_path).st_dev:
        pytest.skip("needs a $TMPDIR on another filesystem (/dev/shm)")
    tmpdir = shm / f"build-sh-test-{os.getpid()}"
    tmpdir.mkdir()
    try:
        free_gb = shutil.disk_usage(tmpdir).free / 2**30
        extra = int(free_gb) + 1
        _, m = run_build(tmp_path, tmpdir, extra)
        assert int(m.group(1)) == TEMP_GB + extra and m.group(2) == str(tmpdir)
    finally:
        tmpdir.rmdir()
