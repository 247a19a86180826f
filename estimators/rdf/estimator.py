"""The Recursive Dynamics Framework estimator (paper section IV, Algorithm 2).

``estimate(record)`` returns mu_k and omega_c (mu_s is None: the method cannot see it):

1. The string geometry and the side-force profile come from the record's parameters
   (:class:`harness.well.Well`); the march's grid from the sample rate (:mod:`.march`).
2. Surface signals: tau(t, 0) = ``tau_surface`` and omega(t, 0) = ``omega_td`` (Algorithm 2's
   inputs), or with ``torque="motor"`` tau(t, 0) = tau_m - J_TD*d(omega_td)/dt.
3. Noise level of the data: the noise of each surface signal, white or band-limited, from its
   second differences at several lags (:mod:`estimators.noise_level`); the march's impulse
   response predicts the noise it puts on omega_hat(t, L) for any low-pass cut-off
   (:mod:`.signals`). The cut-offs follow:

   - ``noise_cutoff``: the highest cut-off at which that noise is at most ``mask_noise``
     (None = no filter needed, e.g. noise-free data);
   - fit mask: None when no filter is needed, else the higher of ``noise_cutoff`` and the
     physics cut-off ``physics_cutoff/T`` (T the surface-to-bit travel time: it keeps the first
     two quarter-wave torsional modes (2n-1)/(4T) and the stick-slip fundamental with its
     harmonics). Filtering below it smears the stick phases into the mask (measured: mu_k
     biased by 2-3% at 0.3 Hz). The noise that remains only makes the mask stricter.
   - search: ``noise_cutoff`` (at 10 dB about 0.05 Hz): the omega_c search needs omega_hat to
     a fraction of an rpm, which at 10 dB only a record with slow phases can give.
4. Fit: a(t) from the *unfiltered* surface signals (the march is linear with unit DC gain from
   tau(t, 0) to tau_hat(t, L), so white noise averages out and no filter bias enters), the
   mask from the fit-mask-filtered signals: samples whose whole domain of dependence has
   omega_hat > ``omega_c_upper``. mu_k from the CasADi QP (:class:`.fit.KineticFit`); with
   ``fit_damping`` jointly with k_t (:class:`.fit.DampingFit`).
5. omega_c: residuals and cone minima from the search-filtered signals, epsilon from their
   noise floor at the upper bound, and the dichotomy (:mod:`.search`).
6. Intervals (:mod:`.uncertainty`): mu_k's from the least squares with the residuals' own
   correlated noise; omega_c's from the dichotomy's bracket (below) and the lowest speed the
   string is seen dwelling at (above). omega_c is returned only when that interval is within
   ``omega_c_accuracy`` of its midpoint; otherwise it is None and ``reasons["omega_c"]`` says
   why (on 60 rpm stick-slip records the string crosses the stick band too fast).

The record is checked first (:mod:`estimators.checks`): channels, finite samples, uniform
sampling, length, and every well/string parameter by name (nothing is filled in by default).

Diagnostics (``FrictionEstimate.diagnostics``): ``samples_used``, ``residual_rms`` [N*m],
``s_curve`` (:class:`.search.SCurve`), ``omega_c_search`` (:class:`.search.OmegaCSearch`),
``omega_c_identified``, ``omega_c_interval`` [rad/s] (the interval whether or not omega_c is
returned), ``mu_k_sd`` [-], ``cutoffs`` [Hz], ``noise_sigma``, ``noise`` (the
:class:`~estimators.noise_level.NoiseLevel` of each surface signal), ``bit_speed_noise`` [rad/s],
``k_t`` [1/s] (and ``damping`` with ``fit_damping``), ``torque_source``, ``torque_zero``
(:func:`estimators.sensor.torque_zero`: the torque channels' zero from an at-rest start, or
None), ``coulomb_integral``
[N*m], ``travel_time`` [s], and the fit's series ``time``, ``tau_bit`` (tau_hat(t, L) at
mu_k_hat), ``cone_min`` and ``mask``. :func:`.plot.plot_s_curve` draws the S curve.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from estimators.base import EstimationError, FrictionEstimate
from estimators.checks import Requirements, check_record, require_samples, well_of
from estimators.noise_check import BalanceCheck, check_noise_model
from estimators.noise_level import RESOLVED_BANDWIDTH, NoiseLevel, noise_level
from estimators.sensor import torque_zero
from harness.record import Record
from harness.units import RPM
from harness.well import Well

from .fit import DampingFit, kinetic_fit
from .march import MarchGrid, MarchResult, friction_derivative, march
from .search import EpsilonModel, OmegaCSearch, SCurve, dichotomy, s_value
from .signals import NoisePropagation, lowpass, surface_torque_from_motor
from .uncertainty import Z, dwell_speed, mean_variance, sandwich, symmetric

TORQUE_SOURCES = ("surface", "motor", "auto")


@dataclass(frozen=True)
class RdfConfig:
    """Settings of the RDF estimator (SI units: rad/s, s, Hz, N*m).

    Attributes
    ----------
    omega_c_upper : float
        Algorithm 2's upper bound omega_c_bar on omega_c [rad/s]; mu_k is fitted there.
    omega_c_lower : float
        Algorithm 2's lower bound [rad/s].
    eta : float
        Dichotomy tolerance [rad/s].
    z : float
        Level of the epsilon test in standard deviations (see :mod:`.search`).
    torque : str
        ``"surface"``: tau(t, 0) = tau_surface (a torque sub); ``"auto"``: surface when the
        record has tau_surface, else motor (``diagnostics["torque"]`` says which);
        ``"motor"``: tau(t, 0) =
        tau_m - J_TD*d(omega_td)/dt.
    fit_damping : bool
        Estimate k_t with mu_k (bounded NLS) instead of taking the record's k_t.
    k_t_bounds : (float, float)
        Bounds of k_t in the joint fit [1/s].
    k_t : float or None
        Damping to use [1/s]; None reads ``k_t`` from the record.
    half_width : int
        Fractional-step interpolation uses 2*half_width samples.
    mask_noise : float
        Standard deviation of omega_hat(t, L) noise a mask may carry [rad/s].
    physics_cutoff : float
        Lowest fit-mask cut-off, in units of 1/T (T the travel time) [-].
    min_cutoff : float
        Lowest search cut-off [Hz].
    min_samples : int
        Fewer kinematic samples than this at the upper bound is an error.
    curve_points : int
        Bounds of the diagnostic S curve.
    residual_window : float
        Window of the local-mean residual in the S statistic, in travel times [-]
        (see :mod:`.search`).
    upper_margin : float
        The search identifies omega_c only if S <= epsilon at (1 - upper_margin)*omega_c_upper
        (a clean upper bound, the premise of Algorithm 2) [-].
    model_error : float
        Systematic error of the marched bit torque in kinematic mode, relative to the Coulomb
        torque mu_k*integral(r_o*F_N) [-]; its square enters epsilon (see :mod:`.search`).
    fit_mask_cutoff, search_cutoff : float, None or "auto"
        Override the cut-offs [Hz] (None: unfiltered); "auto" chooses them from the noise level.
    interval_lags : float
        Window of the residuals' correlation in mu_k's interval, in travel times [-].
    interval_model_error : float
        The scheme's systematic error of mu_k noise-free, relative [-]; in quadrature in
        mu_k's interval (:mod:`.uncertainty`).
    dwell : float
        The upper end of omega_c's interval is the lowest speed the string is seen at for this
        many travel times [-] (:mod:`.uncertainty`).
    omega_c_accuracy : float
        omega_c is returned only when its interval's half width is at most this share of its
        midpoint [-].
    """

    omega_c_upper: float = 30.0 * RPM
    omega_c_lower: float = 0.0
    eta: float = 0.25 * RPM
    z: float = 3.0
    torque: str = "surface"
    fit_damping: bool = False
    k_t_bounds: tuple[float, float] = (0.0, 1.0)
    k_t: float | None = None
    half_width: int = 3
    mask_noise: float = 0.1
    physics_cutoff: float = 1.0
    min_cutoff: float = 0.02
    min_samples: int = 100
    curve_points: int = 61
    residual_window: float = 0.5
    upper_margin: float = 0.1
    model_error: float = 0.005
    fit_mask_cutoff: float | None | str = "auto"
    search_cutoff: float | None | str = "auto"
    interval_lags: float = 4.0
    interval_model_error: float = 0.0015
    dwell: float = 5.0
    omega_c_accuracy: float = 0.15

    def __post_init__(self) -> None:
        if self.torque not in TORQUE_SOURCES:
            raise ValueError(f"torque must be one of {TORQUE_SOURCES}, got {self.torque!r}")
        if not 0 <= self.omega_c_lower < self.omega_c_upper:
            raise ValueError("need 0 <= omega_c_lower < omega_c_upper")


@dataclass
class SurfaceSignals:
    """tau(t, 0) [N*m] and omega(t, 0) [rad/s] as the march uses them, and where they came from."""

    tau0: np.ndarray
    omega0: np.ndarray
    source: str
    derivative_cutoff: float | None = None


@dataclass
class Cutoffs:
    """Low-pass cut-offs [Hz] (None: unfiltered) and the noise they leave on omega_hat(t, L)."""

    noise: float | None
    fit_mask: float | None
    search: float | None
    physics: float


def _surface_signals(record: Record, cfg: RdfConfig, noisy: bool, f_phys: float) -> SurfaceSignals:
    if cfg.torque == "surface":
        return SurfaceSignals(np.asarray(record.tau_surface, float),
                              np.asarray(record.omega_td, float), "tau_surface")
    J_TD = float(record.parameter("J_TD"))
    fd = f_phys if noisy else None
    tau0 = surface_torque_from_motor(record.tau_m, record.omega_td, J_TD, record.sample_rate, fd)
    return SurfaceSignals(tau0, np.asarray(record.omega_td, float),
                          "tau_m - J_TD*d(omega_td)/dt", fd)


def _march_filtered(grid: MarchGrid, sig: SurfaceSignals, cutoff: float | None, fs: float,
                    k_t: float) -> MarchResult:
    return march(grid, lowpass(sig.tau0, cutoff, fs), lowpass(sig.omega0, cutoff, fs), k_t)


@dataclass
class Conditioning:
    """Surface signals, their noise and the cut-offs chosen from it."""

    signals: SurfaceSignals
    cutoffs: Cutoffs
    noise_tau: NoiseLevel
    noise_omega: NoiseLevel
    propagation: NoisePropagation

    @property
    def sigma_tau(self) -> float:
        return self.noise_tau.sigma

    @property
    def sigma_omega(self) -> float:
        return self.noise_omega.sigma


@dataclass
class UpperBoundFit:
    """The fit at the upper bound: mu_k (and k_t), the marched series and the mask."""

    mu_k: float
    k_t: float
    a: np.ndarray
    b: np.ndarray
    index: np.ndarray
    cone_min: np.ndarray
    mask: np.ndarray
    damping: dict[str, float] | None = None
    a_slope: np.ndarray | None = None  # d a/d k_t at the joint fit's k_t [N*m*s]

    @property
    def residual(self) -> np.ndarray:
        """tau_hat(t, L) = a + mu_k*b [N*m]."""
        return self.a + self.mu_k * self.b


def _condition(record: Record, cfg: RdfConfig, grid: MarchGrid, k_t: float) -> Conditioning:
    fs = float(record.sample_rate)
    f_phys = min(cfg.physics_cutoff / grid.travel_time, 0.45 * fs)
    prop = NoisePropagation.of(grid, k_t)
    # Is the data noisy enough to need filters? Decided on the channels as measured.
    raw_tau = record.tau_surface if cfg.torque == "surface" else record.tau_m
    noise_omega = noise_level(record.omega_td, fs)
    noise_raw = noise_level(raw_tau, fs)
    noisy = prop.bit_speed_noise(noise_raw, noise_omega, None) > cfg.mask_noise
    sig = _surface_signals(record, cfg, noisy, f_phys)
    noise_tau = noise_raw if cfg.torque == "surface" else noise_level(sig.tau0, fs)
    f_noise = prop.cutoff_for(noise_tau, noise_omega, cfg.mask_noise, cfg.min_cutoff)
    cut = Cutoffs(noise=f_noise, fit_mask=None if f_noise is None else max(f_noise, f_phys),
                  search=f_noise, physics=f_phys)
    if cfg.fit_mask_cutoff != "auto":
        cut.fit_mask = cfg.fit_mask_cutoff  # type: ignore[assignment]
    if cfg.search_cutoff != "auto":
        cut.search = cfg.search_cutoff  # type: ignore[assignment]
    return Conditioning(sig, cut, noise_tau, noise_omega, prop)


def _check_balance(record: Record, cond: Conditioning) -> BalanceCheck | None:
    """The noise estimates against the top drive's torque balance (estimators.noise_check),
    with the RDF's own estimates of the channels it read."""
    levels = {"omega_td": cond.noise_omega}
    if cond.signals.source == "tau_surface":
        levels["tau_surface"] = cond.noise_tau
    return check_noise_model(record, "the RDF", levels)


