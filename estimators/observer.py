"""The adaptive observer (paper section III, Algorithm 1) as an estimator.

:func:`estimate` feeds a recorded log through ``dist/FrictionObserver.fmu`` (offline: one
``fmi2DoStep`` per sample with the sample's measured motor torque and top-drive speed held over
it) and takes the estimate of Algorithm 1, "the limit of the adaptation", as **the mean of
mu_s_hat and mu_k_hat over the final ``final_fraction`` of the record** (default: its second
half), with mu_s and mu_k then refined on clean records that start at rest by the start-up
stage (:mod:`estimators.observer_startup`: fixed-friction copies fitted to the first breakaway,
coarsely over a bounded range of both, then finely; weighted by the record's SNR and the fit's
quality; off at 10 dB). :func:`estimate_online` runs the same FMU in the harness's co-simulation master beside
the plant FMU (plant -> noise -> observer); on the same noisy data both modes give the same
numbers, sample for sample.

The observer's design (laws, gains, why it converges, the record length it needs) is in
``docs/observer.md``. The short version: the observer is a copy of the plant, driven by the
measured motor torque and corrected by the speed error e = omega_td_hat - omega_td_meas; mu_k
adapts by law (13) while the whole string is kinematic, mu_s by law (12) while a node is in the
stick band, with the slope of the fit measured by two twin observers at mu_s_hat +- delta_s.
It needs long records: 600 s (default in the campaigns), the estimate averaged over 300-600 s.

Initial guesses (the FMU's ``mu_k_0``, ``mu_s_0``): unless given, ``mu_k_0`` is the mean
measured motor torque over the observer's Coulomb torque per unit friction factor
(``coulombScale``, from the string and survey parameters of the record), which is what mu_k
would be if the string rotated steadily; ``mu_s_0 = 1.5*mu_k_0``. Both use only the record.

The record is checked first (:mod:`estimators.checks`): tau_m and omega_td finite and
uniformly sampled, at least ``min_duration`` long, and every string, survey, ``omega_c``,
``k_t`` and ``J_TD`` parameter present (the FMU's defaults, Well B's, are never used for a
parameter the record does not give). mu_s is returned only when the averaging window shows
stick-slip (:mod:`estimators.regime`) or the start-up stage has pinned it from the breakaway at
full weight (clean records from rest); otherwise, in steady rotation, law (12) has nothing to
adapt to and mu_s is None with the reason. Intervals: calibrated on held-out simulations
(:mod:`estimators.calibration`), scaled by the spread of the adapted history in the window
(docs/observer.md, "Intervals").
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from harness.cosim import Connection, CoSimulation, CosimResult, FmuBlock
from harness.fmu import FmuRunner, StartValue, default_fmu, get_runner
from harness.record import Record

from .base import EstimationError, Findings, FrictionEstimate
from .calibration import IntervalCalibration, shipped
from .checks import Requirements, check_parameters, check_record
from .domain import TrainingDomain, plant_defaults
from .noise_check import check_noise_model
from .observer_startup import StartupConfig, StartupFit, startup_fit
from .regime import torque_oscillation
from .sensor import TorqueZero, torque_zero

#: Outputs recorded at every sample (the convergence history).
HISTORY = ("mu_s_hat", "mu_k_hat", "omega_bit_hat", "tau_surface_hat", "omega_td_hat", "e",
           "gate")
#: Never passed on from a plant parameter set: the unknowns. (The observer FMU has no PI
#: parameters either: the motor torque is measured.)
_NOT_SHARED = ("mu_s", "mu_k")
#: This estimator refines mu_s with its own start-up stage after the run (on the whole
#: record's limit), so the FMU's live stage, which would switch mu_s_hat at about 110 s, is
#: off in its runs: the history is the adaptation's (docs/observer.md, "Live start-up").
FMU_STAGE_OFF = {"startupStage": False}
MU_S_RATIO = 1.5
#: What the observer needs of a record besides the string and survey (min_duration from the
#: config).
REQUIREMENTS = Requirements("the observer", ("tau_m", "omega_td"), ("omega_c", "k_t", "J_TD"))
#: The shipped interval calibration (estimators/calibration/observer.json).
CALIBRATION = "observer"
#: The systematic part of the interval scale [-]: the adaptation's limit is biased by an
#: amount that depends on the friction (docs/observer.md, "Intervals"), which the history's
#: spread does not show.
SYSTEMATIC_SCALE = 0.01
#: A record shorter than this share of the calibration's record length identifies nothing:
#: its adaptation has not settled as the calibrated ones had.
CALIBRATED_SHARE = 0.9
#: Top-drive control modes under which the adaptation laws were measured off by up to a third
#: (docs/model.md, "The estimators on records of each mode"): the observer identifies nothing
#: from a record that says it was made under one of them.
MITIGATION_MODES = ("softTorque", "zTorque", "switching")


def _control_mode(get: Any) -> str | None:
    """The record's (or plant start values') controlMode, None when it does not say."""
    try:
        mode = get("controlMode")
    except KeyError:
        return None
    return str(mode)


@dataclass
class ObserverConfig:
    """How :func:`estimate` runs the observer.

    Attributes
    ----------
    gains : dict
        FMU parameters of the observer (``p_0``, ``l_k``, ``l_s``, ``delta_s``, ...); unset ones
        keep the FMU's defaults (docs/observer.md, "Gains").
    mu_s_0, mu_k_0 : float or None
        Initial guesses; None derives them from the record (module docstring).
    final_fraction : float
        The estimate is the mean over the last ``final_fraction`` of the record (0 < f <= 1).
    min_duration : float
        Records shorter than this [s] are refused: the adaptation has not settled (see
        docs/observer.md, "Record length").
    fmu : path, optional
        The observer FMU (default ``dist/FrictionObserver.fmu``).
    startup : StartupConfig or None
        The start-up stage that refines mu_s and mu_k on clean records that start at rest
        (:mod:`estimators.observer_startup`); None turns it off.
    calibration : IntervalCalibration or None
        The intervals' calibration; None reads the shipped one
        (``estimators/calibration/observer.json``).
    """

    gains: dict[str, float] = field(default_factory=dict)
    mu_s_0: float | None = None
    mu_k_0: float | None = None
    final_fraction: float = 0.5
    min_duration: float = 60.0
    fmu: str | Path | None = None
    startup: StartupConfig | None = field(default_factory=StartupConfig)
    calibration: IntervalCalibration | None = None


def observer_fmu(config: ObserverConfig | None = None) -> FmuRunner:
    """This process's runner of the observer FMU (loaded once)."""
    path = config.fmu if config is not None and config.fmu is not None else default_fmu(
        "FrictionObserver")
    return get_runner(path)


