"""The hybrid's start-up replay on records its model does not describe (docs/hybrid.md, "The
start-up replay"): case 2, 120 s from rest, simulated with one parameter off from what the
record then says, at 10 dB (seed 0) and noise-free.

    .venv/bin/python benchmarks/replay_check.py
    .venv/bin/python benchmarks/replay_check.py --modes    # under each top-drive control mode

Prints per record the RDF's mu_k error, the replay's mu_s error (its value when the residual
check refused it: ``held back``), the slow-residual ratios per channel, whether the check
kept it (refused above ``ReplayConfig.residual_rejected``) and the replay's wall time.
"""

import argparse
import sys
from dataclasses import replace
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", action="store_true", help="the replay under each control mode")
    if ap.parse_args().modes:
        modes()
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
