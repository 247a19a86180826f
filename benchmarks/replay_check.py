"""The hybrid's start-up replay on records its model does not describe (docs/hybrid.md, "The
start-up replay"): case 2, 120 s from rest, simulated with one parameter off from what the
record then says, at 10 dB (seed 0) and noise-free.

    .venv/bin/python benchmarks/replay_check.py
    .venv/bin/python benchmarks/replay_check.py --modes    # under each top-drive control mode
    .venv/bin/python benchmarks/replay_check.py --sensors  # sensor and grid errors (case 1)
    .venv/bin/python benchmarks/replay_check.py --other-well  # the example well, 20 seeds

Prints per record the RDF's mu_k error, the replay's mu_s error (its value when the residual
check refused it: ``held back``), the slow-residual ratios per channel, whether the check
kept it (refused above ``ReplayConfig.residual_rejected``) and the replay's wall time.
"""

import argparse
import sys
from dataclasses import replace

import numpy as np
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import harness  # noqa: E402
from estimators import EstimationError  # noqa: E402
from estimators.hybrid.replay import replay_fit  # noqa: E402
from estimators.rdf import estimate as rdf_estimate  # noqa: E402
from harness.model_variables import plant_variable  # noqa: E402
from workflows.cases import CASES  # noqa: E402

#: (label, parameter, factor on the truth; the record says the FMU's default), or None: exact.
RECORDS = [("the exact model", None, 1.0), ("bit 4% deeper", "bitDepth", 1.04),
           ("bit 1% deeper", "bitDepth", 1.01), ("kp 1.5x", "kp", 1.5), ("kp 1.1x", "kp", 1.1),
           ("omega_c 1.5x", "omega_c", 1.5), ("omega_c 1.1x", "omega_c", 1.1),
           ("k_t 2x", "k_t", 2.0), ("J_TD 1.2x", "J_TD", 1.2)]


def modes() -> None:
    """The replay under each control mode: cases 1 and 2, 120 s from rest, noise-free and at
    10 dB, seeds 0-2."""
    print("| case | controlMode | SNR | seed | replay mu_s | 90% interval | covers | max ratio |")
    print("|---|---|---|---|---|---|---|---|")
    for name in ("1", "2"):
        case = CASES[name]
        for mode in ("pi", "softTorque", "zTorque", "switching"):
            clean = harness.simulate({**case.start_values, "controlMode": mode}, 120.0)
            for snr, seed in ((None, 0), (10.0, 0), (10.0, 1), (10.0, 2)):
                rec = harness.add_noise(clean, snr, seed) if snr else clean
                rdf = rdf_estimate(rec)
                fit = replay_fit(rec, rdf.mu_k, rdf.intervals["mu_k"])
                worst = max((fit.residual_ratio or {0: float("nan")}).values())
                if fit.mu_s is None:
                    print(f"| {name} | {mode} | {snr or 'clean'} | {seed} | None | - | - | "
                          f"{worst:.2f} |", flush=True)
                    continue
                lo, hi = fit.interval
                print(f"| {name} | {mode} | {snr or 'clean'} | {seed} | "
                      f"{fit.mu_s / case.mu_s - 1:+.2%} | {lo:.4f}-{hi:.4f} | "
                      f"{'yes' if lo <= case.mu_s <= hi else 'NO'} | {worst:.2f} |", flush=True)


def _delayed(x: np.ndarray, k: int) -> np.ndarray:
    return np.r_[np.full(k, x[0]), x[:-k]]


def sensors() -> None:
    """The replay on case 1 (120 s from rest) whose sensors or plant grid differ from what the
    record says (docs/robustness.md's rows), noise-free and at 10 dB, seeds 0-1."""
    g = float(plant_variable("pipe.G").start)
    rows = [
        ("both torques 3% high", {}, {}, lambda r: replace(r, tau_m=1.03 * r.tau_m,
                                                           tau_surface=1.03 * r.tau_surface)),
        ("both torques +500 N.m", {}, {}, lambda r: replace(r, tau_m=r.tau_m + 500.0,
                                                            tau_surface=r.tau_surface + 500.0)),
        ("torques 50 ms late", {}, {}, lambda r: replace(r, tau_m=_delayed(r.tau_m, 5),
                                                         tau_surface=_delayed(r.tau_surface, 5))),
        ("drill-pipe G +5%", {"pipe.G": 1.05 * g}, {"pipe.G": g}, None),
        ("plant on 4000 cells, told 1000", {"nCells": 4000}, {"nCells": 1000}, None),
    ]
    case = CASES["1"]
    print("| record | SNR | seed | RDF mu_k | replay mu_s | kept | covers | max ratio |")
    print("|---|---|---|---|---|---|---|---|")
    for label, plant, told, change in rows:
        clean = harness.simulate({**case.start_values, **plant}, 120.0)
        clean = change(clean) if change else clean
        clean = replace(clean, parameters={**clean.parameters, **told})
        for snr, seed in ((None, 0), (10.0, 0), (10.0, 1)):
            rec = harness.add_noise(clean, snr, seed) if snr else clean
            rdf = rdf_estimate(rec)
            fit = replay_fit(rec, rdf.mu_k, rdf.intervals["mu_k"])
            value = fit.mu_s if fit.mu_s is not None else fit.held_back
            covers = "-" if fit.interval is None else (
                "yes" if fit.interval[0] <= case.mu_s <= fit.interval[1] else "NO")
            print(f"| {label} | {snr or 'clean'} | {seed} | {rdf.mu_k / case.mu_k - 1:+.2%} | "
                  f"{value / case.mu_s - 1:+.2%} | {'yes' if fit.mu_s is not None else 'no'} | "
                  f"{covers} | {max(fit.residual_ratio.values()):.2f} |", flush=True)


