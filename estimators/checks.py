"""The record checks every estimator runs first, in one place.

:func:`check_record` refuses, with an :class:`~estimators.base.EstimationError` of one line
that names the problem and where it is, a record that

- lacks a channel the method reads (``tau_surface`` for the RDF, ...);
- holds non-finite samples (NaN, inf) in the time or a channel it reads: how many, in which
  channel, at which times;
- is not uniformly sampled at its ``sample_rate``: a gap (the time jumps), time going back, or
  another rate; where;
- is shorter than the method's minimum (in seconds, or in samples via :func:`require_samples`);
- lacks well/string metadata the method needs: every missing parameter by name (the string
  sections, survey and normal-force model a :class:`harness.well.Well` is built from, plus the
  method's own, e.g. ``omega_c``, ``k_t``, ``J_TD``);
- was simulated with the bit on bottom (a ``tau_bit`` start value other than 0, or a
  ``tau_bit`` input schedule): every method models the string off bottom, tau = 0 at the bit,
  and would take the bit torque for side-force friction.

Estimators never fill in missing metadata with defaults (Well B's or any other): a record
that does not say what the string is cannot be estimated.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from harness.well import Well, well_parameter_names

from .base import EstimationError

#: Relative tolerance on the sample interval before a step counts as a gap or another rate.
STEP_TOLERANCE = 1e-6
#: At most this many times are listed in a message.
LISTED = 3


@dataclass(frozen=True)
class Requirements:
    """What a method needs of a record.

    Attributes
    ----------
    method : str
        The method's name, as messages say it ("the observer", "the RDF", "the ML estimator").
    channels : tuple of str
        Measured channels it reads.
    parameters : tuple of str
        Metadata it needs besides the well's (e.g. ``omega_c``, ``k_t``, ``J_TD``).
    well : bool
        Whether it needs the string and survey (:func:`harness.well.well_parameter_names`).
    min_duration : float or None
        Shortest record it accepts [s].
    """

    method: str
    channels: tuple[str, ...]
    parameters: tuple[str, ...] = ()
    well: bool = True
    min_duration: float | None = None


def _times(t: np.ndarray, idx: np.ndarray) -> str:
    shown = ", ".join(f"{t[i]:.6g}" for i in idx[:LISTED]) if t is not None else ""
    more = f" and {idx.size - LISTED} more" if idx.size > LISTED else ""
    return f"t = {shown} s{more}"


def check_finite(record: Any, channels: Sequence[str], method: str) -> None:
    """Refuse non-finite samples in ``time`` or in ``channels``: count, channel, where."""
    t = np.asarray(record.time, dtype=float)
    bad_t = np.flatnonzero(~np.isfinite(t))
    if bad_t.size:
        raise EstimationError(
            f"{bad_t.size} non-finite time stamp(s) at sample {', '.join(map(str, bad_t[:LISTED]))}"
            f": {method} needs a finite, uniformly sampled time")
    for ch in channels:
        x = np.asarray(record.channel(ch), dtype=float)
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            kinds = sorted({"NaN" if np.isnan(x[i]) else "inf" for i in bad[:100]})
            raise EstimationError(
                f"{ch} has {bad.size} non-finite sample(s) ({'/'.join(kinds)}) at "
                f"{_times(t, bad)} (sample {bad[0]}{' on' if bad.size > 1 else ''}): {method} "
                f"needs every sample of {ch}; cut the record there or fill the samples in")


def check_sampling(record: Any, method: str) -> float:
    """Refuse a record that is not uniformly sampled at its ``sample_rate`` (a gap, time going
    back, another rate), naming where; returns the sample rate [Hz]."""
    fs = float(record.sample_rate)
    t = np.asarray(record.time, dtype=float)
    if t.size < 2:
        raise EstimationError(f"the record has {t.size} sample(s); {method} needs a time series")
    dt = 1.0 / fs
    steps = np.diff(t)
    tol = STEP_TOLERANCE * dt + 1e-12 * float(np.max(np.abs(t)))
    bad = np.flatnonzero(np.abs(steps - dt) > tol)
    if bad.size == 0:
        return fs
    back = np.flatnonzero(steps <= 0)
    i = int(back[0]) if back.size else int(bad[0])
    where = f"from t = {t[i]:.6g} s to {t[i + 1]:.6g} s (samples {i}-{i + 1})"
    if steps[i] <= 0:
        what = f"time goes back or stands still {where}"
    elif steps[i] > dt:
        what = f"the time jumps by {steps[i]:.6g} s {where}: a gap"
    else:
        what = f"the samples come every {steps[i]:.6g} s {where}"
    more = f" ({bad.size} such steps)" if bad.size > 1 else ""
    raise EstimationError(f"{what}{more}, where the record's sample rate {fs:g} Hz means "
                          f"{dt:.6g} s; {method} needs uniform sampling: split the record at "
                          "the gap or resample it")


def well_parameters(record: Any) -> list[str]:
    """The well/string parameters of a record's string (as many intermediate sections as its
    ``nMidSections`` says, 0 when it does not say; mudDensity when it is softString)."""
    return well_parameter_names(record.parameter)


def missing_parameters(record: Any, names: Sequence[str]) -> list[str]:
    """The names in ``names`` the record's metadata does not hold."""
    out = []
    for name in names:
        try:
            record.parameter(name)
        except KeyError:
            out.append(name)
    return out


