"""Speed of DrillString.fmu (issue 2 benchmark).

Prints
- the step loop's two compiled variants against each other, measured interleaved in the same
  run: the CPU's best (AVX2 on x86-64 with AVX2) over the baseline (SSE2, forced with
  DRILLSTRING_SIMD=baseline), a ratio that means the same on a loaded machine;
- solver node updates per second on one core: one fmi2DoStep over the whole record, so the
  time is the solver's (one node update = one lattice node advanced by one solver step; the
  diamond lattice advances half the nodes per step), on each variant;
- real-time factor of the 120 s reference case through fmpy at 100 Hz (the harness loop:
  12000 doStep + getReal calls), and through fmpy.simulate_fmu, with the share of time
  spent outside the solver.

Usage: .venv/bin/python benchmarks/fmu_speed.py [--cells 1000 4000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import time

from fmpy import simulate_fmu

from harness.fmu import FmuRunner, default_fmu

STOP = 120.0


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    p = argparse.ArgumentParser(description="DrillString.fmu speed")
    p.add_argument("--cells", type=int, nargs="+", default=[1000, 4000])
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    fmu = default_fmu()
    runner = FmuRunner(fmu)
    runner.fmu.setDebugLogging(True, ["logEvents"])
    load0 = os.getloadavg()
    print("| nCells | nodes | step loop | node updates/s, best / baseline (ratio) | "
          "harness loop: s per 120 s (RTF) | outside solver | fmpy.simulate_fmu: s (RTF) |")
    print("|---|---|---|---|---|---|---|")
    for n in args.cells:
        start = {"nCells": n}

        def one_call() -> None:
            runner.start(start)
            runner.do_step(STOP)

        def solver_on(path: str | None) -> float:
            if path is None:
                os.environ.pop("DRILLSTRING_SIMD", None)
            else:
                os.environ["DRILLSTRING_SIMD"] = path
            return best(one_call, 1)

        # interleaved, best of args.repeat each: the ratio sees the same machine load
        pairs = [(solver_on("baseline"), solver_on(None)) for _ in range(args.repeat)]
        t_base, t_solver = min(p[0] for p in pairs), min(p[1] for p in pairs)
        loop = [m for _, _, m in runner.log.messages if "step loop" in m][-1].rsplit(" ", 1)[1]
        calc = runner.calculated_parameters()
        nodes, dt = int(calc["nNodes"]), float(calc["solverStep"])
        updates = (STOP / dt) * nodes / 2.0
        t_loop = best(lambda: runner.run(start, stop_time=STOP, step=0.01,
                                         outputs=["omega_td", "tau_m", "tau_surface", "omega_bit"]),
                      args.repeat)
        t_fmpy = best(lambda: simulate_fmu(str(fmu), start_values=start, stop_time=STOP,
                                           output_interval=0.01,
                                           output=["omega_td", "tau_m", "tau_surface", "omega_bit"]),
                      1)
        print(f"| {n} | {nodes} | {loop} | {updates / t_solver:.3g} / {updates / t_base:.3g} "
              f"({t_base / t_solver:.2f}x) | {t_loop:.3f} ({STOP / t_loop:.0f}x) | "
              f"{100 * (1 - t_solver / t_loop):.0f}% | {t_fmpy:.3f} ({STOP / t_fmpy:.0f}x) |",
              flush=True)
    runner.close()
    print(f"load average (1, 5, 15 min): before {' '.join(f'{x:.2f}' for x in load0)}, after "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