def shared_parameters(record: Record, runner: FmuRunner) -> dict[str, StartValue]:
    """The record's well/string/top-drive parameters that the observer FMU also has.

    The observer's string, survey, damping, top-drive inertia and omega_c parameters carry the
    plant's names, units and defaults, so the record's effective plant parameters apply as is.
    A record that lacks one of them is refused (EstimationError naming them): the FMU's
    defaults are Well B's, not the record's well.
    """
    check_parameters(record, REQUIREMENTS)  # else the FMU would fill in Well B's defaults
    names = {v.name for v in runner.md.modelVariables if v.causality == "parameter"}
    out: dict[str, StartValue] = {}
    for source in (record.parameters, record.start_values):
        for k, v in source.items():
            if k in names and k not in _NOT_SHARED and k not in out:
                out[k] = v
    return out


def coulomb_scale(runner: FmuRunner, parameters: Mapping[str, StartValue]) -> float:
    """Coulomb torque of the string per unit friction factor [N*m] (the FMU's coulombScale)."""
    runner.start(dict(parameters))
    return float(runner.get_real(["coulombScale"])[0])


def initial_guesses(record: Record, c_scale: float) -> tuple[float, float]:
    """(mu_s_0, mu_k_0) from the record: mean(tau_m)/C and 1.5 times that."""
    mu_k_0 = float(np.mean(record.tau_m)) / c_scale
    if not math.isfinite(mu_k_0) or mu_k_0 <= 0.0:
        raise EstimationError(
            f"the mean motor torque {np.mean(record.tau_m):.4g} N.m gives no positive initial "
            "guess of mu_k; give mu_k_0 and mu_s_0")
    return MU_S_RATIO * mu_k_0, mu_k_0


