"""Machine-learning estimator (Algorithm 3): spectral features of tau_m and a torch network."""

from .features import (
    FEATURE_DEFINITION, FEATURE_NAMES, RecordFeatures, SpectralPeaks, amplitude_spectrum,
    dominant_peaks, mean_pipe_inclination, record_features,
)

__all__ = ["FEATURE_DEFINITION", "FEATURE_NAMES", "RecordFeatures", "SpectralPeaks",
           "amplitude_spectrum", "dominant_peaks", "mean_pipe_inclination", "record_features"]
