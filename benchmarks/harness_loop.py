"""Time outside the solver in the harness loop (issue 17, item 2).

A 120 s record of DrillString.fmu at 100 Hz (12000 communication points) through
``FmuRunner.run``, measured in the same run, interleaved, best of ``--repeat``:

- solver, one call: one fmi2DoStep over the 120 s (fmu_speed.py's solver time: the node
  updates and two output evaluations, no per-point work at all);
- solver + outputs: one drillstringDoSteps call with no outputs read (the solver and the FMU's
  own output evaluation at each 0.01 s point, nothing crossing into Python);
- plain path: fmi2DoStep + fmi2GetReal per point from Python (ctypes);
- fast path: the FMU's drillstringDoSteps extension (fmu_src/fmi/fmu_steps.h), one call.

"Outside the solver" is 1 - t(solver, one call) / t(path): everything the 12000 points cost
beyond the node updates, the FMU's output evaluation included. Ratios first, then absolute
times with the machine's load (os.getloadavg). Also the observer's 600 s offline run (60000
points with two inputs each) on both paths.

Usage: .venv/bin/python benchmarks/harness_loop.py [--cells 1000] [--repeat 7] [--fmu PATH]
(--fmu: another DrillString.fmu, e.g. one built from an earlier commit; default dist/)
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Callable

import numpy as np

from harness.fmu import FmuRunner, default_fmu

STOP = 120.0
STEP = 0.01
OUTPUTS = ["omega_td", "tau_m", "tau_surface", "omega_bit"]


def interleaved_best(fns: dict[str, Callable[[], object]], repeat: int) -> dict[str, float]:
    """Best time of each function, the functions taken in turn (a load change hits all)."""
    best = {k: float("inf") for k in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return best


def plant_times(cells: int, repeat: int, fmu: str | None = None) -> dict[str, float]:
    runner = FmuRunner(fmu or default_fmu(), instance_name="harness-loop")
    start = {"nCells": cells}
    n = int(round(STOP / STEP))
    try:
        def one_call() -> None:
            runner.start(start)
            runner.do_step(STOP)

        def no_outputs() -> None:
            runner.start(start)
            runner.step_loop(np.empty((n + 1, 0)), STEP, [], fast=True)

        def path(fast: bool) -> Callable[[], object]:
            def run() -> object:
                runner.fast_path = fast
                return runner.run(start, stop_time=STOP, step=STEP, outputs=OUTPUTS)
            return run

        times = interleaved_best({"solver": one_call, "solver+outputs": no_outputs,
                                  "plain": path(False), "fast": path(True)}, repeat)
        plain, fast = path(False)(), path(True)()
        for name in OUTPUTS:  # the figures compare like with like
            assert np.array_equal(plain[name], fast[name]), name
        return times
    finally:
        runner.close()


def observer_times(repeat: int) -> dict[str, float]:
    from estimators.observer import run_inputs

    runner = FmuRunner(default_fmu("FrictionObserver"), instance_name="harness-loop-obs")
    rng = np.random.default_rng(1)
    n = 60001
    tau = 9000.0 + 500.0 * rng.standard_normal(n)
    omega = 6.0 + 0.3 * rng.standard_normal(n)
    try:
        def path(fast: bool) -> Callable[[], object]:
            def run() -> object:
                runner.fast_path = fast
                return run_inputs(tau, omega, 100.0, {}, runner)
            return run

        return interleaved_best({"plain": path(False), "fast": path(True)}, repeat)
    finally:
        runner.close()


def main() -> None:
    p = argparse.ArgumentParser(description="harness loop: time outside the solver")
    p.add_argument("--cells", type=int, default=1000)
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--fmu", default=None, help="DrillString.fmu to measure (default: dist/)")
    args = p.parse_args()
    load0 = os.getloadavg()
    t = plant_times(args.cells, args.repeat, args.fmu)
    obs = observer_times(max(3, args.repeat // 2))
    load1 = os.getloadavg()
    out = {k: 1.0 - t["solver"] / t[k] for k in ("solver+outputs", "plain", "fast")}
    print(f"{args.fmu or default_fmu()}, {STOP:g} s at {1 / STEP:g} Hz, nCells = {args.cells}, "
          f"best of {args.repeat}, interleaved")
    print("ratios (same run):")
    print(f"  plain path / fast path            {t['plain'] / t['fast']:.2f}")
    print(f"  fast path / solver (one call)     {t['fast'] / t['solver']:.3f}")
    print(f"  plain path / solver (one call)    {t['plain'] / t['solver']:.3f}")
    print(f"  observer 600 s: plain / fast      {obs['plain'] / obs['fast']:.2f}")
    print("outside the solver, 1 - t(solver, one call) / t(path):")
    print(f"  plain path                        {100 * out['plain']:.1f}%")
    print(f"  fast path                         {100 * out['fast']:.1f}%   (target < 10%)")
    print(f"  of which the FMU's output evaluation at each point (no outputs read): "
          f"{100 * out['solver+outputs']:.1f}%")
    print("absolute times [s]:")
    print(f"  solver, one fmi2DoStep of {STOP:g} s   {t['solver']:.4f}")
    print(f"  solver + outputs at every point    {t['solver+outputs']:.4f}")
    print(f"  plain path                         {t['plain']:.4f}")
    print(f"  fast path                          {t['fast']:.4f}")
    print(f"  observer 600 s plain / fast        {obs['plain']:.4f} / {obs['fast']:.4f}")
    print(f"load average (1, 5, 15 min): before {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, "
          f"after {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