def _fit_upper_bound(cfg: RdfConfig, grid: MarchGrid, cond: Conditioning, fs: float,
                     k_t: float) -> UpperBoundFit:
    sig, cut = cond.signals, cond.cutoffs
    raw = march(grid, sig.tau0, sig.omega0, k_t)
    b = friction_derivative(grid, sig.tau0.size)
    cone = raw.cone_min if cut.fit_mask is None else \
        _march_filtered(grid, sig, cut.fit_mask, fs, k_t).cone_min
    mask = cone > cfg.omega_c_upper
    M0 = int(mask.sum())
    if M0 < cfg.min_samples:
        raise EstimationError(_no_kinematic_samples(cfg, cond, M0))
    qp = kinetic_fit(raw.tau_bit.size)
    qp.set_data(raw.tau_bit, b)
    fit = UpperBoundFit(qp.solve(mask), k_t, raw.tau_bit, b, raw.index, cone, mask)
    if not cfg.fit_damping:
        return fit
    surrogate = _damping_surrogate(grid, sig, cut.fit_mask, fs, k_t, fit.a)
    joint = DampingFit(surrogate, b, mask, cfg.k_t_bounds).solve(fit.mu_k, k_t)
    lo, hi = cfg.k_t_bounds
    h = 1e-3 * (hi - lo)
    k_a, k_b = max(joint.k_t - h, lo), min(joint.k_t + h, hi)
    slope = (surrogate(k_b) - surrogate(k_a)) / (k_b - k_a)
    a = march(grid, sig.tau0, sig.omega0, joint.k_t).tau_bit
    if cut.fit_mask is not None:
        cone = _march_filtered(grid, sig, cut.fit_mask, fs, joint.k_t).cone_min
    else:
        cone = march(grid, sig.tau0, sig.omega0, joint.k_t).cone_min
    return UpperBoundFit(joint.mu_k, joint.k_t, a, b, raw.index, cone, mask,
                         damping=dict(asdict(joint), k_t_nominal=k_t), a_slope=slope)


