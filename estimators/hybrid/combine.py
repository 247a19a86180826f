"""Combining estimates of one parameter from several sources by their intervals.

Each candidate is a value with a 90% interval (or None with the reason). A candidate marked
``decisive`` identifies the parameter on its own (the observer's start-up breakaway at full
weight: within 1% on clean records, docs/observer.md) and is then used alone; its interval
stays its own. Otherwise the combination is
the precision-weighted mean, weights 1/sigma_i^2 with sigma_i the candidate's interval
half-width over z_0.95 = 1.645 (the interval of a normal error). Its interval is the
weighted mean of the candidates' intervals with the same weights: it holds the truth whenever
every candidate's does, so it is never narrower than the candidates justify (the candidates'
errors share causes, e.g. the same mu_k, and are not independent). Candidates whose intervals
do not overlap contradict each other: at least one is wrong and nothing tells which, so the
combination is None with both values in the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

#: z of the two-sided 90% normal interval.
Z90 = 1.6448536269514722


@dataclass(frozen=True)
class Candidate:
    """One source's estimate of a parameter.

    Attributes
    ----------
    source : str
        Where it comes from (e.g. ``"observer | mu_k"``: the observer with mu_k given).
    value : float or None
        The estimate [units of the parameter]; None when the source identifies nothing.
    interval : (float, float) or None
        Its 90% interval; None exactly when ``value`` is None.
    reason : str
        Why ``value`` is None ("" otherwise).
    runtime : float
        Wall time of the source [s].
    decisive : bool
        The source identifies the parameter on its own (module docstring).
    """

    source: str
    value: float | None
    interval: tuple[float, float] | None = None
    reason: str = ""
    runtime: float = 0.0
    decisive: bool = False

    def __post_init__(self) -> None:
        if (self.value is None) != (self.interval is None):
            raise ValueError(f"{self.source}: a value needs an interval and None none")
        if self.value is None and not self.reason:
            raise ValueError(f"{self.source}: None needs a reason")

    @property
    def sigma(self) -> float:
        """The interval's half-width over z_0.95 [units of the parameter]."""
        assert self.interval is not None
        return max((self.interval[1] - self.interval[0]) / (2.0 * Z90), 1e-12)


@dataclass(frozen=True)
class Combined:
    """The combination of a parameter's candidates.

    Attributes
    ----------
    value : float or None
    interval : (float, float) or None
    source : str
        The sources used, joined by " + " ("" when None).
    weights : dict
        ``source -> weight`` (summing to 1) of the candidates used.
    reason : str
        Why ``value`` is None ("" otherwise).
    """

    value: float | None
    interval: tuple[float, float] | None
    source: str
    weights: dict[str, float]
    reason: str = ""


def combine(candidates: Sequence[Candidate], name: str = "mu_s") -> Combined:
    """Combine ``candidates`` of the parameter ``name`` (module docstring)."""
    usable = [c for c in candidates if c.value is not None]
    decisive = [c for c in usable if c.decisive]
    if decisive:
        usable = decisive
    if not usable:
        why = "; ".join(f"{c.source}: {c.reason}" for c in candidates) or "no source"
        return Combined(None, None, "", {}, f"no source identifies {name} ({why})")
    for i, a in enumerate(usable):
        for b in usable[i + 1:]:
            assert a.interval is not None and b.interval is not None
            if a.interval[1] < b.interval[0] or b.interval[1] < a.interval[0]:
                return Combined(
                    None, None, "", {},
                    f"the sources contradict each other: {a.source} gives {name} {a.value:.4f} "
                    f"({a.interval[0]:.4f} to {a.interval[1]:.4f}), {b.source} {b.value:.4f} "
                    f"({b.interval[0]:.4f} to {b.interval[1]:.4f}); at least one does not hold "
                    "for this record")
    w = [1.0 / c.sigma**2 for c in usable]
    total = sum(w)
    weights = {c.source: wi / total for c, wi in zip(usable, w)}
    value = sum(wi * float(c.value) for c, wi in zip(usable, w)) / total  # type: ignore[arg-type]
    lo = sum(wi * c.interval[0] for c, wi in zip(usable, w)) / total  # type: ignore[index]
    hi = sum(wi * c.interval[1] for c, wi in zip(usable, w)) / total  # type: ignore[index]
    return Combined(value, (min(lo, value), max(hi, value)), " + ".join(c.source for c in usable),
                    weights)
