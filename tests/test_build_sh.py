"""build.sh's set-up guard: it refuses to start installing .venv on a disk that cannot hold it."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_too_little_disk_fails_before_creating_venv(tmp_path):
    # a copy of build.sh alone: no .venv beside it, so it would create one
    shutil.copy(ROOT / "build.sh", tmp_path / "build.sh")
    free_gb = shutil.disk_usage(tmp_path).free / 2**30
    extra = int(free_gb) + 1  # more than the disk has, whatever it has
    proc = subprocess.run(["bash", "build.sh"], cwd=tmp_path, capture_output=True, text=True,
                          env={"PATH": "/usr/bin:/bin", "FREE_SPACE_EXTRA_GB": str(extra),
                               "TMPDIR": str(tmp_path)}, timeout=60)
    assert proc.returncode == 1, (proc.stdout, proc.stderr)
    m = re.search(r"installing \.venv needs (\d+) GB free in (\S+); (\d+) MB are free",
                  proc.stderr)
    assert m, proc.stderr
    need = int(m.group(1))
    assert need > extra  # the .venv's own need is added to the extra
    assert abs(int(m.group(3)) / 1024 - free_gb) < 1.0  # reports the real free space
    assert not (tmp_path / ".venv").exists()
    assert "creating .venv" not in proc.stdout
