"""Machine-learning estimator (Algorithm 3): spectral features of tau_m and a torch network."""

from .features import FEATURE_DEFINITION, SpectralPeaks, amplitude_spectrum, dominant_peaks

__all__ = ["FEATURE_DEFINITION", "SpectralPeaks", "amplitude_spectrum", "dominant_peaks"]
