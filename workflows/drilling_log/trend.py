"""The trend of a friction factor with depth: a weighted straight line, its slope's 90%
interval and one sentence.

Each window's estimate weighs by its own interval (sigma_i = half-width / z_90); the slope's
standard error is the weighted least squares' scaled by the scatter about the line where that
exceeds what the intervals say (chi2/(n - 2) > 1: friction that varies from window to window
beyond the estimates' errors), never narrowed below the intervals' own (estimates that agree
better than their intervals may share a bias, which a straight line does not show: on the
example log the mu_s of six windows scattered by 0.4% and all lay 0.6-1.9% low), and the
interval uses Student's t with n - 2 degrees of freedom.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.stats import t as student_t

#: z of a two-sided 90% interval.
Z90 = 1.6448536269514722
#: The sentence's depth unit [m].
PER_M = 100.0
#: Fewest windows for a trend.
MIN_WINDOWS = 3


@dataclass(frozen=True)
class Trend:
    """mu = intercept + slope * depth.

    Attributes
    ----------
    name : str
        ``"mu_k"`` or ``"mu_s"``.
    slope : float
        Per metre [1/m].
    slope_interval : (float, float)
        90% interval [1/m].
    intercept : float
        At depth 0 [-].
    n : int
        Windows used.
    depths : (float, float)
        The depth span [m].
    """

    name: str
    slope: float
    slope_interval: tuple[float, float]
    intercept: float
    n: int
    depths: tuple[float, float]

    def at(self, depth: np.ndarray | float) -> np.ndarray | float:
        return self.intercept + self.slope * depth

    def sentence(self) -> str:
        lo, hi = (x * PER_M for x in self.slope_interval)
        s = self.slope * PER_M
        verb = "rises" if s > 0 else "falls"
        sure = ("" if lo > 0 or hi < 0 else
                "; the interval holds 0: no trend is shown")
        return (f"{self.name} {verb} {abs(s):.3f} per {PER_M:g} m (90%: {lo:+.3f} to "
                f"{hi:+.3f}) over {self.depths[0]:.0f}-{self.depths[1]:.0f} m, {self.n} "
                f"windows{sure}")


def fit_trend(name: str, depths: Sequence[float], values: Sequence[float],
              intervals: Sequence[tuple[float, float]]) -> Trend | None:
    """The trend of ``name`` over windows at ``depths`` [m] (None with fewer than
    :data:`MIN_WINDOWS`, or a single depth)."""
    d = np.asarray(depths, dtype=float)
    y = np.asarray(values, dtype=float)
    if d.size < MIN_WINDOWS or float(np.ptp(d)) <= 0.0:
        return None
    half = np.array([max(hi - lo, 1e-9) / 2.0 for lo, hi in intervals])
    w = (Z90 / half) ** 2
    A = np.column_stack([np.ones_like(d), d - d.mean()])
    W = np.diag(w)
    cov = np.linalg.inv(A.T @ W @ A)
    coef = cov @ A.T @ W @ y
    resid = y - A @ coef
    dof = d.size - 2
    chi2 = float(resid @ W @ resid)
    scale = max(1.0, chi2 / dof) if dof > 0 else 1.0
    se = math.sqrt(cov[1, 1] * scale)
    q = float(student_t.ppf(0.95, dof)) if dof > 0 else float("inf")
    slope = float(coef[1])
    return Trend(name, slope, (slope - q * se, slope + q * se),
                 float(coef[0] - coef[1] * d.mean()), int(d.size),
                 (float(d.min()), float(d.max())))


__all__ = ["Trend", "fit_trend"]
