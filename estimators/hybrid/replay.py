"""mu_s given mu_k from a closed-loop replay of the start-up (the ``replay | mu_k`` candidate).

Why another look at the start-up. The observer's start-up stage (docs/observer.md) drives its
copies with the *measured* motor torque, so at 10 dB the copies carry the torque noise through
the top drive's inertia and the fit is unusable below 20 dB. A record whose top-drive
controller and speed set-point are known can be replayed without any measured input: the plant
model under its own controller, started from rest with the record's set-point, at the RDF's
mu_k and a trial mu_s. The noise then stays in the measurement only. For white noise of
standard deviation sigma_c on channel c, the least-squares cost

    J(mu_s) = sum_c mean_n (y_c,replay[n] - y_c,measured[n])^2 / sigma_c^2

over the first ``window`` seconds is, up to a constant, minus twice the log-likelihood over N
samples divided by N. The noise adds n_channels to its expected value and leaves its minimum
where it was. The stick-slip cycle loses its phase after some 25 s (docs/well-file.md), so the
window is the first breakaway and a few cycles.

The scan, first at the RDF's mu_k: coarse, mu_s from mu_k + ``coarse_step`` to ``ratio_max *
mu_k`` in ``coarse_step``; fine, ``+- fine_half_width`` around the coarse minimum in ``step``.
mu_s is the midpoint of the best plateau (the cost is piecewise constant in mu_s: whether a
node breaks free in a given solver step). Rows across the RDF's mu_k interval, at most
``interval_spacing`` apart (``+- row_half_width`` around mu_s scaled with mu_k, extended while
a row's minimum is on its edge), are for the interval: the best mu_s jumps with mu_k (on the
example well, noise-free, 0.278 at mu_k 0.166, 0.316 at 0.167, 0.266 at 0.172 for the true 0.30
at 0.17), so the interval's ends alone do not bound it. When the replay at the RDF's
mu_k fails the residual check below, the mu_k that reproduces the start-up is sought within
the RDF's interval, since the replay is sharp in mu_k (case 1 at 10 dB: a mu_k 2% low sends
the best mu_s to another valley, 34% high): coarse scans at the interval's ends, fine rows
across it at most ``mu_k_spacing`` apart, the best row's plateau. The RDF's mu_k is tried
first because on a clean record a neighbouring row may fit marginally better with a worse
mu_s (the valley in (mu_s, mu_k) is oblique and stepped: case 1 at 2800 m, -2.6%).

The 90% interval is the hull, over the fine rows, of the trial values whose cost is within the
likelihood-ratio bound chi2_1(0.90) / N_eff of their row's minimum (so it holds the RDF's mu_k
uncertainty whole), and of any coarse trial within that bound of the best fit (another valley
that fits as well). Where a fine row's set reaches the edge of its grid (a flat cost: under
zTorque, with no stick-slip after the breakaway, case 1 at 10 dB is flat within the bound from
mu_s 0.27 to 0.33), the interval reaches the first coarse trial outside the bound on that side.
It is then widened by half a grid step and ``systematic`` times mu_s (the plateau structure's
own bias, which the likelihood does not see).
N_eff is the number of samples per channel, shrunk by 2 f_b / f_s when the noise is
band-limited at f_b (estimators.noise_level), since its samples are not independent then.
The rows, the cost cache (each (mu_s, mu_k) replayed once), the plateau and the hull are
:mod:`estimators.scan`'s, shared with the observer's start-up stage.

The candidate identifies nothing, with the reason, when the record is not one it can replay:
no speed set-point (``meta["omega_sp"]``, which :func:`harness.simulate_with_truth` writes
for a constant set-point), no top-drive controller parameters, a torque-input record, a record
that does not start at t = 0 from rest, or one shorter than the window. It also identifies
nothing when the best replay does not reproduce the record: a matching replay leaves only the
noise, and the noise is white or band-limited, while a wrong string, stick band or controller
leaves a residual in the slow band of the stick-slip cycle. So each channel's residual is
low-passed at ``gate_hz`` and its power compared with what explains it there: the noise's
power in that band (from the noise model of estimators.noise_level) or, on a clean record,
``resolution`` times the channel's own slow standard deviation, squared. Above
``residual_rejected`` times that on any channel the replay is refused. Measured on case 2
(docs/hybrid.md): the exact model leaves 1.0-1.5 at 10 dB and under 0.1 noise-free; a string
100 m deeper than the record says, a stick band 10% wider or a PI 50% stiffer leave 3.2-5.2
at 10 dB (and 6.6-26 noise-free), where unchecked the replay read mu_s -16% to +9%.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from harness.filters import lowpass
from harness.fmu import FmuError, FmuRunner, StartValue, default_fmu, get_runner
from harness.record import Record

from ..base import EstimationError
from ..checks import Requirements, check_record
from ..noise_level import NoiseLevel, band_shape, band_share, noise_level
from ..scan import CHI2_90, MU_S_MAX, CostCache, Scan, ScannedRow
from .combine import Candidate

REPLAY_SOURCE = "replay | mu_k"
#: Controller parameters each control mode needs besides the PI's (docs/model.md).
MODE_PARAMETERS = {
    "pi": (),
    "softTorque": ("softTorqueImpedance", "softTorqueFrequency", "softTorqueDamping"),
    "zTorque": ("zTorqueImpedance", "zTorqueCutoff"),
    "switching": ("zTorqueImpedance", "zTorqueCutoff"),
}
#: The control modes whose top drive takes an input instead of running a controller.
INPUT_MODES = {"torqueInput": "torque-input", "speedInput": "speed-input"}
#: What every replay needs besides the string: the damping, stick band and the top drive.
REQUIREMENTS = Requirements(
    "the replay", ("tau_m", "omega_td"),
    ("omega_c", "k_t", "J_TD", "kp", "ki", "setpointTimeConstant", "controlMode"))
#: The plant parameters the replay does not take from the record: the frictions it scans.
_SCANNED = ("mu_s", "mu_k")


@dataclass(frozen=True)
class ReplayConfig:
    """How the replay scans mu_s.

    Attributes
    ----------
    window : float
        Length of the replayed start-up [s]: the first breakaway of the reference cases ends
        before 7 s, and the cycle holds its phase for some 25 s.
    coarse_step, ratio_max : float
        The coarse grid ``mu_k + coarse_step`` ... ``ratio_max * mu_k`` [-].
    fine_half_width, step : float
        The fine grid, ``+- fine_half_width`` around the coarse minimum in ``step`` [-]; the
        other mu_k rows use half that width.
    interval_spacing, row_half_width : float
        For the interval, fine rows across the RDF's mu_k interval at most
        ``interval_spacing`` apart (relative to mu_k), each ``+- row_half_width`` around mu_s
        scaled with mu_k [-].
    max_extensions : int
        A fine row whose minimum lies on its edge is extended by its half-width on that side,
        at most this many times.
    mu_k_spacing : float
        The fine scan's mu_k rows cover the RDF's interval at most this far apart, relative to
        mu_k [-] (at least its ends and mu_k itself).
    systematic : float
        Added to both ends of the interval, relative to mu_s [-]: the best plateau is not
        centred on the truth even at the true mu_k (noise-free: -0.3% to +0.3% over the cases
        and depths of docs/hybrid.md; case 1 at 10 dB: -0.7% in four seeds of four), which the
        likelihood bound does not see.
    plateau : float
        Grid points within ``plateau * (median - min)`` of the fine minimum and contiguous
        with it form the best plateau; its midpoint is mu_s.
    gate_hz : float
        The slow band [Hz] in which the best replay's residual is compared with the noise
        (the stick-slip cycle and its first harmonics).
    residual_rejected : float
        The replay identifies nothing when the residual's power in that band exceeds this
        many times what the noise explains (module docstring).
    resolution : float
        What a clean record's residual may keep in that band, as a fraction of the measured
        channel's standard deviation there (the plateau's width in mu_s and the RDF's mu_k
        error leave a small mismatch where there is no noise to hide it).
    fmu : path or None
        The plant FMU to replay with (default ``dist/DrillString.fmu``).
    """

    window: float = 20.0
    coarse_step: float = 0.01
    ratio_max: float = 2.5
    fine_half_width: float = 0.02
    step: float = 0.001
    mu_k_spacing: float = 0.01
    interval_spacing: float = 0.0025
    row_half_width: float = 0.006
    max_extensions: int = 10
    systematic: float = 0.01
    plateau: float = 0.02
    gate_hz: float = 1.0
    residual_rejected: float = 2.5
    resolution: float = 0.05
    fmu: str | os.PathLike | None = None

    def __post_init__(self) -> None:
        if not self.window > 4.0:
            raise ValueError(f"window = {self.window} s must be > 4 s (the residual check leaves "
                             "out a second at each end)")
        if not (self.coarse_step > 0.0 and self.ratio_max > 1.0):
            raise ValueError(f"need coarse_step = {self.coarse_step} > 0 and ratio_max = "
                             f"{self.ratio_max} > 1")
        if not (self.max_extensions >= 0 and 0.0 < self.interval_spacing < 1.0
                and self.step <= self.row_half_width):
            raise ValueError(f"need max_extensions = {self.max_extensions} >= 0, 0 < "
                             f"interval_spacing = {self.interval_spacing} < 1 and step <= "
                             f"row_half_width = {self.row_half_width}")
        if not 0.0 <= self.systematic < 1.0:
            raise ValueError(f"systematic = {self.systematic} must be in [0, 1)")
        if not 0.0 < self.mu_k_spacing < 1.0:
            raise ValueError(f"mu_k_spacing = {self.mu_k_spacing} must be in (0, 1)")
        if not 0.0 < self.step <= self.fine_half_width:
            raise ValueError(f"need 0 < step = {self.step} <= fine_half_width = "
                             f"{self.fine_half_width}")
        if not (self.residual_rejected > 1.0 and self.resolution >= 0.0
                and self.gate_hz > 0.0):
            raise ValueError(f"need residual_rejected = {self.residual_rejected} > 1, resolution "
                             f"= {self.resolution} >= 0 and gate_hz = {self.gate_hz} > 0")


@dataclass
class ReplayFit:
    """What the replay found (``Candidate`` plus the scans, for diagnostics and plots).

    Attributes
    ----------
    mu_s : float or None
        The best plateau's midpoint on the row ``mu_k`` (the RDF's mu_k unless its replay
        failed the residual check) [-]; None when refused.
    interval : (float, float) or None
        90% interval [-] (module docstring).
    reason : str
        Why mu_s is None ("" otherwise).
    residual_ratio : dict
        Channel -> the best replay's residual power in the slow band over what the noise
        (or, on a clean record, the resolution) explains there (empty when not run).
    rows : dict
        ``mu_k -> ScannedRow`` (:mod:`estimators.scan`: mu_s trial values and costs) of each
        fine row.
    coarse : dict
        ``mu_k -> ScannedRow`` of the coarse scans (at the RDF's mu_k and its interval's
        ends).
    mu_k : float or None
        The mu_k row of the best fit, within the RDF's interval [-] (diagnostics; the hybrid's
        mu_k stays the RDF's).
    channels : tuple of str
        The compared channels.
    runtime : float
        [s].
    held_back : float or None
        The best plateau's midpoint when the residual check refused it (for diagnostics: what
        the replay would have said; never an estimate).
    """

    mu_s: float | None
    interval: tuple[float, float] | None
    reason: str = ""
    residual_ratio: dict[str, float] | None = None
    rows: dict[float, ScannedRow] | None = None
    coarse: dict[float, ScannedRow] | None = None
    channels: tuple[str, ...] = ()
    runtime: float = 0.0
    held_back: float | None = None
    mu_k: float | None = None


def replay_start(record: Record) -> dict[str, StartValue]:
    """The plant start values that replay ``record`` (friction left to the scan).

    Raises
    ------
    EstimationError
        Naming what the record does not give, or why it cannot be replayed.
    """
    check_record(record, REQUIREMENTS)
    mode = str(record.parameter("controlMode"))
    if mode not in MODE_PARAMETERS:
        kind = INPUT_MODES.get(mode, "torque- or speed-input")
        raise EstimationError(f"controlMode = {mode!r}: the replay runs the record's own top-drive "
                              f"controller, one of {', '.join(MODE_PARAMETERS)}; a {kind} "
                              "record has no controller to replay")
    check_record(record, Requirements("the replay", (), MODE_PARAMETERS[mode], well=False))
    omega_sp = record.meta.get("omega_sp")
    if omega_sp is None or not math.isfinite(float(omega_sp)):
        raise EstimationError(
            "the record does not give its constant speed set-point (meta omega_sp [rad/s]): the "
            "replay starts the record's controller from rest with it (a simulated record with a "
            "set-point schedule, or rig data, has none)")
    if abs(float(record.time[0])) > 0.5 / float(record.sample_rate):
        raise EstimationError(f"the record starts at t = {float(record.time[0]):g} s; the replay "
                              "needs it from the set-point's start (t = 0)")
    start: dict[str, StartValue] = {}
    for source in (record.start_values, record.parameters):
        start.update({k: v for k, v in source.items() if k not in _SCANNED})
    start["omega_sp"] = float(omega_sp)
    return start


def _sigma(level: NoiseLevel, x: np.ndarray, fs: float) -> tuple[float, float]:
    """Noise standard deviation of a channel and its independent-sample share (<= 1)."""
    share = 1.0 if level.bandwidth is None else min(1.0, 2.0 * level.bandwidth / fs)
    # a noise-free channel: its own finest detail stands in for the noise (the cost's scale)
    return max(level.sigma, 1e-9 * max(float(np.std(x)), 1e-300)), share


def slow_residual_ratio(residual: np.ndarray, measured: np.ndarray, level: NoiseLevel,
                        fs: float, cfg: ReplayConfig) -> float:
    """A replay residual's power below ``cfg.gate_hz`` over what explains it there: the noise
    (``level``: its power in that band, from its spectrum model) or, if larger, ``cfg.resolution``
    times the measured channel's own standard deviation in that band, squared. One second at
    each end is left out (the filter's edges)."""
    edge = int(fs)
    slow_res = lowpass(residual, cfg.gate_hz, fs)[edge:-edge]
    slow_meas = lowpass(measured, cfg.gate_hz, fs)[edge:-edge]
    share = band_share(level.bandwidth, lambda f: band_shape(f, cfg.gate_hz, fs), fs)
    explained = max(level.sigma**2 * share, (cfg.resolution * float(np.std(slow_meas))) ** 2,
                    1e-300)
    return float(np.mean(slow_res**2)) / explained


@dataclass(frozen=True, eq=False)
class StartUp:
    """A record's start-up as the replay compares its runs with it.

    Attributes
    ----------
    runner : FmuRunner
        The plant FMU.
    start : dict
        The plant's start values but the frictions (:func:`replay_start`).
    measured : dict
        Channel -> its first ``window`` seconds as measured (omega_td [rad/s], tau_m and
        tau_surface [N*m], those the record has).
    levels : dict
        Channel -> its noise (:func:`estimators.noise_level.noise_level` of the whole record).
    sigma : dict
        Channel -> the noise standard deviation the cost divides by [channel unit].
    fs : float
        Sample rate [Hz].
    n : int
        Samples in the window.
    n_eff : float
        Independent samples per channel in the window (shrunk for band-limited noise).
    """

    runner: FmuRunner
    start: dict[str, StartValue]
    measured: dict[str, np.ndarray]
    levels: dict[str, NoiseLevel]
    sigma: dict[str, float]
    fs: float
    n: int
    n_eff: float

    @property
    def channels(self) -> tuple[str, ...]:
        return tuple(self.measured)

    def run(self, mu_s: float, mu_k: float) -> dict[str, np.ndarray]:
        """The plant from rest over the window at (mu_s, mu_k): each channel's samples."""
        return self.runner.run({**self.start, "mu_s": float(mu_s), "mu_k": float(mu_k)},
                               stop_time=(self.n - 1) / self.fs, step=1.0 / self.fs,
                               outputs=list(self.channels))

    def cost(self, mu_s: float, mu_k: float) -> float:
        """J(mu_s, mu_k): the noise-weighted mean squared error over the channels (module
        docstring)."""
        out = self.run(mu_s, mu_k)
        return float(sum(np.mean((out[c] - self.measured[c]) ** 2) / self.sigma[c] ** 2
                         for c in self.channels))

    def residual_ratio(self, mu_s: float, mu_k: float, cfg: ReplayConfig) -> dict[str, float]:
        """Channel -> :func:`slow_residual_ratio` of the replay at (mu_s, mu_k)."""
        out = self.run(mu_s, mu_k)
        return {c: slow_residual_ratio(out[c] - m, m, self.levels[c], self.fs, cfg)
                for c, m in self.measured.items()}


def start_up(record: Record, cfg: ReplayConfig, runner: FmuRunner | None = None) -> StartUp:
    """The record's start-up for the replay.

    Raises
    ------
    EstimationError
        When the record cannot be replayed (:func:`replay_start`), is shorter than the window
        or does not start at rest.
    """
    start = replay_start(record)
    if record.duration < cfg.window:
        raise EstimationError(f"the record lasts {record.duration:g} s; the replay fits the "
                              f"first {cfg.window:g} s")
    fs = float(record.sample_rate)
    n = int(round(cfg.window * fs)) + 1
    whole = {c: np.asarray(record.channel(c), float)
             for c in ("omega_td", "tau_m", "tau_surface") if c in record.channels}
    levels = {c: noise_level(x, fs) for c, x in whole.items()}
    noise = {c: _sigma(levels[c], x, fs) for c, x in whole.items()}
    omega_c = float(record.parameter("omega_c"))
    omega_0 = float(np.median(whole["omega_td"][:n][:max(1, int(0.25 * fs))]))
    if abs(omega_0) > omega_c + 3.0 * noise["omega_td"][0]:
        raise EstimationError(f"the record does not start at rest (omega_td over the first "
                              f"0.25 s: median {omega_0:.3g} rad/s, stick band {omega_c:.3g} "
                              "rad/s): the replay starts from rest")
    runner = runner or get_runner(cfg.fmu if cfg.fmu is not None else default_fmu("DrillString"))
    return StartUp(runner, start, {c: x[:n] for c, x in whole.items()}, levels,
                   {c: sigma for c, (sigma, _) in noise.items()}, fs, n,
                   n * min(share for _, share in noise.values()))


def _coarse_grid(mu_k: float, cfg: ReplayConfig) -> np.ndarray:
    """mu_s from mu_k + coarse_step to ratio_max * mu_k [-]. np.arange accumulates the step
    (its values differ from :func:`estimators.scan.coarse_grid`'s in the last bit), kept so
    that the replay's numbers stay those measured in docs/hybrid.md. Never above the plant's
    maximum of mu_s (a mu_k above 0.4 took the row past it, and every replay failed)."""
    grid = np.arange(mu_k + cfg.coarse_step, cfg.ratio_max * mu_k + 1e-12, cfg.coarse_step)
    grid = grid[grid <= MU_S_MAX]
    if grid.size < 3:
        raise EstimationError(f"mu_k = {mu_k:.4g} leaves fewer than 3 coarse trial values")
    return grid


def _passes(ratio: Mapping[str, float], cfg: ReplayConfig) -> bool:
    return max(ratio.values()) <= cfg.residual_rejected


def _scan_start_up(scan: Scan, replay: StartUp, mu_k: float, k_range: tuple[float, float],
                   cfg: ReplayConfig) -> tuple[float, float, dict[str, float]]:
    """The scan of the module docstring: (mu_k of the best fit's row, its mu_s, its residual
    ratios)."""
    lo_k, hi_k = k_range

    def coarse(k: float) -> np.ndarray:
        return _coarse_grid(k, cfg)

    def fine(ks: Sequence[float], anchor: tuple[float, float], half: float) -> ScannedRow:
        return scan.fine_rows(ks, anchor, cfg.fine_half_width, half, cfg.step,
                              cfg.max_extensions)

    # first at the RDF's mu_k, the most robust estimate there is of it
    k_best = mu_k
    m_0, _ = scan.coarse_rows([k_best], coarse)
    mu_s = fine([k_best], (m_0, k_best), cfg.fine_half_width).plateau(cfg.plateau)
    ratio = replay.residual_ratio(mu_s, k_best, cfg)
    if not _passes(ratio, cfg) and hi_k > lo_k:
        # not reproduced there: look for the mu_k within the RDF's interval that does
        m_0, k_0 = scan.coarse_rows([lo_k, hi_k], coarse)
        m = max(3, math.ceil((hi_k - lo_k) / (cfg.mu_k_spacing * mu_k)) + 1)
        ks = sorted({float(k) for k in np.linspace(lo_k, hi_k, m)} - {k_best})
        if k_0 != k_best:  # its first row sat in the valley of the RDF's mu_k
            del scan.fine[k_best]
        best = fine([k_0, *ks, mu_k], (m_0, k_0), 0.5 * cfg.fine_half_width)
        k_best, mu_s = best.fixed, best.plateau(cfg.plateau)
        ratio = replay.residual_ratio(mu_s, k_best, cfg)
    elif _passes(ratio, cfg):
        # rows across the interval, for the interval: the best mu_s jumps with mu_k (on
        # the example well noise-free, 0.278 at mu_k 0.166, 0.316 at 0.167, 0.266 at
        # 0.172 for the true 0.30 at 0.17), so the ends alone do not bound it
        m = max(3, math.ceil((hi_k - lo_k) / (cfg.interval_spacing * mu_k)) + 1)
        fine([float(k) for k in np.linspace(lo_k, hi_k, m)], (mu_s, k_best), cfg.row_half_width)
    return k_best, mu_s, ratio


def replay_fit(record: Record, mu_k: float, mu_k_interval: tuple[float, float],
               cfg: ReplayConfig | None = None, runner: FmuRunner | None = None) -> ReplayFit:
    """Scan mu_s at ``mu_k`` by replaying the record's start-up (module docstring)."""
    cfg = cfg or ReplayConfig()
    t0 = time.perf_counter()
    try:
        replay = start_up(record, cfg, runner)
    except EstimationError as exc:
        return ReplayFit(None, None, str(exc), runtime=time.perf_counter() - t0)
    lo_k, hi_k = sorted((float(mu_k_interval[0]), float(mu_k_interval[1])))
    lo_k, hi_k = min(lo_k, mu_k), max(hi_k, mu_k)
    scan = Scan(CostCache(replay.cost))
    try:
        k_best, mu_s, ratio = _scan_start_up(scan, replay, float(mu_k), (lo_k, hi_k), cfg)
    except (FmuError, EstimationError) as exc:
        return ReplayFit(None, None, f"the replay failed: {exc}", runtime=time.perf_counter() - t0)
    fit = ReplayFit(None, None, "", ratio, scan.fine, scan.coarse, replay.channels,
                    time.perf_counter() - t0, mu_k=k_best)
    if not _passes(ratio, cfg):
        worst = max(ratio, key=ratio.__getitem__)
        fit.reason = (f"the best replay does not reproduce the record's start-up: its {worst} "
                      f"residual below {cfg.gate_hz:g} Hz holds {ratio[worst]:.1f} times what the "
                      f"noise explains (at most {cfg.residual_rejected:g}); the model, the string "
                      "or the controller does not describe this record")
        fit.held_back = mu_s
        return fit
    # each mu_k row's likelihood set (mu_k ranges over the RDF's interval), and any coarse trial
    # as good as the best: another basin that fits as well must lie inside the interval
    found = scan.result(k_best, cfg.plateau, CHI2_90 / replay.n_eff)
    # the scan's resolution: the grid's half step, and the plateau structure's own bias
    margin = 0.5 * cfg.step + cfg.systematic * found.mu_s
    fit.mu_s, fit.interval = found.mu_s, (found.interval[0] - margin, found.interval[1] + margin)
    return fit


def replay_candidate(record: Record, mu_k: float, mu_k_interval: tuple[float, float],
                     cfg: ReplayConfig | None = None) -> tuple[Candidate, dict[str, Any]]:
    """The replay as a mu_s candidate (decisive when it reproduces the record) and a summary of
    its fit for the diagnostics."""
    fit = replay_fit(record, mu_k, mu_k_interval, cfg)
    summary: dict[str, Any] = {"residual_ratio": fit.residual_ratio, "channels": fit.channels,
                               "runtime": fit.runtime, "held_back": fit.held_back,
                               "mu_k_row": fit.mu_k}
    if fit.mu_s is None:
        return Candidate(REPLAY_SOURCE, None, None, fit.reason, fit.runtime), summary
    assert fit.interval is not None
    return (Candidate(REPLAY_SOURCE, fit.mu_s, fit.interval, "", fit.runtime, decisive=True),
            summary)


__all__ = ["REPLAY_SOURCE", "ReplayConfig", "ReplayFit", "StartUp", "replay_candidate",
           "replay_fit", "replay_start", "start_up"]
