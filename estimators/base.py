"""The one contract every estimator meets: ``estimate(record) -> FrictionEstimate``.

An estimator is given a :class:`harness.record.Record` (measured surface signals and the
well/string metadata an operator knows) and returns the friction factors the record
identifies, each with a 90% interval made from the estimator's own information
(``intervals``). A parameter the method estimates but this record does not identify is None,
with the reason in ``reasons``; a parameter the method never estimates is None without a
reason. A record the method cannot use at all raises :class:`EstimationError` naming why.
Diagnostics are method-specific (convergence history, samples used, residuals) and go into
``diagnostics``. How each estimator makes its intervals: docs/observer.md, docs/rdf.md,
docs/ml.md ("Intervals").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable

#: The friction parameters of the contract, in table order.
PARAMETERS = ("mu_s", "mu_k", "omega_c")
#: Nominal coverage of every interval.
INTERVAL_LEVEL = 0.90


class EstimationError(ValueError):
    """The record does not allow an estimate (e.g. no usable samples); the message says why."""


@dataclass
class FrictionEstimate:
    """Estimated side-force friction parameters, their intervals and why any is missing.

    Attributes
    ----------
    method : str
        ``"observer"``, ``"rdf"`` or ``"ml"``.
    mu_s, mu_k : float or None
        Static and kinetic friction factors [-]; None where the method does not estimate them
        or the record does not identify them (then ``reasons`` says why).
    omega_c : float or None
        Stick-band half width [rad/s]; None likewise.
    runtime : float
        Wall time of the estimate [s].
    diagnostics : dict
        Method-specific figures (arrays allowed), documented by each estimator.
    intervals : dict
        ``name -> (low, high)``: a ``level`` interval [units of the parameter] for every
        parameter returned (not None). Use it programmatically, e.g. to fix mu_k within its
        interval in another estimator: ``lo, hi = est.intervals["mu_k"]``.
    reasons : dict
        ``name -> why``: for every parameter the method estimates but returns as None, why
        this record does not identify it (one sentence).
    level : float
        Nominal coverage of the intervals (0.9).
    """

    method: str
    mu_s: float | None = None
    mu_k: float | None = None
    omega_c: float | None = None
    runtime: float = 0.0
    diagnostics: dict[str, Any] = field(default_factory=dict)
    intervals: dict[str, tuple[float, float]] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)
    level: float = INTERVAL_LEVEL

    def __post_init__(self) -> None:
        for name, value in ((n, getattr(self, n)) for n in PARAMETERS):
            if value is None:
                if name in self.intervals:
                    raise ValueError(f"{self.method}: {name} is None but has an interval")
                continue
            if name not in self.intervals:
                raise ValueError(f"{self.method}: {name} = {value} is returned without an "
                                 "interval")
            if name in self.reasons:
                raise ValueError(f"{self.method}: {name} = {value} is returned with a reason "
                                 "for not being identified")
        for name, (low, high) in self.intervals.items():
            if name not in PARAMETERS:
                raise ValueError(f"{self.method}: interval of unknown parameter {name!r}")
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ValueError(f"{self.method}: interval of {name} ({low}, {high}) must be "
                                 "finite with low <= high")
            self.intervals[name] = (float(low), float(high))
        bad = [n for n in self.reasons if n not in PARAMETERS]
        if bad:
            raise ValueError(f"{self.method}: reasons for unknown parameters {bad}")

    def as_dict(self) -> dict[str, Any]:
        """The scalar part, for tables and JSON: the estimates, intervals, reasons, runtime."""
        return {"method": self.method, "mu_s": self.mu_s, "mu_k": self.mu_k,
                "omega_c": self.omega_c, "runtime": self.runtime,
                "intervals": {k: [lo, hi] for k, (lo, hi) in self.intervals.items()},
                "reasons": dict(self.reasons), "level": self.level}


@dataclass
class EstimateDocument:
    """One estimator on one record as a run document keeps it (JSON both ways): the estimate's
    scalar part and its kept diagnostics, or the refusal.

    Attributes
    ----------
    ok : bool
        The method gave an estimate (numbers or None with reasons); False: it refused the
        record (``error``, ``error_type``).
    wall : float
        Wall time of the call [s].
    mu_s, mu_k, omega_c : float or None
        As in :class:`FrictionEstimate`.
    intervals : dict
        ``name -> (low, high)``.
    reasons : dict
        ``name -> why`` for every parameter not identified.
    runtime : float
        The estimator's own timing [s].
    diagnostics : dict
        The diagnostics the method's descriptor keeps (JSON-able).
    error, error_type : str or None
        Why the record was refused, and the exception's class name.
    """

    ok: bool
    wall: float = 0.0
    mu_s: float | None = None
    mu_k: float | None = None
    omega_c: float | None = None
    intervals: dict[str, tuple[float, float]] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)
    runtime: float = 0.0
    diagnostics: dict[str, Any] = field(default_factory=dict)
    error: str | None = None
    error_type: str | None = None

    @classmethod
    def of(cls, est: FrictionEstimate, wall: float,
           diagnostics: dict[str, Any]) -> "EstimateDocument":
        return cls(True, wall, est.mu_s, est.mu_k, est.omega_c, dict(est.intervals),
                   dict(est.reasons), est.runtime, diagnostics)

    @classmethod
    def refused(cls, exc: BaseException, wall: float) -> "EstimateDocument":
        return cls(False, wall, error=str(exc), error_type=type(exc).__name__)

    def value(self, name: str) -> float | None:
        """The estimate of a parameter (None: not returned)."""
        return getattr(self, name)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (the keys of the run documents ``runs/<id>.json``)."""
        if not self.ok:
            return {"ok": False, "error": self.error, "error_type": self.error_type,
                    "wall": self.wall}
        return {"ok": True, "mu_s": self.mu_s, "mu_k": self.mu_k, "omega_c": self.omega_c,
                "intervals": {k: [lo, hi] for k, (lo, hi) in self.intervals.items()},
                "reasons": dict(self.reasons), "runtime": self.runtime, "wall": self.wall,
                "diagnostics": self.diagnostics}

    @classmethod
    def from_dict(cls, doc: dict[str, Any]) -> "EstimateDocument":
        if not doc["ok"]:
            return cls(False, float(doc.get("wall", 0.0)), error=doc.get("error"),
                       error_type=doc.get("error_type"))
        return cls(True, float(doc.get("wall", 0.0)), doc.get("mu_s"), doc.get("mu_k"),
                   doc.get("omega_c"),
                   {k: (float(v[0]), float(v[1])) for k, v in doc.get("intervals", {}).items()},
                   dict(doc.get("reasons", {})), float(doc.get("runtime", 0.0)),
                   dict(doc.get("diagnostics", {})))


