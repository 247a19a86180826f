"""Runs the C tests (tests/c/run.sh): unit tests of the solver core and the FMI-level driver
test, both built with AddressSanitizer + UndefinedBehaviorSanitizer. Needs ./build.sh first
(build/gen and .venv), which `./build.sh test` does."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RUN_SH = ROOT / "tests" / "c" / "run.sh"


def _compiler():
    return shutil.which(os.environ.get("CC", "cc"))


@pytest.mark.skipif(_compiler() is None, reason="no C compiler (cc or $CC) on PATH")
def test_c_core_and_fmi_under_sanitizers():
    if not (ROOT / "build" / "gen" / "DrillString_vars.h").exists():
        pytest.fail("build/gen/DrillString_vars.h is missing: run ./build.sh first")
    proc = subprocess.run(
        ["bash", str(RUN_SH)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=600,
    )
    out = proc.stdout
    failed = [line for line in out.splitlines() if line.startswith("FAIL")]
    assert proc.returncode == 0, (
        f"tests/c/run.sh exited with {proc.returncode}; "
        f"{len(failed)} failing checks:\n" + "\n".join(failed) + "\n\n--- full output ---\n" + out
    )
