"""The paper's test cases (section VI-A) and its Tables II and III: one definition for all.

The comparison job (:mod:`workflows.compare`), the per-method accuracy benchmarks
(``benchmarks/observer_accuracy.py``, ``benchmarks/rdf_speed.py``), the ML study
(:mod:`workflows.ml_study`) and the tests read the cases, the record lengths, the noise level
and the paper's numbers from here.

- Cases: Well B with the bit at 2500 m (the FMU's defaults), set-point 60 rpm, omega_c 14 rpm;
  case 1 mu_s 0.34, mu_k 0.187 (Table II's caption), case 2 mu_s 0.45, mu_k 0.28 (Table III),
  case ``1-text`` mu_s 0.42, mu_k 0.29 (what the paper's text names for the first case).
- Noise: 10 dB SNR (the paper's "SNR 10") on every measured channel, the signal power measured
  over the record (``harness.add_noise``); 75 noise seeds per case (0..74).
- Record lengths: 600 s from rest for the adaptive observer (the length it needs,
  docs/observer.md), 120 s from rest for the RDF and the ML estimator (docs/design.md section 3; the
  ML networks were trained on 120 s records).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from estimators.methods import (HYBRID_ROWS, LONG_RECORD_S, NAMES, PAPER_METHODS, SHORT_RECORD_S,
                                row_titles, table_rows)
from harness.well import Well

#: omega_c of every case [rad/s] (14 rpm).
OMEGA_C = 14.0 * math.pi / 30.0
#: Bit depth (MD) of the cases [m]; the FMU's default.
CASE_DEPTH = 2500.0
#: The paper's noise level [dB].
SNR_DB = 10.0
#: The paper's number of noisy runs per case.
N_RUNS = 75
#: Record length of the adaptive observer [s] (the methods' "long" record).
OBSERVER_DURATION = LONG_RECORD_S
#: Record length of the RDF and ML estimators [s] (the methods' "short" record).
SHORT_DURATION = SHORT_RECORD_S
#: Sample rate of every record [Hz].
SAMPLE_RATE = 100.0
#: The paper's three estimators, in the tables' order (the comparison's default).
METHODS = PAPER_METHODS
#: Every method the comparison can run (:data:`estimators.methods.METHODS`): the paper's three,
#: their combination (paper VI-D) and the industry baseline (``./build.sh demo`` runs all five).
ALL_METHODS = NAMES
#: The hybrid's mu_s candidates, reported as rows of their own: row name -> source.
HYBRID_CANDIDATES = HYBRID_ROWS
#: The rows of the tables, in order.
TABLE_ROWS = table_rows()
#: Row -> title.
METHOD_NAMES = row_titles()
PARAMETERS = ("mu_s", "mu_k")


@dataclass(frozen=True)
class Case:
    """One test case: its name, the true friction factors and where the paper gives it."""

    name: str
    mu_s: float
    mu_k: float
    source: str

    @property
    def start_values(self) -> dict[str, float]:
        """FMU start values of the case (the rest are Well B defaults: 2500 m, 14 rpm)."""
        return {"mu_s": self.mu_s, "mu_k": self.mu_k}

    @property
    def true(self) -> dict[str, float]:
        return {"mu_s": self.mu_s, "mu_k": self.mu_k}

    def label(self) -> str:
        return f"{self.name} ({self.mu_s:g} / {self.mu_k:g})"


CASES: dict[str, Case] = {
    "1": Case("1", 0.34, 0.187, "Table II caption"),
    "2": Case("2", 0.45, 0.28, "Table III caption"),
    "1-text": Case("1-text", 0.42, 0.29, "section VI-A text (the first case as the text names it)"),
}

#: Tables II and III of the paper: case -> method -> parameter -> (mean, std); None where the
#: method gives no estimate ("N.A." for the RDF's mu_s). The paper has no numbers for 1-text.
PAPER: dict[str, dict[str, dict[str, tuple[float, float] | None]]] = {
    "1": {"observer": {"mu_s": (0.358, 0.02), "mu_k": (0.192, 0.01)},
          "rdf": {"mu_s": None, "mu_k": (0.1892, 0.03)},
          "ml": {"mu_s": (0.332, 0.023), "mu_k": (0.19, 0.01)}},
    "2": {"observer": {"mu_s": (0.50, 0.015), "mu_k": (0.289, 0.01)},
          "rdf": {"mu_s": None, "mu_k": (0.287, 0.03)},
          "ml": {"mu_s": (0.463, 0.03), "mu_k": (0.285, 0.02)}},
}


def case_well() -> Well:
    """The string and survey of every case: Well B with the bit at :data:`CASE_DEPTH`, the
    FMU's declared start values."""
    from harness.model_variables import plant_start

    return Well.from_parameters(plant_start)


def case(name: str) -> Case:
    """A case by name ("1", "2", "1-text")."""
    try:
        return CASES[name]
    except KeyError:
        raise KeyError(f"unknown case {name!r}; choose from {sorted(CASES)}") from None


def paper(case_name: str, method: str, parameter: str) -> tuple[float, float] | None:
    """The paper's (mean, std) for a cell of Tables II/III, or None where it has none."""
    return PAPER.get(case_name, {}).get(method, {}).get(parameter)
