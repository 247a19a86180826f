"""Speed of DrillString.fmu (issue 2 benchmark).

Prints
- solver node updates per second on one core: one fmi2DoStep over the whole record, so the
  time is the solver's (one node update = one lattice node advanced by one solver step; the
  diamond lattice advances half the nodes per step);
- real-time factor of the 120 s reference case through fmpy at 100 Hz (the harness loop:
  12000 doStep + getReal calls), and through fmpy.simulate_fmu, with the share of time
  spent outside the solver.

Usage: .venv/bin/python benchmarks/fmu_speed.py [--cells 1000 4000] [--repeat 3]
"""

from __future__ import annotations

import argparse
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
    print("| nCells | nodes | solver step [s] | node updates/s | harness loop: s per 120 s (RTF) | outside solver | fmpy.simulate_fmu: s (RTF) |")
    print("|---|---|---|---|---|---|---|")
    for n in args.cells:
        start = {"nCells": n}

        def one_call() -> None:
            runner.start(start)
            runner.do_step(STOP)

        t_solver = best(one_call, args.repeat)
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
        print(f"| {n} | {nodes} | {dt:.4g} | {updates / t_solver:.3g} | {t_loop:.3f} ({STOP / t_loop:.0f}x) | "
              f"{100 * (1 - t_solver / t_loop):.0f}% | {t_fmpy:.3f} ({STOP / t_fmpy:.0f}x) |", flush=True)
    runner.close()


if __name__ == "__main__":
    main()
