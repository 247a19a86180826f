"""What band-limited (coloured) noise does to the RDF's mu_k, record by record.

Case 1 (Well B at 2500 m, mu_s 0.34, mu_k 0.187, 60 rpm), 120 s from rest at 100 Hz, 10 dB
noise on every channel low-passed at ``--bandwidth`` Hz (``harness.add_noise(...,
bandwidth=B)``), noise seeds 0..N-1. Prints each record's mu_k, its 90% interval and the
interval's width, then the mean error, the spread and how many intervals held the truth;
``--bandwidth 0`` gives white noise for comparison.

    .venv/bin/python benchmarks/coloured_noise.py                  # 5 Hz, 20 seeds
    .venv/bin/python benchmarks/coloured_noise.py --bandwidth 0    # white noise
    .venv/bin/python benchmarks/coloured_noise.py --balance        # the torque-balance check
    .venv/bin/python benchmarks/coloured_noise.py --balance --plot docs/torque_balance.png

``--balance`` prints instead the ratio of the torque-balance check (estimators/noise_check.py)
on Well B cases 1 and 2 and the example well (examples/example_well.toml, mu_s 0.30, mu_k
0.17), 120 s, noise-free and with white or band-limited noise, seeds 0-2, with J_TD as the
record says and 20% off: the range over the seeds, against the limit.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import harness  # noqa: E402
from estimators.rdf import estimate as rdf_estimate  # noqa: E402
from workflows.cases import CASES  # noqa: E402


def balance_table(seeds: int = 3, plot: Path | None = None) -> None:
    """The torque-balance ratios (module docstring, ``--balance``); with ``plot``, a figure of
    every ratio against the limit."""
    from harness.well_file import read_well_file
    from estimators.noise_check import RATIO_LIMIT, torque_balance

    root = Path(__file__).resolve().parent.parent
    well = read_well_file(root / "examples" / "example_well.toml").start_values()
    records = {"Well B case 1": harness.simulate(dict(CASES["1"].start_values), 120.0),
               "Well B case 2": harness.simulate(dict(CASES["2"].start_values), 120.0),
               "example well": harness.simulate({**well, "mu_s": 0.30, "mu_k": 0.17}, 120.0)}
    noises = (("noise-free", None, None), ("10 dB white", 10.0, None), ("30 dB white", 30.0, None),
              ("10 dB, 5 Hz", 10.0, 5.0), ("10 dB, 3 Hz", 10.0, 3.0), ("10 dB, 2 Hz", 10.0, 2.0),
              ("10 dB, 1 Hz", 10.0, 1.0), ("30 dB, 1 Hz", 30.0, 1.0))
    print(f"torque-balance ratio (limit {RATIO_LIMIT:g}), min-max over seeds 0-{seeds - 1}; "
          "J_TD as told / 0.8x / 1.2x")
    print("| record | noise | J_TD as told | 0.8 J_TD | 1.2 J_TD |")
    print("|---|---|---|---|---|")
    points: dict[str, list[tuple[int, float]]] = {name: [] for name in records}
    for name, rec in records.items():
        J = float(rec.parameter("J_TD"))
        for label, snr, bw in noises:
            noisy = [rec] if snr is None else [harness.add_noise(rec, snr, s, bandwidth=bw)
                                              for s in range(seeds)]
            cells = []
            for scale in (1.0, 0.8, 1.2):
                r = [torque_balance(x.tau_m, x.tau_surface, x.omega_td, scale * J, 100.0).ratio
                     for x in noisy]
                cells.append(f"{min(r):.3g}-{max(r):.3g}")
                points[name] += [(noises.index((label, snr, bw)), v) for v in r]
            print(f"| {name} | {label} | " + " | ".join(cells) + " |", flush=True)
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8.5, 4.2))
        for j, (name, pts) in enumerate(points.items()):
            x = np.array([i for i, _ in pts], float) + 0.18 * (j - 1)
            ax.scatter(x, [v for _, v in pts], s=14, label=name, alpha=0.8)
        ax.axhline(RATIO_LIMIT, color="k", ls="--", lw=1)
        ax.text(len(noises) - 0.5, RATIO_LIMIT * 1.25, f"limit {RATIO_LIMIT:g}: above it the "
                "record is refused", ha="right", fontsize=8)
        ax.set_yscale("log")
        ax.set_xticks(range(len(noises)), [n[0] for n in noises], rotation=25, ha="right",
                      fontsize=8)
        ax.set_ylabel("balance power below 1 Hz / explained")
        ax.set_title("Torque-balance check, 120 s records, seeds 0-2, J_TD as told and 20% off "
                     "(estimators/noise_check.py)", fontsize=9)
        ax.legend(fontsize=8, loc="upper left")
        fig.tight_layout()
        fig.savefig(plot, dpi=120)
        print(f"wrote {plot}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bandwidth", type=float, default=5.0, help="noise cut-off [Hz]; 0: white")
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--snr", type=float, default=10.0, help="SNR [dB] (10)")
    p.add_argument("--balance", action="store_true", help="the torque-balance check's ratios")
    p.add_argument("--plot", type=Path, default=None, help="with --balance: a PNG of them")
    args = p.parse_args()
    if args.balance:
        balance_table(plot=args.plot)
        return 0
    case = CASES["1"]
    truth = float(case.start_values["mu_k"])
    rec = harness.simulate(dict(case.start_values), 120.0)
    bandwidth = args.bandwidth if args.bandwidth > 0 else None
    label = "white" if bandwidth is None else f"band-limited to {bandwidth:g} Hz"
    print(f"case 1, 120 s, {args.snr:g} dB {label}; RDF mu_k (truth {truth:g})")
    errors, covered = [], 0
    for seed in range(args.seeds):
        est = rdf_estimate(harness.add_noise(rec, args.snr, seed, bandwidth=bandwidth))
        lo, hi = est.intervals["mu_k"]
        covered += lo <= truth <= hi
        errors.append(est.mu_k / truth - 1.0)
        print(f"  seed {seed:2d}: {est.mu_k:.4f} ({100 * errors[-1]:+.2f}%), 90% interval "
              f"[{lo:.4f}, {hi:.4f}] ({100 * (hi - lo) / truth:.1f}% wide)"
              f"{'' if lo <= truth <= hi else '  misses'}")
    err = np.array(errors)
    print(f"mean {100 * err.mean():+.2f}% +- {100 * err.std(ddof=1) / np.sqrt(err.size):.2f}% "
          f"(standard error), spread (std) {100 * err.std(ddof=1):.2f}%, worst "
          f"{100 * err[np.argmax(np.abs(err))]:+.2f}%; intervals held the truth in {covered} of "
          f"{err.size}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