def _no_kinematic_samples(cfg: RdfConfig, cond: Conditioning, M0: int) -> str:
    """Why the fit has too few samples: the measurement noise, when it alone lowers the cone
    minima below the bound, else the string's motion."""
    cut = cond.cutoffs
    sd = cond.propagation.bit_speed_noise(cond.noise_tau, cond.noise_omega, cut.fit_mask)
    head = (f"only {M0} samples (need {cfg.min_samples}) have their whole domain of dependence "
            f"kinematic (omega_hat > {cfg.omega_c_upper / RPM:.1f} rpm everywhere along the "
            "string)")
    noise = (f"the noise of {cond.signals.source} ({cond.noise_tau.describe('N.m')}) and "
             f"omega_td ({cond.noise_omega.describe('rad/s')}) leaves {sd / RPM:.2g} rpm (1 sd) on "
             "the marched bit speed after the "
             + ("unfiltered march" if cut.fit_mask is None else f"{cut.fit_mask:.3g} Hz filter "
                "of the mask"))
    if 3.0 * sd > 0.5 * cfg.omega_c_upper:
        return (f"{head}: the record is too noisy at low frequencies for the RDF: {noise}, and "
                f"a clean mask needs about {cfg.mask_noise / RPM:.2g} rpm; a lower filter would "
                "smear the stick phases into the fit. Measure with less noise (or a torque sub "
                "with a lower noise floor)")
    unresolved = [name for name, n in ((cond.signals.source, cond.noise_tau),
                                        ("omega_td", cond.noise_omega)) if not n.resolved]
    if unresolved:
        return (f"{head}: either the string never rotates freely in this record, or "
                f"{' and '.join(unresolved)} carry noise band-limited below about "
                f"{RESOLVED_BANDWIDTH:.1g} Hz, which second differences cannot tell from the "
                f"string's own dynamics ({noise} as far as they see). Check the sensors' "
                "bandwidth and noise; else record a phase of steady rotation (a higher "
                "set-point) or lower omega_c_upper")
    return (f"{head}: the string never rotates freely in this record ({noise}, so noise "
            "does not explain it). Record a phase of steady rotation (a higher set-point) or "
            "lower omega_c_upper")


