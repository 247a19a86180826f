"""The combined methodology (paper VI-D): mu_k from the RDF fixed into a replay of the record's
start-up, the observer's and a network's mu_s, the mu_s candidates combined by their
intervals. See docs/hybrid.md.

>>> from estimators.hybrid import estimate
>>> est = estimate(record)       # FrictionEstimate(method="hybrid", mu_s=..., mu_k=...)
>>> est.diagnostics["sources"]   # {"mu_k": "rdf", "mu_s": "replay | mu_k"}
"""

from .combine import Candidate, combine
from .estimator import HYBRID_MODEL, HybridConfig, estimate

__all__ = ["Candidate", "HYBRID_MODEL", "HybridConfig", "combine", "estimate"]
