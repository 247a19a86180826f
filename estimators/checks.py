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
  and would take the bit torque for side-force friction;
- cannot be friction on this string (:func:`check_physics`, against the well's own scales):
  sampled too slowly to see its lowest torsional mode; a channel that does not move; a speed
  beyond the model's range or the string turning backwards; a torque of the wrong sign, far
  below the string's own damping torque at its speed, or far above what a friction factor of
  1 gives (a torque in another unit, negated or swapped channels).

Estimators never fill in missing metadata with defaults (Well B's or any other): a record
that does not say what the string is cannot be estimated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from harness.well import Well, well_parameter_names

from .base import EstimationError

#: Relative tolerance on the sample interval before a step counts as a gap or another rate.
STEP_TOLERANCE = 1e-6
#: At most this many times are listed in a message.
LISTED = 3
#: A channel whose peak-to-peak range is below this share of its largest magnitude does not
#: move (a held value, a zeroed or disconnected sensor).
FLAT_SHARE = 1e-9
#: A mean torque below this share of the string's damping torque at the record's mean speed
#: cannot be the string's: friction only adds to the damping (mean over a record: the
#: inertial torque of a stationary oscillation averages out, a start-up's adds to it).
DAMPING_SHARE = 0.5
#: A mean torque above this many times the largest the model allows (friction factor 1 over
#: the whole string, plus the damping and the inertia brought to the mean speed) cannot be.
CEILING_FACTOR = 1.5
#: The controlModes whose input is a measured channel, which may then be constant.
INPUT_CHANNELS = {"torqueInput": "tau_m", "speedInput": "omega_td"}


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
        well = Well.from_record(record)
        well.fmu_grid(_n_cells(record))  # a string the model cannot grid is no string
    except (ValueError, OSError) as exc:
        raise EstimationError(f"the record's well/string metadata is not usable by {method}: "
                              f"{exc}") from exc
    return well


def _n_cells(record: Any) -> int:
    """The record's nCells, else the FMU's default (what a simulation of it would use)."""
    from harness.model_variables import plant_variable

    try:
        return int(record.parameter("nCells"))
    except (KeyError, TypeError, ValueError):
        return int(plant_variable("nCells").start or 0)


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


def _flat(x: np.ndarray) -> bool:
    return float(np.ptp(x)) <= FLAT_SHARE * float(np.max(np.abs(x)))


def _input_channel(record: Any) -> str | None:
    try:
        return INPUT_CHANNELS.get(str(record.parameter("controlMode")))
    except KeyError:
        return None


def check_moving(record: Any, channels: Sequence[str], method: str) -> None:
    """Refuse a channel that does not move over the whole record (every sample the same
    value: a zeroed, held or disconnected sensor), unless the record's controlMode made it
    the input (a constant motor torque under torqueInput, speed under speedInput)."""
    unit = {"omega_td": "rad/s"}
    for ch in channels:
        x = np.asarray(record.channel(ch), dtype=float)
        if ch != _input_channel(record) and _flat(x):
            raise EstimationError(
                f"{ch} does not move (flat): every sample is {x[0]:.6g} {unit.get(ch, 'N.m')} over "
                f"the whole {record.duration:g} s (a zeroed, held or disconnected channel); "
                f"{method} reads friction from how it varies")


def check_rotation(record: Any, method: str) -> float:
    """Refuse a top-drive speed beyond the model's range (|omega_td| above its set-point's
    limit: not a speed in rad/s, a torque channel in its place) or a string that turns
    backwards or not at all on average; returns the mean speed [rad/s]."""
    from harness.model_variables import plant_variable
    from harness.units import RPM

    w = np.asarray(record.omega_td, dtype=float)
    limit = float(plant_variable("omega_sp").max or math.inf)
    peak = float(np.max(np.abs(w)))
    if peak > limit:
        raise EstimationError(
            f"omega_td reaches {peak:.4g} rad/s ({peak / RPM:.4g} rpm), beyond the model's "
            f"{limit:g} rad/s: not a top-drive speed in rad/s (a torque channel in its place? "
            "another unit?)")
    mean = float(w.mean())
    if not np.any(w):
        raise EstimationError(f"the string does not rotate: omega_td is 0 rad/s throughout the "
                              f"{record.duration:g} s; {method} needs it turning")
    if not mean > 0:
        raise EstimationError(
            f"the string does not turn forwards: omega_td averages {mean:.4g} rad/s "
            f"({mean / RPM:.3g} rpm); {method} takes a string rotating in the positive sense "
            "(a negated speed channel?)")
    return mean


def torque_scales(record: Any, well: Well, omega: float) -> tuple[float | None, float]:
    """(the string's damping torque at ``omega`` [N*m], None without ``k_t``; the largest mean
    torque the model allows [N*m]: friction factor 1 over the whole string (the Coulomb
    integral), the damping and the inertia brought to the record's final speed)."""
    def known(name: str) -> float | None:
        try:
            return float(record.parameter(name))
        except KeyError:
            return None

    k_t = known("k_t")
    damping = None if k_t is None else k_t * omega * well.damping_integral()
    inertia = (known("J_TD") or 0.0) + well.damping_integral()
    gain = max(0.0, float(record.omega_td[-1] - record.omega_td[0]))
    speed_up = inertia * gain / max(record.duration, 1e-9)
    return damping, well.coulomb_integral() + (damping or 0.0) + speed_up


def check_torque_scale(record: Any, channels: Sequence[str], well: Well, omega: float,
                       method: str) -> None:
    """Refuse a torque channel whose mean is negative while the string turns forwards,
    below :data:`DAMPING_SHARE` of the string's own damping torque at the mean speed (friction
    only adds to it), or above :data:`CEILING_FACTOR` times the largest the model allows
    (:func:`torque_scales`)."""
    from harness.units import RPM

    damping, largest = torque_scales(record, well, omega)
    speed = f"{omega / RPM:.3g} rpm"
    for ch in channels:
        mean = float(np.mean(record.channel(ch)))
        if mean < 0:
            raise EstimationError(
                f"{ch} averages {mean / 1e3:.4g} kN.m while the string turns forwards "
                f"(omega_td {speed}): friction and damping resist the rotation, so the torque "
                "has its sign (a negated torque channel?)")
        if damping is not None and mean < DAMPING_SHARE * damping:
            raise EstimationError(
                f"{ch} averages {mean:.4g} N.m, {mean / damping:.2g} of this string's own "
                f"damping torque at {speed} (k_t*omega*int rho J = {damping:.4g} N.m), which "
                "friction can only add to: the torque is in another unit (kN.m read as "
                "ft*lbf is 738x too small) or not this string's")
        if mean > CEILING_FACTOR * largest:
            raise EstimationError(
                f"{ch} averages {mean / 1e3:.4g} kN.m, {mean / largest:.3g} times what a "
                f"friction factor of 1 gives on this string ({largest / 1e3:.4g} kN.m with "
                "damping and inertia): the torque is in another unit (N.m read as kN.m?) or "
                "not this string's")


def check_sample_rate(fs: float, well: Well, method: str) -> None:
    """Refuse a sample rate that cannot see the string's lowest torsional mode (the
    quarter-wave 1/(4T), T the surface-to-bit travel time; stick-slip is no faster): at most
    one sample per half period (Nyquist)."""
    mode = 1.0 / (4.0 * well.travel_time)
    if not fs > 2.0 * mode:
        raise EstimationError(
            f"the record has one sample every {1.0 / fs:.4g} s ({fs:.4g} Hz); the string's "
            f"lowest torsional mode (stick-slip is no faster) is at 1/(4T) = {mode:.3g} Hz "
            f"(T = {well.travel_time:.3g} s, the wave's surface-to-bit travel time), which "
            f"{method} needs more than {2 * mode:.3g} Hz to see (the time in ms read as s?)")


def check_physics(record: Any, req: Requirements, fs: float) -> None:
    """Refuse a record that cannot be friction on its string (the module docstring's last
    item): the sample rate, the speed, channels that do not move, the torque's sign and
    scale, in that order."""
    well = well_of(record, req.method)
    check_sample_rate(fs, well, req.method)
    omega = check_rotation(record, req.method)
    check_moving(record, tuple(dict.fromkeys((*req.channels, "omega_td"))), req.method)
    torques = [c for c in req.channels if c in ("tau_m", "tau_surface")]
    check_torque_scale(record, torques, well, omega, req.method)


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
    if req.well:
        check_physics(record, req, fs)
    return fs