def _search_omega_c(cfg: RdfConfig, grid: MarchGrid, cond: Conditioning, fit: UpperBoundFit,
                    fs: float) -> tuple[OmegaCSearch | None, SCurve, int, np.ndarray]:
    """Residuals and masks from the same (search-filtered) signals, so that a filter's smear
    enters both alike; then epsilon, the dichotomy and the diagnostic S curve. Also returns
    the search's cone minima."""
    if cond.cutoffs.search == cond.cutoffs.fit_mask:
        r_s, cone_s = fit.residual, fit.cone_min
    else:
        srch = _march_filtered(grid, cond.signals, cond.cutoffs.search, fs, fit.k_t)
        r_s, cone_s = srch.tau_bit + fit.mu_k * fit.b, srch.cone_min
    window = max(1, int(round(cfg.residual_window * grid.travel_time * fs)))
    search = None
    mask_s0 = cone_s > cfg.omega_c_upper
    if mask_s0.sum() >= 2:
        floor = (cfg.model_error * fit.mu_k * grid.coulomb_total) ** 2
        model = EpsilonModel.measure(r_s, mask_s0, cfg.z, window, floor)
        search = dichotomy(r_s, cone_s, model, cfg.omega_c_lower, cfg.omega_c_upper, cfg.eta,
                           window, cfg.upper_margin)
    curve = _s_curve(cfg, r_s, cone_s, search.model if search else None, fit.a, fit.b,
                     fit.cone_min, window)
    return search, curve, window, cone_s


