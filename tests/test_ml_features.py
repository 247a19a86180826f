"""Spectral features on synthetic signals whose peaks are known exactly."""

from __future__ import annotations

import numpy as np
import pytest

from estimators.base import EstimationError
from estimators.ml import dominant_peaks

T = np.arange(0.0, 120.0, 0.01)


@pytest.mark.parametrize("f1,a1,f2,a2", [(0.1667, 5000.0, 0.5123, 2000.0), (0.231, 900.0, 0.0813, 700.0),
                                          (1.37, 3000.0, 2.9, 2999.0)])
def test_sum_of_sinusoids_gives_its_two_largest_components(f1, a1, f2, a2):
    rng = np.random.default_rng(3)
    y = (12000.0 + a1 * np.sin(2 * np.pi * f1 * T + 0.4) + a2 * np.sin(2 * np.pi * f2 * T + 1.1)
         + 0.3 * min(a1, a2) * np.sin(2 * np.pi * 4.2 * T) + 10.0 * rng.standard_normal(T.size))
    p = dominant_peaks(T, y)
    big, small = ((f1, a1), (f2, a2)) if a1 >= a2 else ((f2, a2), (f1, a1))
    bin_hz = 1.0 / 100.0  # the analysed part is 100 s long
    assert p.freq_1 == pytest.approx(big[0], abs=0.01 * bin_hz + 1e-4)
    assert p.freq_2 == pytest.approx(small[0], abs=0.01 * bin_hz + 1e-4)
    assert p.gain_1 == pytest.approx(big[1], rel=2e-3)
    assert p.gain_2 == pytest.approx(small[1], rel=2e-3)


def test_only_the_part_after_t_start_counts():
    y = np.where(T < 20.0, 50000.0 * np.sin(2 * np.pi * 0.7 * T), 0.0)
    y = y + 1000.0 * np.sin(2 * np.pi * 0.2 * T) + 400.0 * np.sin(2 * np.pi * 0.45 * T)
    p = dominant_peaks(T, y)
    assert p.freq_1 == pytest.approx(0.2, abs=1e-3) and p.freq_2 == pytest.approx(0.45, abs=1e-3)


def test_records_without_features_get_a_clear_error():
    with pytest.raises(EstimationError, match="at least"):
        dominant_peaks(T[:3000], np.sin(T[:3000]))  # 30 s: too short after t_start
    with pytest.raises(EstimationError, match="flat"):
        dominant_peaks(T, np.full(T.size, 15000.0))
    with pytest.raises(EstimationError, match="non-finite"):
        dominant_peaks(T, np.where(T > 50, np.nan, 1.0))
