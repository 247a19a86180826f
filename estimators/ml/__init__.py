"""Machine-learning estimator (Algorithm 3): spectral features of tau_m and a torch network.

Modules: ``features`` (the inputs), ``network`` (sigmoid MLP, training), ``training`` (k-fold
CV of the architecture), ``model_io`` (npz + json model files), ``estimator``
(``estimate(record) -> FrictionEstimate``), ``datasets`` (FMU campaigns -> feature tables),
``study`` (the section VI-C study and Tables II/III). See docs/ml.md.

``estimate``, ``load_model`` and ``save_model`` are imported on first use (they need torch).
"""

from typing import Any

from .features import (
    FEATURE_DEFINITION, FEATURE_NAMES, RecordFeatures, SpectralPeaks, amplitude_spectrum,
    dominant_peaks, mean_pipe_inclination, record_features,
)

__all__ = ["FEATURE_DEFINITION", "FEATURE_NAMES", "RecordFeatures", "SpectralPeaks",
           "amplitude_spectrum", "dominant_peaks", "estimate", "load_model",
           "mean_pipe_inclination", "record_features", "save_model"]


def __getattr__(name: str) -> Any:
    if name == "estimate":
        from .estimator import estimate

        return estimate
    if name in ("load_model", "save_model"):
        from . import model_io

        return getattr(model_io, name)
    raise AttributeError(f"module 'estimators.ml' has no attribute '{name}'")