def start_values(record: Record, config: ObserverConfig | None = None,
                 runner: FmuRunner | None = None) -> dict[str, StartValue]:
    """Every start value the observer FMU gets for ``record`` (parameters, gains, guesses)."""
    cfg = config or ObserverConfig()
    runner = runner or observer_fmu(cfg)
    sv: dict[str, StartValue] = shared_parameters(record, runner)
    sv.update(FMU_STAGE_OFF)
    sv.update(cfg.gains)
    mu_s_0, mu_k_0 = cfg.mu_s_0, cfg.mu_k_0
    if mu_s_0 is None or mu_k_0 is None:
        g_s, g_k = initial_guesses(record, coulomb_scale(runner, sv))
        mu_s_0 = g_s if mu_s_0 is None else mu_s_0
        mu_k_0 = g_k if mu_k_0 is None else mu_k_0
    sv["mu_s_0"] = float(mu_s_0)
    sv["mu_k_0"] = float(mu_k_0)
    return sv


def run_offline(record: Record, start: Mapping[str, StartValue], runner: FmuRunner,
                outputs: Sequence[str] = HISTORY) -> dict[str, np.ndarray]:
    """Feed the record through the observer: at sample k the inputs are the record's samples k,
    held over [t_k, t_k+1]; outputs are read at every sample time (from t = 0)."""
    return run_inputs(record.tau_m, record.omega_td, float(record.sample_rate), start, runner,
                      outputs)


def run_inputs(tau_m: np.ndarray, omega_td: np.ndarray, sample_rate: float,
               start: Mapping[str, StartValue], runner: FmuRunner,
               outputs: Sequence[str] = HISTORY) -> dict[str, np.ndarray]:
    """:func:`run_offline` on arrays: measured motor torque [N*m] and top-drive speed [rad/s]
    at ``sample_rate`` [Hz]."""
    h = 1.0 / sample_rate
    n = len(tau_m) - 1
    if n < 1 or len(omega_td) != len(tau_m):
        raise EstimationError("the record needs at least two samples of tau_m and omega_td, "
                              "as many of each")
    runner.start(dict(start))
    u = np.ascontiguousarray(np.column_stack([tau_m, omega_td]), dtype=np.float64)
    if not np.all(np.isfinite(u)):
        raise EstimationError("the record's tau_m or omega_td is not finite")
    data = np.empty((n + 1, len(outputs)))
    # sample k's inputs held over [t_k, t_k+1]; the FMU's many-steps call when it has one
    runner.step_loop(data, h, [runner.vr(x) for x in outputs],
                     [runner.vr("tau_m_meas"), runner.vr("omega_td_meas")], u[:n])
    out = {name: data[:, j].copy() for j, name in enumerate(outputs)}
    out["time"] = np.arange(n + 1) * h
    return out


def limit(time: np.ndarray, mu_s: np.ndarray, mu_k: np.ndarray,
          final_fraction: float) -> tuple[float, float, dict[str, float]]:
    """Algorithm 1's limit: the means over the last ``final_fraction`` of the record."""
    if not 0.0 < final_fraction <= 1.0:
        raise ValueError(f"final_fraction must be in (0, 1], got {final_fraction}")
    t0 = time[-1] - final_fraction * (time[-1] - time[0])
    w = time >= t0
    info = {"window_start": float(t0), "window_end": float(time[-1]),
            "mu_s_std_in_window": float(np.std(mu_s[w])),
            "mu_k_std_in_window": float(np.std(mu_k[w])),
            "mu_s_final": float(mu_s[-1]), "mu_k_final": float(mu_k[-1])}
    return float(np.mean(mu_s[w])), float(np.mean(mu_k[w])), info


def _parameter(runner: FmuRunner, start: Mapping[str, StartValue], name: str) -> float:
    """A real parameter as the observer ran it: its start value, else the FMU's default."""
    if name in start:
        return float(start[name])  # type: ignore[arg-type]
    var = next(v for v in runner.md.modelVariables if v.name == name)
    return float(var.start)


#: Not part of the well the stick-slip estimates are checked against (the calibration set
#: fixes them too, but the observer knows omega_c, takes the measured torque whatever the top
#: drive, and handles the control modes itself).
NOT_CHECKED = frozenset({"omega_c", "k_t", "J_TD", "kp", "ki", "setpointTimeConstant",
                         "controlMode"})


