"""The least-squares problems of the RDF estimator, stated and solved with CasADi.

Kinetic friction (linear least squares). In kinematic mode the marched bit torque is affine in
mu_k, tau_hat(t, L) = a(t) + mu_k*b(t), and the bit is off bottom, so tau(t, L) = 0:

    mu_k = argmin_{0 <= mu <= mu_max} sum_i w_i * (a_i + mu*b_i)^2,

with w_i = 1 on the samples whose whole domain of dependence is kinematic and 0 elsewhere. It is
a one-variable QP; :class:`KineticFit` states it once per record length with the Opti stack
(a, b and w are parameters) and solves it with CasADi's active-set QP solver ``qrqp`` for each
mask, so the omega_c search does not rebuild anything.

Kinetic friction with damping (bounded nonlinear least squares). When k_t is uncertain it is
estimated with mu_k: tau_hat(t, L; k_t) = a(t; k_t) + mu_k*b. a depends on k_t polynomially (the
march multiplies k_t*dt terms, at most one per step), smoothly and weakly; :class:`DampingFit`
represents a(t; k_t) on [k_lo, k_hi] by its Chebyshev interpolant through ``degree + 1`` marches
(error far below the scheme's own for degree 6: the terms fall like (k_t*T)^n/n!, T the travel
time) and solves

    (mu_k, k_t) = argmin sum_i w_i * (a_i(k_t) + mu_k*b_i)^2,  0 <= mu_k <= mu_max, k_lo <= k_t <= k_hi

with IPOPT through the Opti stack. The objective is a quadratic form of (T_0(k_t) .. T_d(k_t),
mu_k) whose Gram matrix is computed once from the masked samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import casadi as ca
import numpy as np

#: Upper bound on mu_k in the QP [-] (the FMU accepts up to 10).
MU_MAX = 10.0


class KineticFit:
    """The mu_k least squares of one record length, built once and solved per mask."""

    def __init__(self, n: int, mu_max: float = MU_MAX):
        if n < 1:
            raise ValueError("KineticFit needs at least one sample")
        self.n = n
        opti = ca.Opti("conic")
        mu = opti.variable()
        a = opti.parameter(n)
        b = opti.parameter(n)
        w = opti.parameter(n)
        # a and b are given in units of their scale (set_data), and the sum is divided by the
        # number of samples: the QP is O(1) whatever the record.
        opti.minimize(ca.sumsqr(ca.sqrt(w) * (a + mu * b)) / ca.fmax(ca.sum1(w), 1.0))
        opti.subject_to(opti.bounded(0.0, mu, mu_max))
        opti.solver("qrqp", {"print_iter": False, "print_header": False, "print_info": False,
                             "error_on_fail": True})
        self._opti, self._mu, self._a, self._b, self._w = opti, mu, a, b, w

    def set_data(self, a: np.ndarray, b: np.ndarray) -> None:
        """The marched a(t) [N*m] and b(t) [N*m per unit mu_k] of the record."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        scale = float(np.max(np.abs(b))) or 1.0
        self._opti.set_value(self._a, a / scale)
        self._opti.set_value(self._b, b / scale)

    def solve(self, mask: np.ndarray) -> float:
        """mu_k [-] over the samples where ``mask`` is true."""
        self._opti.set_value(self._w, np.asarray(mask, dtype=float))
        sol = self._opti.solve()
        return float(sol.value(self._mu))


@lru_cache(maxsize=8)
def kinetic_fit(n: int) -> KineticFit:
    """A cached :class:`KineticFit` for ``n`` samples (one per record length per process)."""
    return KineticFit(n)


