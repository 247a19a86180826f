"""Runs the soak benchmark (benchmarks/soak.py --check): one simulated hour of the reference
case in one instance; it fails unless memory stays flat, the mean motor torque does not drift
and no output is ever non-finite. The figures it prints are in the README ("Drop-in checks")."""

import subprocess
import sys

import dropin


def test_one_hour_reference_run_memory_flat_no_drift_no_nan():
    proc = subprocess.run([sys.executable, str(dropin.ROOT / "benchmarks" / "soak.py"), "--check"],
                          cwd=dropin.ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, timeout=900)
    print(proc.stdout)
    assert proc.returncode == 0, proc.stdout[-4000:]
    assert "simulated 3600 s" in proc.stdout and "soak check: passed" in proc.stdout
