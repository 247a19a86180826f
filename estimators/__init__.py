"""Friction-factor estimators; each offers ``estimate(record, config=None) -> FrictionEstimate``.

The list of methods, and what each takes and returns, is :mod:`estimators.methods`.
"""

from __future__ import annotations

from typing import Callable

from .base import EstimationError, FrictionEstimate
from .methods import METHODS, NAMES, Method, method

__all__ = ["ESTIMATORS", "EstimationError", "FrictionEstimate", "METHODS", "Method",
           "get_estimator", "method"]

#: The methods' names (:data:`estimators.methods.METHODS`): the paper's three, their
#: combination (paper VI-D) and the industry baseline.
ESTIMATORS = NAMES


def get_estimator(name: str) -> Callable[..., FrictionEstimate]:
    """The ``estimate`` function of the method ``name`` (one of :data:`ESTIMATORS`), imported
    on first use (the methods pull in the FMU runner, CasADi or torch). For a method's config,
    records and the rest: :func:`estimators.methods.method`."""
    return method(name).estimate