def outside_calibration(get: Callable[[str], Any] | Mapping[str, Any],
                        cal: IntervalCalibration) -> str:
    """Why the record's well (string, survey, normal force, bit depth) is not the one the
    observer's intervals are calibrated on (``cal.provenance["domain"]``), or "".

    Across wells (the first 60 draws of the cross-well test set, docs/observer.md) its
    stick-slip mu_s interval held the truth in 3 of 24 draws (median error 43% where mu_k/mu_s
    is below 0.5, 13% above), its mu_k in 43 of 60; on Well B's test set 86% and 89%
    (docs/design.md section 8)."""
    stored = cal.provenance.get("domain")
    if not stored:
        return ""
    domain = TrainingDomain.from_dict(stored)
    domain.fixed = {k: v for k, v in domain.fixed.items() if k not in NOT_CHECKED}
    diffs = domain.differences(get, "calibrated on")
    if not diffs:
        return ""
    more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
    return (f"the observer's stick-slip estimates are calibrated on one well "
            f"({cal.provenance.get('well', 'its calibration set')}), and this record's is "
            f"another: {'; '.join(diffs[:3])}{more}; across wells its mu_s interval held the "
            "truth in 3 of 24 draws and its mu_k in 43 of 60 (docs/observer.md), so neither "
            "is returned; the RDF's mu_k holds across wells")


def _finish(history: dict[str, np.ndarray], start: Mapping[str, StartValue],
            cfg: ObserverConfig, runtime: float, mode: str, runner: FmuRunner,
            inputs: tuple[np.ndarray, np.ndarray, float],
            zero: TorqueZero | None = None,
            control_mode: str | None = None,
            well: Callable[[str], Any] | Mapping[str, Any] | None = None) -> FrictionEstimate:
    """The estimate: the limit of the adaptation, with mu_s and mu_k refined by the start-up
    stage."""
    t0 = _time.perf_counter()
    mu_s_law, mu_k_law, info = limit(history["time"], history["mu_s_hat"],
                                     history["mu_k_hat"], cfg.final_fraction)
    mu_s, mu_k = mu_s_law, mu_k_law
    fit: StartupFit | None = None
    if cfg.startup is not None:
        tau_m, omega_td, fs = inputs

        def run_error(tau: np.ndarray, omega: np.ndarray,
                      sv: Mapping[str, StartValue]) -> np.ndarray:
            return run_inputs(tau, omega, fs, sv, runner, outputs=("e",))["e"]

        fit = startup_fit(tau_m, omega_td, fs, start, _parameter(runner, start, "omega_c"),
                          mu_s_law, mu_k_law, run_error, cfg.startup)
        if fit.mu_s is not None and fit.mu_k is not None:
            # both from the same copies: the start-up pins mu_s only at the right mu_k
            mu_s = fit.weight * fit.mu_s + (1.0 - fit.weight) * mu_s_law
            mu_k = fit.weight * fit.mu_k + (1.0 - fit.weight) * mu_k_law
    gate = history.get("gate")
    osc = torque_oscillation(history["time"], inputs[0], info["window_start"])
    scales = interval_scales(history, info["window_start"], {"mu_s": mu_s, "mu_k": mu_k})
    cal = cfg.calibration if cfg.calibration is not None else shipped(CALIBRATION)
    found = Findings({"mu_s": mu_s, "mu_k": mu_k})
    breakaway = fit is not None and fit.mu_s is not None and fit.weight >= 1.0
    if osc.steady and not breakaway:
        # a start-up breakaway at full weight pins mu_s without the stick-slip (its value
        # does not depend on law (12)'s); otherwise steady rotation leaves no trace of mu_s
        found.withhold("mu_s", osc.reason())
    elif well is not None and not breakaway:
        # the adaptation laws' limit in stick-slip: off the calibration's well it missed (in
        # steady rotation its mu_k held across wells; a breakaway at full weight is the
        # start-up stage's replay, not the laws')
        other = outside_calibration(well, cal)
        if other:
            found.withhold(("mu_s", "mu_k"), other)
    calibrated_s = cal.provenance.get("record_s")
    duration = float(history["time"][-1] - history["time"][0])
    if calibrated_s is not None and duration < CALIBRATED_SHARE * float(calibrated_s):
        found.withhold(("mu_s", "mu_k"), (
            f"the record lasts {duration:g} s: the adaptation settles over several hundred "
            f"seconds and the intervals are calibrated on {float(calibrated_s):g} s records, "
            f"so the observer identifies nothing from less than "
            f"{CALIBRATED_SHARE * float(calibrated_s):g} s (the unsettled value is in the "
            "diagnostics)"))
    if control_mode in MITIGATION_MODES:
        found.withhold(("mu_s", "mu_k"), (
            f"the record was made under controlMode = {control_mode}: the adaptation laws "
            "are gated on the stick-slip of a PI top drive and were measured off by up to a "
            "third under the mitigation modes (docs/model.md); the value is in the "
            "diagnostics, the RDF's mu_k holds under every mode"))
    estimates = found.returned
    intervals = {k: cal.interval(k, v, scales[k]) for k, v in estimates.items() if v is not None}
    diag: dict[str, Any] = {
        "mode": mode,
        "history": history,
        "start_values": dict(start),
        "mu_s_0": start["mu_s_0"],
        "mu_k_0": start["mu_k_0"],
        "final_fraction": cfg.final_fraction,
        "mu_s_law": mu_s_law,
        "mu_k_law": mu_k_law,
        "startup": fit,
        "torque_oscillation": osc,
        "torque_zero": zero,
        "interval_scale": scales,
        **found.unidentified(),
        **info,
    }
    if gate is not None:
        diag["kinematic_share"] = float(np.mean(gate[1:] == 1.0))
    return FrictionEstimate(method="observer", mu_s=estimates["mu_s"], mu_k=estimates["mu_k"],
                            omega_c=None,
                            runtime=runtime + _time.perf_counter() - t0, diagnostics=diag,
                            intervals=intervals, reasons=found.reasons)


