"""One side of the new-process FMU state check (tests/test_fmu_state.py), run as a script so
that saving and restoring happen in two different processes.

    python tests/state_worker.py save MODEL FMU BLOB OUT      run to T_SAVE, serialise the state
                                                              to BLOB, go on to T_END, outputs
                                                              after T_SAVE to OUT (.npy)
    python tests/state_worker.py restore MODEL FMU BLOB OUT   a fresh instance (only
                                                              instantiated), deserialise BLOB,
                                                              set it, go on to T_END, outputs
                                                              after T_SAVE to OUT

The plant runs with case 2 parameters (not the defaults, so the restored instance must take
them from the blob); the observer is fed the reference plant record.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import dropin  # noqa: E402
from harness.fmu import FmuRunner  # noqa: E402

STEP = 0.01
N_SAVE = 1500   # T_SAVE = 15 s: in stick-slip
N_AFTER = 700   # 7 s of continuation, off-grid steps included
START = {"DrillString": {"mu_s": 0.45, "mu_k": 0.28, "bitDepth": 2300.0},
         "FrictionObserver": {}}


def _outputs(runner: FmuRunner) -> list[int]:
    return [v.valueReference for v in runner.md.modelVariables
            if v.causality == "output" and v.type == "Real"]


def _continue(runner: FmuRunner, model: str, inputs) -> np.ndarray:
    """Steps after T_SAVE: alternating 0.01 s and an off-grid 0.0037 s step; the inputs are
    the record's sample at or before t (t counted in whole 0.1 ms, the same in both processes)."""
    vrs = _outputs(runner)
    rows = []
    ticks = N_SAVE * 100  # t in units of 0.1 ms
    for k in range(N_AFTER):
        n = 100 if k % 2 == 0 else 37
        if inputs is not None:
            runner.set_values(inputs((ticks // 100) * STEP))
        runner.do_step(n * 1e-4)
        ticks += n
        rows.append(runner.fmu.getReal(vrs))
    return np.array(rows)


def main(argv: list[str]) -> int:
    mode, model, fmu, blob_path, out = argv
    record = dropin.plant_record(stop_time=30.0) if model == "FrictionObserver" else None
    inputs = dropin.observer_inputs(record) if record is not None else None
    runner = FmuRunner(fmu, instance_name=f"state-{mode}")
    try:
        if mode == "save":
            runner.start(START[model])
            for k in range(N_SAVE):
                if inputs is not None:
                    runner.set_values(inputs(k * STEP))
                runner.do_step(STEP)
            state = runner.fmu.getFMUstate()
            Path(blob_path).write_bytes(bytes(runner.fmu.serializeFMUstate(state)))
            runner.fmu.freeFMUstate(state)
        elif mode == "restore":
            blob = Path(blob_path).read_bytes()
            state = runner.fmu.deSerializeFMUstate(blob)
            runner.fmu.setFMUstate(state)
            runner.fmu.freeFMUstate(state)
            # the master goes on from the restored state's time (fmi2LastSuccessfulTime): the
            # FMU steps from the master's clock, so both processes must count time alike
            runner.time = runner.fmu.getRealStatus(2)
        else:
            raise SystemExit(f"unknown mode {mode}")
        np.save(out, _continue(runner, model, inputs))
    finally:
        runner.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
