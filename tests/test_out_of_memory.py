"""Both FMUs when the importer's allocateMemory fails: at each of its calls in an instance's
life (instantiate, initialise, a step, FMU state get, serialise, deserialise) the life ends in
a NULL instance or fmi2Error with "out of memory" logged; never a crash, and the next instance
with memory is fine. (tests/c/test_fmi.c does the same for DrillString under ASan, where leaks
would show.)"""

from __future__ import annotations

import ctypes

import pytest
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE

import dropin
from harness.fmu import FmuRunner

_libc = ctypes.CDLL(None)
_libc.calloc.restype = ctypes.c_void_p
_libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]


class FailingCalloc:
    """calloc that returns NULL once ``budget`` calls have succeeded (never when None)."""

    def __init__(self) -> None:
        self.budget: int | None = None
        self.calls = 0
        self.callback = fmi2CallbackAllocateMemoryTYPE(self)

    def __call__(self, n: int, size: int) -> int | None:
        self.calls += 1
        if self.budget is not None:
            if self.budget == 0:
                return None
            self.budget -= 1
        return _libc.calloc(n, size)


def life(runner: FmuRunner) -> bool:
    """One instance's life through the runner's FMU with its callbacks; True if all of it
    succeeded. The instance is freed, the library kept."""
    fmu = runner.fmu
    try:
        fmu.instantiate(callbacks=runner._callbacks)
    except Exception:
        return False
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 0.01)
        state = fmu.getFMUstate()
        blob = fmu.serializeFMUstate(state)
        fmu.freeFMUstate(state)
        restored = fmu.deSerializeFMUstate(blob)
        fmu.setFMUstate(restored)
        fmu.freeFMUstate(restored)
        fmu.doStep(0.01, 0.01)
        return True
    except Exception:
        return False
    finally:
        fmu.fmi2FreeInstance(fmu.component)


@pytest.mark.parametrize("model", dropin.MODELS)
def test_allocation_failure_at_every_call_is_reported(model):
    runner = FmuRunner(dropin.fmu_path(model), instance_name=f"oom-{model}")
    alloc = FailingCalloc()
    runner.fmu.fmi2FreeInstance(runner.fmu.component)  # the runner's own instance
    runner._callbacks.allocateMemory = alloc.callback
    try:
        assert life(runner)
        needed = alloc.calls
        assert needed > 5
        unexplained = []
        for k in range(needed):
            alloc.budget, alloc.calls = k, 0
            mark = len(runner.log.messages)
            if life(runner):
                unexplained.append(f"call {k}: succeeded although it failed")
            elif not any("out of memory" in m for m in runner.log.errors_since(mark)):
                unexplained.append(f"call {k}: {runner.log.errors_since(mark)}")
        assert not unexplained, unexplained
        alloc.budget = None
        assert life(runner)  # nothing left broken
    finally:
        alloc.budget = None
        runner.fmu.instantiate(callbacks=runner._callbacks)  # for close()
        runner.close()