def interval_scale(std_in_window: float) -> float:
    """The scale of an estimate's error [-] from the standard deviation of its adapted history
    over the averaging window: sqrt(std^2 + SYSTEMATIC_SCALE^2)."""
    return math.hypot(std_in_window, SYSTEMATIC_SCALE)


def calibration_scale(diagnostics: Mapping[str, Any], name: str) -> float:
    """The scale of ``name``'s error from an estimate's (kept) diagnostics: the
    :func:`interval_scale` of its history's spread over the averaging window (what the
    coverage study divides the calibration sets' errors by)."""
    return interval_scale(float(diagnostics[f"{name}_std_in_window"]))


def calibration_path(config: ObserverConfig | None = None) -> Path:
    """Where the observer reads its shipped calibration."""
    from .calibration import CALIBRATION_DIR

    return CALIBRATION_DIR / f"{CALIBRATION}.json"


def interval_scales(history: Mapping[str, np.ndarray], window_start: float,
                    estimates: Mapping[str, float]) -> dict[str, float]:
    """:func:`interval_scale` of each estimate, from the history over the window."""
    w = np.asarray(history["time"]) >= window_start
    return {k: interval_scale(float(np.std(np.asarray(history[f"{k}_hat"])[w])))
            for k in estimates}


def min_duration(config: ObserverConfig | None, well: Any, sample_rate: float) -> float:
    """The shortest record [s] :func:`estimate` accepts (its config's ``min_duration``; the
    same on every well and at every rate)."""
    return float((config or ObserverConfig()).min_duration)


def estimate(record: Record, config: ObserverConfig | None = None) -> FrictionEstimate:
    """Estimate mu_s and mu_k from a record with the adaptive observer (offline).

    Parameters
    ----------
    record : Record
        tau_m [N*m] and omega_td [rad/s] at a fixed sample rate (100 Hz in the campaigns), from
        rest or not, and the string/survey/top-drive parameters (``record.parameters``); its
        ``omega_c`` is known to this method (Table I).
    config : ObserverConfig, optional
        Gains, initial guesses, averaging window.

    Returns
    -------
    FrictionEstimate
        ``mu_s``, ``mu_k`` with their intervals (``omega_c`` None: known, not estimated; mu_s
        None with ``reasons["mu_s"]`` when the window shows no stick-slip (unless the start-up
        stage pinned it at full weight), both None when the
        record is shorter than 90% of the records the intervals are calibrated on (600 s) or
        says it was made under a mitigation control mode (:data:`MITIGATION_MODES`);
        the values are then in ``diagnostics["mu_s_unidentified"]``,
        ``["mu_k_unidentified"]``). ``diagnostics``: ``history``
        (time [s] and every sample of mu_s_hat, mu_k_hat, omega_bit_hat [rad/s],
        tau_surface_hat [N*m], omega_td_hat [rad/s], e [rad/s], gate), ``mu_s_0``/``mu_k_0``,
        the averaging window (``window_start``, ``window_end`` [s]), the spread of the estimates
        inside it, the final values, ``mu_s_law`` and ``mu_k_law`` (the limits of laws 12
        and 13 alone), ``startup`` (the :class:`~estimators.observer_startup.StartupFit`:
        weight, SNR, the fitted pair, the coarse and fine scans, reason), ``kinematic_share``
        (time share of law 13), ``torque_oscillation``
        (:class:`~estimators.regime.TorqueOscillation` of the window), ``interval_scale``,
        ``torque_zero`` (:func:`estimators.sensor.torque_zero`, or None),
        ``start_values`` (what the FMU was given) and ``mode`` ("offline").
    """
    cfg = config or ObserverConfig()
    check_record(record, replace(REQUIREMENTS, min_duration=cfg.min_duration))
    # its start-up stage's SNR and its calibrated intervals assume the noise the channels show
    check_noise_model(record, "the observer")
    t0 = _time.perf_counter()
    runner = observer_fmu(cfg)
    start = start_values(record, cfg, runner)
    history = run_offline(record, start, runner)
    return _finish(history, start, cfg, _time.perf_counter() - t0, "offline", runner,
                   (record.tau_m, record.omega_td, float(record.sample_rate)),
                   torque_zero(record), _control_mode(record.parameter), record.parameter)


