"""Several pieces of one rig file, one mu_k: the RDF's estimates pooled.

The pieces' fits share the unknown: tau_hat(t, L) = a(t) + mu_k*b with b the same constant,
-C, in every piece, so the least-squares fit over all of them at once is the mean of the
pieces' mu_k weighted by their kinematic samples. omega_c and the diagnostics come from the
piece with the most kinematic samples.
"""

from __future__ import annotations

from typing import Mapping

from ..base import FrictionEstimate


def pool(estimates: Mapping[int, FrictionEstimate]) -> tuple[FrictionEstimate, dict[int, int]]:
    """The pooled estimate of the pieces (piece index -> its estimate) and each piece's weight
    (its kinematic samples).

    The interval is the weighted mean of the pieces' intervals: it holds mu_k whenever every
    piece's does (conservative: the pieces' noise is independent, their mean more accurate
    than each).
    """
    if not estimates:
        raise ValueError("pool: no estimates")
    weights = {k: int(e.diagnostics["samples_used"]) for k, e in estimates.items()}
    total = sum(weights.values())
    best = max(weights, key=lambda k: weights[k])
    main = estimates[best]
    mu_k = sum(weights[k] * float(e.mu_k) for k, e in estimates.items()) / total
    interval = tuple(sum(weights[k] * e.intervals["mu_k"][i] for k, e in estimates.items())
                     / total for i in (0, 1))
    intervals = {"mu_k": interval}
    if main.omega_c is not None:
        intervals["omega_c"] = main.intervals["omega_c"]
    pieces = {k: {"mu_k": e.mu_k, "mu_k_interval": e.intervals["mu_k"],
                  "samples_used": weights[k]} for k, e in estimates.items()}
    est = FrictionEstimate(method=main.method, mu_s=None, mu_k=mu_k, omega_c=main.omega_c,
                           runtime=sum(e.runtime for e in estimates.values()),
                           intervals=intervals,
                           reasons=dict(main.reasons), level=main.level,
                           diagnostics={**main.diagnostics, "pieces": pieces})
    return est, weights


__all__ = ["pool"]