def other_well(seeds: int = 20) -> None:
    """The replay on the example well (examples/example_well.toml: S-shaped, soft string,
    2300 m), 120 s from rest at 10 dB, seeds 0..seeds-1, at two friction pairs: its mu_s error
    and its interval's coverage, beside the RDF's mu_k coverage."""
    from harness.well_file import read_well_file

    root = Path(__file__).resolve().parent.parent
    well = read_well_file(root / "examples" / "example_well.toml").start_values()
    print("| mu_s / mu_k | replay mu_s mean | std | worst | replay coverage | RDF mu_k coverage |"
          " refused | replay time [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for mu_s, mu_k in ((0.30, 0.17), (0.40, 0.25)):
        clean = harness.simulate({**well, "mu_s": mu_s, "mu_k": mu_k}, 120.0)
        errs, covered, rdf_covered, refused, times = [], 0, 0, 0, []
        for seed in range(seeds):
            rec = harness.add_noise(clean, 10.0, seed)
            rdf = rdf_estimate(rec)
            lo, hi = rdf.intervals["mu_k"]
            rdf_covered += lo <= mu_k <= hi
            fit = replay_fit(rec, rdf.mu_k, rdf.intervals["mu_k"])
            times.append(fit.runtime)
            if fit.mu_s is None:
                refused += 1
                continue
            errs.append(fit.mu_s / mu_s - 1.0)
            covered += fit.interval[0] <= mu_s <= fit.interval[1]
        e = np.array(errs)
        print(f"| {mu_s} / {mu_k} | {e.mean():+.2%} | {e.std(ddof=1):.2%} | "
              f"{np.abs(e).max():.2%} | {covered}/{e.size} | {rdf_covered}/{seeds} | {refused} | "
              f"{np.median(times):.2f} |", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", action="store_true", help="the replay under each control mode")
    ap.add_argument("--sensors", action="store_true", help="sensor and grid errors (case 1)")
    ap.add_argument("--other-well", action="store_true", help="the example well, 20 seeds")
    args = ap.parse_args()
    if args.other_well:
        other_well()
        return 0
    if args.modes:
        modes()
        return 0
    if args.sensors:
        sensors()
        return 0
    case = CASES["2"]
    print("| record | SNR | RDF mu_k | replay mu_s | ratios omega_td / tau_m / tau_surface | kept | "
          "time [s] |")
    print("|---|---|---|---|---|---|---|")
    for label, name, factor in RECORDS:
        truth = {} if name is None else {name: factor * float(plant_variable(name).start)}
        clean = harness.simulate({**case.start_values, **truth}, 120.0)
        for snr in (10.0, None):
            rec = harness.add_noise(clean, snr, 0) if snr else clean
            if name is not None:
                rec = replace(rec, parameters={**rec.parameters,
                                               name: float(plant_variable(name).start)})
            try:
                rdf = rdf_estimate(rec)
            except EstimationError as exc:
                print(f"| {label} | {snr or 'clean'} | RDF refuses: {str(exc)[:60]}... | - | - | - | - |")
                continue
            fit = replay_fit(rec, rdf.mu_k, rdf.intervals["mu_k"])
            value = fit.mu_s if fit.mu_s is not None else fit.held_back
            ratios = " / ".join(f"{v:.2f}" for v in (fit.residual_ratio or {}).values())
            shown = f"{value / case.mu_s - 1:+.2%}" if value is not None else fit.reason[:60]
            print(f"| {label} | {snr or 'clean'} | {rdf.mu_k / case.mu_k - 1:+.2%} | {shown} | "
                  f"{ratios} | {'yes' if fit.mu_s is not None else 'no'} | {fit.runtime:.2f} |",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
