"""One FMU run made into a :class:`~harness.record.Record` (and its ground truth).

The FMU is loaded once per process (:func:`harness.fmu.get_runner`) and its instance reused:
each call resets it, sets the start values and simulates, as in fmpy's efficient-loop example.
"""

from __future__ import annotations

import math
import os
from typing import Any, Mapping

from .fmu import (MAX_SAMPLES, FmuRunner, InputFunction, StartValue, check_samples, get_runner,
                  require_variables)
from .noise import NoiseSpec, SnrSpec, add_noise
from .record import MEASURED_CHANNELS, TRUTH_CHANNELS, UNKNOWNS, GroundTruth, Record

FRICTION = ("mu_s", "mu_k", "omega_c")
__all__ = ["FRICTION", "MAX_SAMPLES", "sample_step", "simulate", "simulate_with_truth",
           "whole_samples"]


def whole_samples(duration: float, sample_rate: float, what: str = "stop_time") -> int:
    """``duration`` [s] in samples at ``sample_rate`` [Hz] (at least one); refused, naming
    ``what``, unless a whole number, or when the record would hold more than
    :data:`~harness.fmu.MAX_SAMPLES` (checked before anything is allocated)."""
    if not (math.isfinite(sample_rate) and sample_rate > 0):
        raise ValueError(f"sample_rate must be positive and finite, got {sample_rate}")
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"{what} must be positive and finite, got {duration}")
    check_samples(int(min(duration * sample_rate, 1e300)) + 1,
                  f"{what} {duration:g} s at {sample_rate:g} Hz")
    n = round(duration * sample_rate)
    if n < 1 or abs(n - duration * sample_rate) > 1e-9 * max(1.0, n):
        raise ValueError(
            f"{what} {duration} s is not a whole number of samples at {sample_rate} Hz"
        )
    return int(n)


def sample_step(stop_time: float, sample_rate: float) -> float:
    """Communication step [s] for ``sample_rate`` [Hz]; checks that stop_time is whole samples
    and the record at most :data:`~harness.fmu.MAX_SAMPLES` long."""
    whole_samples(stop_time, sample_rate)
    return 1.0 / sample_rate


def _noting(inputs: InputFunction, seen: set[str]) -> InputFunction:
    """``inputs`` that also adds the names it sets to ``seen``."""

    def noted(t: float) -> Mapping[str, float]:
        values = inputs(t)
        seen.update(values)
        return values

    return noted


def simulate_with_truth(
    start_values: Mapping[str, StartValue] | None = None,
    stop_time: float = 120.0,
    sample_rate: float = 100.0,
    *,
    fmu: str | os.PathLike | FmuRunner | None = None,
    snr_db: SnrSpec | None = None,
    seed: int = 0,
    noise: NoiseSpec | None = None,
    tau_surface: bool = True,
    inputs: InputFunction | None = None,
    meta: Mapping[str, Any] | None = None,
) -> tuple[Record, GroundTruth]:
    """Run the plant FMU once; return the measured record and its ground truth.

    Parameters
    ----------
    start_values : mapping, optional
        FMU start values by name, SI units (e.g. ``{"mu_s": 0.45, "mu_k": 0.28,
        "bitDepth": 2700.0}``); unset parameters keep the FMU's defaults (Well B, case 1).
    stop_time : float
        Record length [s]; a whole number of samples.
    sample_rate : float
        Samples per second [Hz]; the FMU's communication step is 1/sample_rate.
    fmu : path or FmuRunner, optional
        The FMU (default ``dist/DrillString.fmu``); a path uses this process's cached runner.
    snr_db, seed : optional
        Add noise at this SNR [dB] with this seed (see :func:`harness.noise.add_noise`).
    noise : NoiseSpec, optional
        Alternative to ``snr_db``: noise settings (with ``channels``); ``seed`` is used with it.
    tau_surface : bool
        Include the surface torque channel (a torque sub) in the record.
    inputs : callable, optional
        ``inputs(t) -> {name: value}`` set before the step that starts at t (e.g. an omega_sp
        schedule [rad/s]); its ``__name__`` is noted in ``record.meta["inputs"]`` and the
        names it set in ``record.meta["input_names"]`` (the estimators refuse a ``tau_bit``
        schedule: they model the string off bottom).
    meta : mapping, optional
        Extra JSON-able metadata for ``record.meta``.

    Returns
    -------
    (Record, GroundTruth)
        The truth's ``clean`` holds the noise-free channels when noise was added.
    """
    if snr_db is not None and noise is not None:
        raise ValueError("give either snr_db or noise, not both")
    runner = fmu if isinstance(fmu, FmuRunner) else get_runner(fmu)
    step = sample_step(stop_time, sample_rate)
    start = dict(start_values or {})
    measured = [c for c in MEASURED_CHANNELS if tau_surface or c != "tau_surface"]
    require_variables(runner.md, runner.fmu_path, [*measured, *TRUTH_CHANNELS, "omega_sp"],
                      "a simulation of the plant")
    seen: set[str] = set()
    out = runner.run(start, stop_time=stop_time, step=step, outputs=measured + list(TRUTH_CHANNELS),
                     inputs=_noting(inputs, seen) if inputs is not None else None)
    params = runner.parameter_values()
    extra = dict(meta or {})
    if inputs is not None:
        extra.setdefault("inputs", getattr(inputs, "__name__", "custom"))
        extra.setdefault("input_names", sorted(seen))
    else:  # the constant set-point the run used: a replay of the record needs it
        extra.setdefault("omega_sp", float(runner.get_real(["omega_sp"])[0]))
    record = Record(
        time=out.time,
        tau_m=out["tau_m"],
        omega_td=out["omega_td"],
        tau_surface=out["tau_surface"] if tau_surface else None,
        sample_rate=float(sample_rate),
        start_values=start,
        parameters={k: v for k, v in params.items() if k not in UNKNOWNS},
        calculated=out.calculated,
        true_friction={k: float(params[k]) for k in FRICTION},
        fmu_guid=runner.guid,
        meta=extra,
    )
    truth = GroundTruth(
        time=out.time,
        omega_bit=out["omega_bit"],
        min_omega=out["min_omega"],
        stuck_fraction=out["stuck_fraction"],
    )
    if noise is not None:
        snr_db = noise.snr_db
    if snr_db is not None:
        noisy = add_noise(record, snr_db, seed, noise.channels if noise is not None else None)
        truth.clean = {c: record.channel(c) for c in noisy.noise["snr_db"]}
        record = noisy
    return record, truth


def simulate(
    start_values: Mapping[str, StartValue] | None = None,
    stop_time: float = 120.0,
    sample_rate: float = 100.0,
    **kwargs: Any,
) -> Record:
    """Run the plant FMU once and return the measured :class:`Record` (no ground truth).

    Same arguments as :func:`simulate_with_truth`. Example::

        rec = simulate({"mu_s": 0.45, "mu_k": 0.28}, stop_time=120.0, sample_rate=100.0,
                       snr_db=10.0, seed=3)
    """
    return simulate_with_truth(start_values, stop_time, sample_rate, **kwargs)[0]