def mu_k_lstsq(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> float:
    """The same least squares with numpy (unbounded), for checks."""
    sel = np.asarray(mask, dtype=bool)
    sol, *_ = np.linalg.lstsq(np.asarray(b)[sel, None], -np.asarray(a)[sel], rcond=None)
    return float(sol[0])


@dataclass
class DampingEstimate:
    """Result of the joint (mu_k, k_t) fit.

    Attributes
    ----------
    mu_k : float
        Kinetic friction factor [-].
    k_t : float
        Viscous damping [1/s].
    residual_rms : float
        RMS of tau_hat(t_i, L) at the solution over the fitted samples [N*m].
    at_bound : bool
        True when k_t ends on one of its bounds (then it is not identified by the record).
    """

    mu_k: float
    k_t: float
    residual_rms: float
    at_bound: bool


def chebyshev_nodes(lo: float, hi: float, degree: int) -> np.ndarray:
    """Chebyshev points of the first kind on [lo, hi] (degree + 1 of them)."""
    k = np.arange(degree + 1)
    x = np.cos(np.pi * (2 * k + 1) / (2 * (degree + 1)))
    return 0.5 * (lo + hi) + 0.5 * (hi - lo) * x


class DampingFit:
    """Joint bounded NLS of mu_k and k_t on a Chebyshev surrogate of a(t; k_t).

    Parameters
    ----------
    march_a : callable
        k_t -> a(t) at the bit [N*m] (the march of the data with mu_k = 0).
    b : ndarray
        b(t) [N*m] (independent of k_t).
    mask : ndarray of bool
        Samples to fit.
    k_bounds : (float, float)
        Bounds on k_t [1/s].
    degree : int
        Degree of the Chebyshev interpolant in k_t.
    """

    def __init__(self, march_a: Callable[[float], np.ndarray], b: np.ndarray, mask: np.ndarray,
                 k_bounds: tuple[float, float] = (0.0, 1.0), degree: int = 6):
        lo, hi = (float(k) for k in k_bounds)
        if not 0 <= lo < hi:
            raise ValueError(f"k_t bounds must satisfy 0 <= lo < hi, got {k_bounds}")
        self.lo, self.hi, self.degree = lo, hi, degree
        sel = np.asarray(mask, dtype=bool)
        nodes = chebyshev_nodes(lo, hi, degree)
        values = np.stack([march_a(float(k))[sel] for k in nodes])  # (d+1, M)
        # Chebyshev coefficients per sample: values = V @ coef with V[j, m] = T_m(x_j)
        x = (2 * nodes - (lo + hi)) / (hi - lo)
        V = np.polynomial.chebyshev.chebvander(x, degree)
        coef = np.linalg.solve(V, values)  # (d+1, M)
        design = np.vstack([coef, np.asarray(b, dtype=float)[sel][None, :]])  # (d+2, M)
        # Scaled by the friction torque so that the objective is O(mu_k^2) for IPOPT.
        self.scale = float(np.mean(np.abs(b))) or 1.0
        design = design / self.scale
        self.gram = design @ design.T
        self.samples = int(sel.sum())
        self._opti = ca.Opti()
        self._vars = self._opti.variable(2)  # mu_k, k_t
        G = self._opti.parameter(degree + 2, degree + 2)
        xk = (2 * self._vars[1] - (lo + hi)) / (hi - lo)
        basis = [1, xk]
        for _ in range(2, degree + 1):
            basis.append(2 * xk * basis[-1] - basis[-2])
        u = ca.vertcat(*basis[: degree + 1], self._vars[0])
        self._opti.minimize(ca.mtimes([u.T, G, u]) / max(self.samples, 1))
        self._opti.subject_to(self._opti.bounded(0.0, self._vars[0], MU_MAX))
        self._opti.subject_to(self._opti.bounded(lo, self._vars[1], hi))
        self._opti.set_value(G, self.gram)
        self._opti.solver("ipopt", {"print_time": False,
                                    "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-12}})

    def solve(self, mu0: float, k0: float) -> DampingEstimate:
        """Solve from the start point (mu0, k0)."""
        self._opti.set_initial(self._vars, [mu0, min(max(k0, self.lo), self.hi)])
        sol = self._opti.solve()
        mu, k = (float(v) for v in sol.value(self._vars))
        obj = float(sol.value(self._opti.f))
        span = self.hi - self.lo
        at_bound = k <= self.lo + 1e-6 * span or k >= self.hi - 1e-6 * span
        rms = self.scale * float(np.sqrt(max(obj, 0.0)))
        return DampingEstimate(mu_k=mu, k_t=k, residual_rms=rms,
                               at_bound=at_bound)
