"""Fuzzing both FMUs through every setter and random legal/illegal call sequences
(tests/fuzz_worker.py), each campaign in its own process: a crash (a signal) fails the test
with the call that caused it, instead of killing pytest. Properties checked on every call:
no crash, no non-finite Real output, every fmi2Error explained by a logged message, no
corrupted FMU state accepted.

FUZZ_SEQUENCES (default 3000 per model and seed) and FUZZ_SEEDS (default "8,9") scale it."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

import dropin

WORKER = dropin.ROOT / "tests" / "fuzz_worker.py"
SEQUENCES = int(os.environ.get("FUZZ_SEQUENCES", "3000"))
SEEDS = [int(s) for s in os.environ.get("FUZZ_SEEDS", "8,9").split(",")]


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("model", dropin.MODELS)
def test_random_call_sequences_never_crash_nor_yield_nan(model, seed, tmp_path):
    journal = tmp_path / "journal.txt"
    proc = subprocess.run(
        [sys.executable, str(WORKER), model, str(dropin.fmu_path(model)), str(seed),
         str(SEQUENCES), str(journal)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=900,
    )
    if proc.returncode < 0:
        tail = journal.read_text().splitlines()[-15:] if journal.exists() else []
        pytest.fail(f"{model} seed {seed}: the fuzzed process died of signal {-proc.returncode}; "
                    "last calls:\n" + "\n".join(tail) + "\n" + proc.stderr[-3000:])
    assert proc.stdout.strip(), proc.stderr[-3000:]
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    print(summary)
    assert summary["failures"] == [], summary
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert summary["sequences"] == SEQUENCES
    # the campaign reached all the places it is meant to: initialised runs, steps, rejections
    assert summary["initialised"] > SEQUENCES // 4
    assert summary["steps"] > SEQUENCES
    assert summary["rejected"] > SEQUENCES