@dataclass
class OmegaCResult:
    """omega_c's interval [rad/s], whether it identifies omega_c, and why not."""

    interval: tuple[float, float] | None
    identified: bool
    reason: str
    dwell_speed: float = math.inf


def _omega_c_interval(cfg: RdfConfig, grid: MarchGrid, cond: Conditioning,
                      search: OmegaCSearch | None, cone_s: np.ndarray, fs: float) -> OmegaCResult:
    """The interval of :mod:`.uncertainty` and the identification rule."""
    excite = "a record that dwells near omega_c identifies it (estimators.rdf.omega_c_excitation)"
    if search is None:
        return OmegaCResult(None, False, "too few kinematic samples at the upper bound to measure "
                                         f"the residual's noise floor; {excite}")
    if not search.identified:
        if not search.clean_upper:
            why = (f"the residual departs from kinetic friction already at "
                   f"{(1 - cfg.upper_margin) * cfg.omega_c_upper / RPM:.1f} rpm, just below the "
                   "upper bound (stick phases smeared into the mask by the noise filter)")
        elif all(st.exceeded for st in search.steps):
            why = "the residual departs from kinetic friction at every bound tried"
        else:
            why = (f"the residual never departs from kinetic friction down to "
                   f"{search.upper / RPM:.2f} rpm: the string crosses the stick band too fast to "
                   "leave a trace")
        return OmegaCResult(None, False, f"{why}; {excite}")
    sd = cond.propagation.bit_speed_noise(cond.noise_tau, cond.noise_omega, cond.cutoffs.search)
    v = dwell_speed(cone_s, search.lower, int(round(cfg.dwell * grid.travel_time * fs)))
    low = max(search.lower - Z * sd, 0.0)
    high = max(v, search.upper) + Z * sd
    if not math.isfinite(high):
        return OmegaCResult(None, False, (
            f"the residual departs from kinetic friction below {search.upper / RPM:.2f} rpm, but "
            f"the string is never seen rotating above that for {cfg.dwell:g} travel times, so "
            f"nothing bounds omega_c from above; {excite}"), v)
    mid, half = 0.5 * (low + high), 0.5 * (high - low)
    if half > cfg.omega_c_accuracy * mid:
        return OmegaCResult((low, high), False, (
            f"omega_c lies between {low / RPM:.1f} and {high / RPM:.1f} rpm: the residual departs "
            f"from kinetic friction below {search.upper / RPM:.2f} rpm, but the string spends "
            f"{cfg.dwell:g} travel times above that speed only up to {v / RPM:.1f} rpm "
            f"(+-{100 * half / mid:.0f}%, more than the +-{100 * cfg.omega_c_accuracy:.0f}% that "
            f"counts as identified); {excite}"), v)
    return OmegaCResult((low, high), True, "", v)


