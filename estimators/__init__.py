"""Friction-factor estimators; each offers ``estimate(record) -> FrictionEstimate``."""

from __future__ import annotations

from typing import Callable

from .base import EstimationError, FrictionEstimate

__all__ = ["ESTIMATORS", "EstimationError", "FrictionEstimate", "get_estimator"]

#: The methods :func:`get_estimator` knows: the paper's three, their combination (paper VI-D)
#: and the industry baseline.
ESTIMATORS = ("observer", "rdf", "ml", "hybrid", "baseline")


def get_estimator(method: str) -> Callable[..., FrictionEstimate]:
    """The ``estimate`` function of ``method`` (one of :data:`ESTIMATORS`), imported
    on first use (the methods pull in the FMU runner, CasADi or torch)."""
    if method == "observer":
        from .observer import estimate
    elif method == "rdf":
        from .rdf import estimate
    elif method == "ml":
        from .ml.estimator import estimate
    elif method == "hybrid":
        from .hybrid import estimate
    elif method == "baseline":
        from .baseline import estimate
    else:
        raise ValueError(f"unknown method {method!r}: {', '.join(ESTIMATORS)}")
    return estimate
