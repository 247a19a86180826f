"""The one contract every estimator meets: ``estimate(record) -> FrictionEstimate``.

An estimator is given a :class:`harness.record.Record` (measured surface signals and the
well/string metadata an operator knows) and returns the friction factors it can estimate;
the others are ``None``. Diagnostics are method-specific (convergence history, samples used,
residuals) and go into ``diagnostics``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


class EstimationError(ValueError):
    """The record does not allow an estimate (e.g. no usable samples); the message says why."""


@dataclass
class FrictionEstimate:
    """Estimated side-force friction parameters.

    Attributes
    ----------
    method : str
        ``"observer"``, ``"rdf"`` or ``"ml"``.
    mu_s, mu_k : float or None
        Static and kinetic friction factors [-]; None where the method cannot estimate them.
    omega_c : float or None
        Stick-band half width [rad/s]; None where the method does not estimate it.
    runtime : float
        Wall time of the estimate [s].
    diagnostics : dict
        Method-specific figures (arrays allowed), documented by each estimator.
    """

    method: str
    mu_s: float | None = None
    mu_k: float | None = None
    omega_c: float | None = None
    runtime: float = 0.0
    diagnostics: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, float | str | None]:
        """The scalar part, for tables and JSON."""
        return {"method": self.method, "mu_s": self.mu_s, "mu_k": self.mu_k,
                "omega_c": self.omega_c, "runtime": self.runtime}