@dataclass
class OnlineRun:
    """What :func:`estimate_online` returns: the estimate and the co-simulation result."""

    estimate: FrictionEstimate
    result: CosimResult


def estimate_online(
    plant_start_values: Mapping[str, StartValue],
    stop_time: float,
    *,
    sigma: Mapping[str, float] | None = None,
    seed: int = 0,
    config: ObserverConfig | None = None,
    observer_start_values: Mapping[str, StartValue] | None = None,
    step: float = 0.01,
    plant_fmu: str | Path | None = None,
) -> OnlineRun:
    """Run the observer live beside the plant in the co-simulation master.

    plant -> (white noise of ``sigma[channel]`` [N*m, rad/s], seed ``seed``) -> observer, at the
    communication step ``step`` [s]. The noise streams are those of
    :func:`harness.noise.add_noise` for "tau_m" and "omega_td", so with ``sigma`` taken from a
    noisy record's ``record.noise["sigma"]`` the observer sees exactly that record.

    ``observer_start_values`` are the observer FMU's start values (use :func:`start_values` of
    the offline record for an exact comparison); otherwise the plant's shared parameters, the
    config's gains and its initial guesses (the FMU defaults when None: an online observer
    cannot use the mean torque of a record it has not seen yet).
    """
    cfg = config or ObserverConfig()
    runner = observer_fmu(cfg)
    if observer_start_values is None:
        names = {v.name for v in runner.md.modelVariables if v.causality == "parameter"}
        obs_sv: dict[str, StartValue] = {k: v for k, v in plant_start_values.items()
                                         if k in names and k not in _NOT_SHARED}
        obs_sv.update(FMU_STAGE_OFF)
        obs_sv.update(cfg.gains)
        if cfg.mu_s_0 is not None:
            obs_sv["mu_s_0"] = cfg.mu_s_0
        if cfg.mu_k_0 is not None:
            obs_sv["mu_k_0"] = cfg.mu_k_0
    else:
        obs_sv = dict(observer_start_values)
    sigma = dict(sigma or {})
    plant = FmuBlock("plant", plant_fmu if plant_fmu is not None else default_fmu("DrillString"),
                     dict(plant_start_values), outputs=["tau_m", "omega_td", "omega_bit"])
    observer = FmuBlock("observer", runner, obs_sv, outputs=list(HISTORY),
                        inputs=["tau_m_meas", "omega_td_meas"])
    sim = CoSimulation(
        [plant, observer],
        [Connection("plant.tau_m", "observer.tau_m_meas", float(sigma.get("tau_m", 0.0))),
         Connection("plant.omega_td", "observer.omega_td_meas",
                    float(sigma.get("omega_td", 0.0)))],
        step=step,
    )
    t0 = _time.perf_counter()
    try:
        res = sim.run(stop_time, seed=seed)
    finally:
        plant.close()
    history = {k: np.asarray(v) for k, v in res.outputs["observer"].items()}
    history["time"] = res.time
    full = dict(obs_sv)
    full.setdefault("mu_s_0", float(runner.get_real(["mu_s_0"])[0]))
    full.setdefault("mu_k_0", float(runner.get_real(["mu_k_0"])[0]))
    seen = res.inputs["observer"]
    est = _finish(history, full, cfg, _time.perf_counter() - t0, "online", runner,
                  (seen["tau_m_meas"], seen["omega_td_meas"], 1.0 / step),
                  control_mode=_control_mode(plant_start_values.__getitem__),
                  well={**plant_defaults(), **dict(plant_start_values)})
    return OnlineRun(estimate=est, result=res)
