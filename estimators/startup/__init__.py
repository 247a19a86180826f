"""The start-up estimator: mu_s and mu_k from one start from rest, replayed through
DrillString.fmu (field data at 1-10 Hz, top-drive torque alone). See docs/drilling-log.md.

>>> from estimators.startup import estimate
>>> est = estimate(window)          # FrictionEstimate(method="startup", mu_s=..., mu_k=...)
>>> est.diagnostics["drive"]        # "controller" or "speed": which replay reproduced it
"""

from .estimator import MIN_DURATION, StartupConfig, estimate

__all__ = ["MIN_DURATION", "StartupConfig", "estimate"]