def _mu_k_interval(cfg: RdfConfig, grid: MarchGrid, fit: UpperBoundFit,
                   fs: float) -> tuple[tuple[float, float], float]:
    """(interval, standard deviation) of mu_k (:mod:`.uncertainty`)."""
    lags = int(round(cfg.interval_lags * grid.travel_time * fs))
    if fit.damping is None:
        sd = math.sqrt(mean_variance(fit.residual, fit.mask, lags)) / grid.coulomb_total
    else:
        design = np.column_stack([fit.b, fit.a_slope])
        sd = math.sqrt(float(sandwich(design, fit.residual, fit.mask, lags)[0, 0]))
    return symmetric(fit.mu_k, sd, cfg.interval_model_error * fit.mu_k), sd


def required_samples(cfg: RdfConfig, grid: MarchGrid) -> int:
    """Samples the RDF needs: what the march consumes at both ends and ``cfg.min_samples``."""
    return 2 * grid.loss + cfg.min_samples + 1


def min_duration(config: RdfConfig | None, well: Well, sample_rate: float) -> float:
    """The shortest record [s] :func:`estimate` accepts on ``well`` at ``sample_rate`` [Hz]."""
    cfg = config or RdfConfig()
    grid = MarchGrid.from_well(well, 1.0 / sample_rate, cfg.half_width)
    return (required_samples(cfg, grid) - 1) / sample_rate


