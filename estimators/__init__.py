"""Friction-factor estimators; each offers ``estimate(record) -> FrictionEstimate``."""

from .base import EstimationError, FrictionEstimate

__all__ = ["EstimationError", "FrictionEstimate"]
