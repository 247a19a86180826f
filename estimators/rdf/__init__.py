"""Recursive Dynamics Framework estimator (paper section IV, Algorithm 2).

Sideways marching of the wave equation from the surface signals to the bit (:mod:`.march`),
CasADi least squares for mu_k (and optionally k_t) (:mod:`.fit`), the omega_c dichotomy with a
noise-derived threshold (:mod:`.search`), signal conditioning (:mod:`.signals`), an excitation
that makes omega_c identifiable (:mod:`.excitation`) and the S-curve figure (:mod:`.plot`).
See docs/rdf.md.

>>> from estimators.rdf import estimate
>>> est = estimate(record)          # FrictionEstimate(method="rdf", mu_k=..., omega_c=...)
"""

from .estimator import RdfConfig, estimate, with_config
from .excitation import (OMEGA_C_EXCITATION_DURATION, OMEGA_C_SEQUENCE, SetpointDescent,
                         omega_c_excitation)
from .fit import DampingFit, KineticFit, mu_k_lstsq
from .march import MarchGrid, MarchResult, fractional_weights, friction_derivative, march
from .search import EpsilonModel, OmegaCSearch, SCurve, dichotomy

__all__ = [
    "DampingFit", "EpsilonModel", "KineticFit", "MarchGrid", "MarchResult",
    "OMEGA_C_EXCITATION_DURATION", "OMEGA_C_SEQUENCE", "OmegaCSearch", "RdfConfig", "SCurve",
    "SetpointDescent", "dichotomy", "estimate", "fractional_weights", "friction_derivative",
    "march", "mu_k_lstsq", "omega_c_excitation", "with_config",
]