def estimate(record: Record, config: RdfConfig | None = None) -> FrictionEstimate:
    """Estimate mu_k and omega_c from a record (see the module docstring).

    Returns
    -------
    FrictionEstimate
        ``mu_k`` with its interval; ``omega_c`` with its interval when the record identifies
        it, else None with ``reasons["omega_c"]`` (diagnostics["omega_c_hat"] still holds the
        dichotomy's value, ``omega_c_interval`` the interval found); ``mu_s`` None (the method
        does not see it).

    Raises
    ------
    EstimationError
        When the record lacks a channel, metadata or samples (:mod:`estimators.checks`), is too
        short for the march and the fit, or has too few samples whose whole domain of
        dependence is kinematic at the upper bound (the message says whether the noise or the
        string's motion is why).
    """
    cfg = config or RdfConfig()
    t_start = _time.perf_counter()
    if cfg.torque == "auto":
        cfg = replace(cfg, torque="surface" if record.tau_surface is not None else "motor")
    if cfg.torque == "surface" and record.tau_surface is None:
        raise EstimationError("this record has no tau_surface (torque sub), which Algorithm 2 "
                              "needs; use RdfConfig(torque='motor') to rebuild tau(t,0) from tau_m")
    channels = ("tau_surface" if cfg.torque == "surface" else "tau_m", "omega_td")
    needs = (("k_t",) if cfg.k_t is None else ()) + (("J_TD",) if cfg.torque == "motor" else ())
    fs = check_record(record, Requirements("the RDF", channels, needs))
    well = well_of(record, "the RDF")
    grid = MarchGrid.from_well(well, 1.0 / fs, cfg.half_width)
    require_samples(record, required_samples(cfg, grid), "the RDF",
                    f" (the march of this {well.length:.0f} m string consumes {2 * grid.loss} "
                    f"and the fit needs {cfg.min_samples} more)")
    k_t = float(record.parameter("k_t")) if cfg.k_t is None else float(cfg.k_t)
    cond = _condition(record, cfg, grid, k_t)
    balance = _check_balance(record, cond)
    fit = _fit_upper_bound(cfg, grid, cond, fs, k_t)
    search, curve, window, cone_s = _search_omega_c(cfg, grid, cond, fit, fs)
    omc = _omega_c_interval(cfg, grid, cond, search, cone_s, fs)
    mu_k_interval, mu_k_sd = _mu_k_interval(cfg, grid, fit, fs)
    intervals = {"mu_k": mu_k_interval}
    reasons = {}
    omega_c = None
    if omc.identified and omc.interval is not None:
        omega_c = 0.5 * (omc.interval[0] + omc.interval[1])
        intervals["omega_c"] = omc.interval
    else:
        reasons["omega_c"] = omc.reason
    diag = _diagnostics(record, grid, cond, fit, search, curve, window)
    diag["torque_zero"] = torque_zero(record)
    diag["torque_balance"] = balance
    diag["torque"] = cfg.torque
    diag.update(omega_c_identified=omc.identified, omega_c_interval=omc.interval,
                omega_c_dwell_speed=omc.dwell_speed, mu_k_sd=mu_k_sd)
    return FrictionEstimate(method="rdf", mu_s=None, mu_k=float(fit.mu_k), omega_c=omega_c,
                            runtime=_time.perf_counter() - t_start, diagnostics=diag,
                            intervals=intervals, reasons=reasons)


