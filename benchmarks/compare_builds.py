"""Two builds' FMUs side by side, bit for bit: the plant's outputs and the observer's estimates.

For a change meant to leave every result as it was (issue 17: "identical estimates"): build
the old tree's FMUs into one folder and the new tree's into another (``./build.sh`` writes
``dist/``; copy it away between the two builds), then

    .venv/bin/python benchmarks/compare_builds.py OLD_DIST NEW_DIST

It compares, as 64-bit patterns, the plant's omega_td, tau_m, tau_surface and ground truth
(omega_bit, min_omega, stuck_fraction) over 120 s of cases 1 and 2 under the pi, switching and
softTorque control modes, and the observer's mu_s and mu_k on 600 s records of both cases
(noise-free, 10 dB seeds 0-2, 30 dB; twinCellFraction 1 and 0.4). Prints each comparison and
exits 1 when any differs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import harness  # noqa: E402
from estimators.observer import ObserverConfig, estimate  # noqa: E402
from workflows.cases import CASES  # noqa: E402


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old", type=Path, help="folder with the old build's FMUs")
    p.add_argument("new", type=Path, help="folder with the new build's FMUs")
    args = p.parse_args()
    n = differ = 0
    for case in ("1", "2"):
        start = dict(CASES[case].start_values)
        for mode in ("pi", "switching", "softTorque"):
            sv = {**start, "controlMode": mode}
            ro, to = harness.simulate_with_truth(sv, 120.0, fmu=args.old / "DrillString.fmu")
            rn, tn = harness.simulate_with_truth(sv, 120.0, fmu=args.new / "DrillString.fmu")
            pairs = [(getattr(ro, c), getattr(rn, c), c) for c in
                     ("omega_td", "tau_m", "tau_surface")]
            pairs += [(getattr(to, c), getattr(tn, c), c) for c in
                      ("omega_bit", "min_omega", "stuck_fraction")]
            for a, b, c in pairs:
                n += 1
                ok = same_bits(a, b)
                differ += not ok
                print(f"case {case} {mode:10s} plant {c:14s} {'identical' if ok else 'DIFFERS'}")
        clean = harness.simulate(start, 600.0, fmu=args.new / "DrillString.fmu")
        for snr, seeds in ((None, (0,)), (10.0, (0, 1, 2)), (30.0, (0,))):
            for seed in seeds:
                rec = clean if snr is None else harness.add_noise(clean, snr, seed=seed)
                for gains in ({}, {"twinCellFraction": 0.4}):
                    eo = estimate(rec, ObserverConfig(fmu=args.old / "FrictionObserver.fmu",
                                                      gains=gains))
                    en = estimate(rec, ObserverConfig(fmu=args.new / "FrictionObserver.fmu",
                                                      gains=gains))
                    ok = eo.mu_s == en.mu_s and eo.mu_k == en.mu_k
                    n += 1
                    differ += not ok
                    print(f"case {case} observer, SNR {snr}, seed {seed}, {gains or 'defaults'}: "
                          f"mu_s {en.mu_s!r}, mu_k {en.mu_k!r} "
                          f"{'identical' if ok else f'DIFFERS (old {eo.mu_s!r}, {eo.mu_k!r})'}")
    print(f"{n - differ} of {n} identical")
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