@dataclass
class Findings:
    """What a method computed for each parameter, and which of the values it withholds.

    A value the record does not identify is not returned: the parameter becomes None with its
    reason (:meth:`withhold`), and the value goes into the diagnostics as
    ``{name}_unidentified`` (:meth:`unidentified`), for whoever wants to see what the method
    would have said.

    Attributes
    ----------
    values : dict
        ``name -> value`` the method computed, in its units.
    reasons : dict
        ``name -> why`` of every withheld parameter.
    """

    values: dict[str, float]
    reasons: dict[str, str] = field(default_factory=dict)

    def withhold(self, names: str | Iterable[str], reason: str) -> None:
        """Not identified: each of ``names`` becomes None with ``reason`` (a later reason
        replaces an earlier one); its value is kept for :meth:`unidentified`."""
        for name in [names] if isinstance(names, str) else names:
            if name not in self.values:
                raise KeyError(f"cannot withhold {name!r}: the method computed only "
                               f"{', '.join(self.values)}")
            self.reasons[name] = reason

    @property
    def returned(self) -> dict[str, float | None]:
        """``name -> value``, None where withheld."""
        return {k: None if k in self.reasons else v for k, v in self.values.items()}

    def unidentified(self) -> dict[str, float | None]:
        """``{name}_unidentified -> value`` of every parameter: the value where withheld, else
        None (the diagnostics' keys)."""
        return {f"{k}_unidentified": v if k in self.reasons else None
                for k, v in self.values.items()}