def _diagnostics(record: Record, grid: MarchGrid, cond: Conditioning, fit: UpperBoundFit,
                 search: OmegaCSearch | None, curve: SCurve, window: int) -> dict[str, Any]:
    cut, prop = cond.cutoffs, cond.propagation
    st, so = cond.sigma_tau, cond.sigma_omega
    out: dict[str, Any] = {
        "samples_used": int(fit.mask.sum()),
        "residual_rms": float(np.sqrt(np.mean(fit.residual[fit.mask] ** 2))),
        "k_t": fit.k_t,
        "torque_source": cond.signals.source,
        "cutoffs": {"fit_mask": cut.fit_mask, "search": cut.search, "physics": cut.physics,
                    "noise": cut.noise, "derivative": cond.signals.derivative_cutoff},
        "noise_sigma": {"tau0": st, "omega0": so},
        "noise": {"tau0": cond.noise_tau, "omega0": cond.noise_omega},
        "bit_speed_noise": {"raw": prop.bit_speed_noise(st, so, None),
                            "fit_mask": prop.bit_speed_noise(st, so, cut.fit_mask),
                            "search": prop.bit_speed_noise(st, so, cut.search)},
        "omega_c_search": search,
        "omega_c_hat": search.omega_c_hat if search else None,
        "omega_c_identified": bool(search.identified) if search else False,
        "s_curve": curve,
        "coulomb_integral": grid.coulomb_total,
        "travel_time": grid.travel_time,
        "march_loss": grid.loss,
        "residual_window": window,
        "time": np.asarray(record.time)[fit.index],
        "tau_bit": fit.residual,
        "cone_min": fit.cone_min,
        "mask": fit.mask,
    }
    if fit.damping is not None:
        out["damping"] = fit.damping
    return out


def _damping_surrogate(grid: MarchGrid, sig: SurfaceSignals, cutoff: float | None, fs: float,
                       k_nom: float, a_nom: np.ndarray) -> Any:
    """k_t -> a(t; k_t) for the joint fit.

    The march is linear in the data, and k_t multiplies the speed field in it: with noisy data
    that regressor is noisy and least squares would pull k_t towards 0 (errors in variables;
    measured at 10 dB: k_t 0.03 for 0.1). So the *change* of a with k_t is taken from the
    fit-mask-filtered signals and added to the unfiltered a at the nominal k_t:
    a(k) = a_raw(k_nom) + a_f(k) - a_f(k_nom). Unfiltered data (cutoff None) gives a_raw(k).
    """
    if cutoff is None:
        return lambda k: march(grid, sig.tau0, sig.omega0, k).tau_bit
    tau_f, omega_f = lowpass(sig.tau0, cutoff, fs), lowpass(sig.omega0, cutoff, fs)
    base = march(grid, tau_f, omega_f, k_nom).tau_bit
    return lambda k: a_nom + march(grid, tau_f, omega_f, k).tau_bit - base


def _s_curve(cfg: RdfConfig, r_s: np.ndarray, cone_s: np.ndarray, model: EpsilonModel | None,
             a: np.ndarray, b: np.ndarray, cone_fit: np.ndarray, window: int) -> SCurve:
    """S and epsilon on a grid of bounds; mu_k refitted at each (the same one-variable least
    squares as the CasADi QP, in closed form: -sum(a*b)/sum(b*b) over the mask)."""
    bounds = np.linspace(cfg.omega_c_lower, cfg.omega_c_upper, cfg.curve_points)
    S = np.zeros(bounds.size)
    M = np.zeros(bounds.size, dtype=int)
    eps = np.full(bounds.size, np.nan)
    mus = np.full(bounds.size, np.nan)
    fit_m = np.zeros(bounds.size, dtype=int)
    for i, w in enumerate(bounds):
        S[i], M[i] = s_value(r_s, cone_s, w, window)
        if model is not None and M[i] > 0:
            eps[i] = model.epsilon(int(M[i]))
        sel = cone_fit > w
        fit_m[i] = int(sel.sum())
        if fit_m[i] > 0:
            ab, bb = a[sel], b[sel]  # (np.sum, not BLAS dot: no thread start-up per call)
            mus[i] = -float(np.sum(ab * bb) / np.sum(bb * bb))
    return SCurve(omega_c_bar=bounds, samples=M, S=S, epsilon=eps, mu_k=mus, fit_samples=fit_m)


def with_config(**changes: Any) -> RdfConfig:
    """An :class:`RdfConfig` with some fields changed from the defaults."""
    return replace(RdfConfig(), **changes)
