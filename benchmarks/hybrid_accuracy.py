"""The hybrid estimator on noise-free records (issue "combined methodology": mu_s within 1%,
mu_k within 0.3%): cases 1, 2 and 1-text at 2500 m, and case 1's frictions at three other bit
depths, 600 s from rest at 100 Hz.

    .venv/bin/python benchmarks/hybrid_accuracy.py

Prints per record the hybrid's mu_s and mu_k, their errors, the sources and the time. The 10 dB
figures are the comparison's (``python -m harness compare --method hybrid ...``, README).
"""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import harness  # noqa: E402
from estimators import get_estimator  # noqa: E402
from workflows.cases import CASES  # noqa: E402

#: (label, case, bit depth [m]): the cases, then case 1 at three other depths.
RECORDS = [("1", "1", None), ("2", "2", None), ("1-text", "1-text", None),
           ("1 @ 1800 m", "1", 1800.0), ("1 @ 2200 m", "1", 2200.0), ("1 @ 2800 m", "1", 2800.0)]


def weights(w: dict) -> str:
    """``source (share)`` of each source used, the table's pipes escaped."""
    return " + ".join(f"{k} ({v:.1%})" for k, v in w.items()).replace("|", "\\|")


def main() -> int:
    hybrid = get_estimator("hybrid")
    worst_s = worst_k = 0.0
    print("| record | mu_s true | mu_s hybrid | error | mu_s 90% interval | mu_k true | "
          "mu_k hybrid | error | mu_s from (weights) | time [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label, name, depth in RECORDS:
        case = CASES[name]
        sv = dict(case.start_values)
        if depth is not None:
            sv["bitDepth"] = depth
        rec = harness.simulate(sv, 600.0)
        t0 = time.perf_counter()
        est = hybrid(rec)
        dt = time.perf_counter() - t0
        es = (est.mu_s / case.mu_s - 1.0) if est.mu_s is not None else float("nan")
        ek = est.mu_k / case.mu_k - 1.0
        worst_s, worst_k = max(worst_s, abs(es)), max(worst_k, abs(ek))
        mu_s = f"{est.mu_s:.4f}" if est.mu_s is not None else "None"
        iv = est.intervals.get("mu_s")
        covers = "" if iv is None else ("covers" if iv[0] <= case.mu_s <= iv[1] else "MISSES")
        interval = "-" if iv is None else f"{iv[0]:.4f}-{iv[1]:.4f} ({covers})"
        print(f"| {label} | {case.mu_s} | {mu_s} | {es:+.2%} | {interval} | {case.mu_k} | "
              f"{est.mu_k:.4f} | "
              f"{ek:+.2%} | {weights(est.diagnostics['weights'])} | "
              f"{dt:.1f} |", flush=True)
    print(f"worst |error|: mu_s {worst_s:.2%} (target 1%), mu_k {worst_k:.2%} (target 0.3%)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