def check_parameters(record: Any, req: Requirements) -> None:
    """Refuse a record without the metadata ``req`` needs, naming every missing parameter."""
    names = (well_parameters(record) if req.well else []) + list(req.parameters)
    missing = missing_parameters(record, names)
    if missing:
        shown = ", ".join(missing[:12]) + (f" and {len(missing) - 12} more" if len(missing) > 12
                                           else "")
        raise EstimationError(
            f"the record has no {shown}: {req.method} needs the string's geometry, survey and "
            f"{', '.join(req.parameters) or 'normal-force model'} in the record's parameters "
            "(estimators never assume default values)")


def require_duration(record: Any, minimum: float, method: str, why: str = "") -> None:
    """Refuse a record shorter than ``minimum`` seconds."""
    if record.duration < minimum:
        raise EstimationError(f"the record lasts {record.duration:g} s; {method} needs at "
                              f"least {minimum:g} s{why}")


def require_samples(record: Any, minimum: int, method: str, why: str = "") -> None:
    """Refuse a record of fewer than ``minimum`` samples."""
    n = int(np.size(record.time))
    if n < minimum:
        raise EstimationError(f"the record has {n} samples ({record.duration:g} s); {method} "
                              f"needs at least {minimum}{why}")


def well_of(record: Any, method: str) -> Well:
    """The record's :class:`harness.well.Well`; a value it rejects (a section longer than the
    bit depth, ID >= OD, a survey that does not reach the bit, an unreadable survey file) is
    an :class:`EstimationError` naming it."""
    try:
        return Well.from_record(record)
    except (ValueError, OSError) as exc:
        raise EstimationError(f"the record's well/string metadata is not usable by {method}: "
                              f"{exc}") from exc


def check_off_bottom(record: Any, method: str) -> None:
    """Refuse a record simulated with a torque at the bit (DrillString's input ``tau_bit``:
    its start value, or the names a simulation's input schedule set, ``meta["input_names"]``)."""
    tau_bit = record.start_values.get("tau_bit", 0.0)
    scheduled = "tau_bit" in record.meta.get("input_names", ())
    if scheduled or float(tau_bit) != 0.0:
        given = "a tau_bit input schedule" if scheduled else f"tau_bit = {float(tau_bit):g} N*m"
        raise EstimationError(f"the record was simulated with the bit on bottom ({given}): "
                              f"{method} models the string off bottom (no torque at the bit) "
                              "and would take the bit torque for side-force friction")


def check_record(record: Any, req: Requirements) -> float:
    """Every check of the module docstring, in that order; returns the sample rate [Hz]."""
    missing = [c for c in req.channels if c not in record.channels]
    if missing:
        raise EstimationError(f"the record has no {', '.join(missing)}, which {req.method} "
                              f"reads (it has {', '.join(record.channels)})")
    check_finite(record, req.channels, req.method)
    fs = check_sampling(record, req.method)
    if req.min_duration is not None:
        require_duration(record, req.min_duration, req.method)
    check_parameters(record, req)
    check_off_bottom(record, req.method)
    return fs
