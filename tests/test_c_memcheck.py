"""Runs tests/c/memcheck.sh: the C tests (with DrillString's full reference run) and the dlopen
driver over the shipped linux64 binaries of both FMUs under valgrind memcheck; zero findings
(errors and leaks) are required. The ASan + UBSan runs are in test_c_core.py."""

import re
import shutil
import subprocess

import dropin


def test_c_tests_and_shipped_binaries_under_valgrind_have_zero_findings():
    if shutil.which("valgrind") is None:
        dropin.missing_tool("valgrind")
    proc = subprocess.run(["bash", str(dropin.ROOT / "tests" / "c" / "memcheck.sh")],
                          cwd=dropin.ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, timeout=1500)
    assert proc.returncode == 0, proc.stdout[-8000:]
    runs = re.findall(r"== memcheck (\S+): exit code 0, 0 errors", proc.stdout)
    assert runs == ["test_core", "test_observer", "test_fmi", "fmu_driver-DrillString",
                    "fmu_driver-FrictionObserver"], proc.stdout[-8000:]
    assert "== memcheck: 0 findings in all" in proc.stdout
