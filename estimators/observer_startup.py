"""The observer's start-up stage: mu_s and mu_k from the first breakaway of a record that starts
at rest.

Why a second stage (docs/observer.md, "The start-up stage"): once the stick-slip runs, the
observer's cycle runs out of step with the data's and the long-run fit of the speed error says
little about mu_s: on Well B it is flat within a few percent (case 2: the motor torque's
standard deviation changes by 0.5% from mu_s 0.42 to 0.47), on the example well
(docs/well-file.md) it has several minima, and the limit of law (12) settles in one of them
(-26% there); the limit of law (13) follows the observer's cycle too (+3.6% there). The
start-up from rest is different: the string is stuck along its whole length and the way it
breaks free and slips depends on both frictions. A copy of the string at fixed mu_s and mu_k,
no adaptation, started from rest on the record's first ``window`` seconds, reproduces that
start-up only at the right pair.

The stage scans the pair coarsely over a bounded range, then finely, and takes the copy that
fits best (mean e^2 over the window, e = omega_td_hat - omega_td_meas):

1. coarse: mu_k rows at law (13)'s limit times 1 + 0.01 i (|0.01 i| <= 0.06: the law's
   largest measured error is 3.6%), and on each row mu_s from mu_k + 0.01 to 2.5 mu_k in steps
   of 0.01, the physical range the FMU's live stage scans too; law (12)'s mu_s is not used;
2. fine mu_s (0.001, two coarse steps either side of the coarse minimum), at its row's mu_k;
3. fine mu_k (0.1% relative, one row's spacing either side) at that mu_s;
4. fine mu_s again, +-0.04 around step 2's value at step 3's mu_k: the plateau rule and the
   fit factor below are taken on this scan. The fit's valley in the (mu_s, mu_k) plane is
   narrow and oblique (a slightly lower mu_k matches a slightly lower mu_s), hence a pass along
   each coordinate.

The rows, the cost cache (each pair run once) and the plateau rule are :mod:`estimators.scan`'s,
shared with the hybrid's replay. A minimum on the first or last mu_k row may lie outside the
scan: weight 0, with the reason.
That wide scan runs only from ``snr_wide`` (50 dB) up; below, the stage is the local scan of
mu_s alone, ``mu_s_law +- half_width`` at law (13)'s mu_k (at 30 dB the wide scan's many copies
let the noise fit a wrong pair in one of ten seeds; ``StartupConfig``).
The fit is informative only when the record is clean: measured on cases 1 and 2 (seeds 0-2,
the earlier scan of mu_s alone at law (13)'s mu_k), its minimum is within 2% of the true mu_s
at 25 and 30 dB, but 6% off in one of three case-2 seeds at 20 dB and unusable at 10 dB. So
its weight against the limits of laws (12) and (13) (one weight for both: they come from the
same copies) is the product of two factors:

- the record's own signal-to-noise ratio (the noise estimated from second differences at
  several lags, :func:`estimators.noise_level.noise_level`, so that band-limited noise is not
  taken for a clean record): 1 at ``snr_full`` dB and above, 0 at ``snr_off`` dB and below,
  linear between; below ``snr_off`` the scan is not run;
- the goodness of the best fit: a copy that reproduces the start-up leaves only the
  measurement noise, mean e^2 = sigma_omega^2 (e at a sample is computed before that sample's
  noise reaches the copy). The excess ``min(cost) - sigma_omega^2`` is compared with the scan's
  contrast ``median(cost) - min(cost)``: factor 1 up to ``excess_trusted`` times the contrast, 0
  from ``excess_rejected`` times it, linear between. (Measured, case 2 at 30 dB, seeds 0-9: the
  six seeds whose best copy left no excess had the stage within 0.6% of mu_s; of the four with
  an excess of 0.7-1.7 times the contrast, one had picked a plateau 10% low.)
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from harness.fmu import FmuError, StartValue

from .noise_level import noise_level, snr_db
from .scan import Cost, CostCache, Scan, ScannedRow, coarse_grid, fine_grid

#: Runs the observer FMU on the first samples of the inputs with the given start values and
#: returns its speed error e [rad/s] at every sample (the observer's ``run_inputs``).
ErrorRun = Callable[[np.ndarray, np.ndarray, Mapping[str, StartValue]], np.ndarray]


@dataclass
class StartupConfig:
    """How the start-up stage runs.

    Attributes
    ----------
    window : float
        Length of the fitted start-up [s] (the first breakaway of the reference cases ends
        before 7 s).
    coarse_step, ratio_max : float
        The coarse mu_s grid of each mu_k row: ``mu_k + coarse_step``, ... up to
        ``ratio_max * mu_k`` [-] (the FMU's live stage uses the same range and step).
    k_half_width, k_step, k_fine_step : float
        The mu_k rows of the coarse scan: law (13)'s limit times ``1 + k_step * i`` for
        ``|k_step * i| <= k_half_width`` [-, relative]; the fine mu_k scan is ``k_fine_step``
        apart over one row's spacing either side of the best row. ``k_half_width = 0`` keeps
        mu_k at law (13)'s limit (a scan of mu_s alone).
    half_width, step : float
        The fine mu_s grids: two coarse steps either side of the coarse minimum, then
        ``+- half_width`` around that fit at the refitted mu_k, in steps of ``step`` [-]. The
        fit is piecewise constant in mu_s (whether a node breaks free in a given solver step),
        with the matching plateau 0.003-0.006 wide on the reference cases; ``step`` must
        resolve it.
    snr_full, snr_off : float
        Signal-to-noise ratios [dB] at which the stage gets weight 1 and 0.
    snr_wide : float
        From this SNR [dB] up the scan is the wide one over both frictions (steps 1-4 of the
        module docstring); below it, the local scan of mu_s alone, ``mu_s_law +- half_width``
        at law (13)'s mu_k: at 30 dB the wide scan picked a wrong valley in one of ten case-2
        seeds (0.366 for 0.45, at weight 0.72) and a mu_k 3% high in one of ten case-1 seeds
        (docs/observer.md). It was measured right on the noise-free records (59.6-74.5 dB by
        this estimate); between 30 and 59 dB it was not measured, and 50 dB is a conservative
        choice inside that gap, not a measured limit.
    plateau : float
        Grid points whose cost is within ``plateau * (median - min)`` of the minimum and
        contiguous with it form the best plateau; its midpoint is the stage's mu_s.
    excess_trusted, excess_rejected : float
        The goodness-of-fit factor of the weight (module docstring): 1 while the best cost's
        excess over the noise variance is at most ``excess_trusted`` times the scan's contrast,
        0 from ``excess_rejected`` times it.
    """

    window: float = 10.0
    coarse_step: float = 0.01
    ratio_max: float = 2.5
    k_half_width: float = 0.06
    k_step: float = 0.01
    k_fine_step: float = 0.001
    half_width: float = 0.04
    step: float = 0.001
    snr_full: float = 25.0
    snr_off: float = 20.0
    snr_wide: float = 50.0
    plateau: float = 0.02
    excess_trusted: float = 0.1
    excess_rejected: float = 0.5

    def __post_init__(self) -> None:
        if not self.window > 0.0:
            raise ValueError(f"window = {self.window} s must be > 0")
        if not (self.half_width > 0.0 and self.step > 0.0 and self.step <= self.half_width):
            raise ValueError(f"need 0 < step = {self.step} <= half_width = {self.half_width}")
        if not (self.coarse_step > 0.0 and self.ratio_max > 1.0):
            raise ValueError(f"need coarse_step = {self.coarse_step} > 0 and ratio_max = "
                             f"{self.ratio_max} > 1")
        if not (self.k_half_width >= 0.0 and 0.0 < self.k_fine_step <= self.k_step < 1.0
                and self.k_half_width < 1.0):
            raise ValueError(f"need 0 <= k_half_width = {self.k_half_width} < 1 and 0 < "
                             f"k_fine_step = {self.k_fine_step} <= k_step = {self.k_step} < 1")
        if not self.snr_wide >= self.snr_full:
            raise ValueError(f"snr_wide = {self.snr_wide} dB must be >= snr_full = "
                             f"{self.snr_full} dB")
        if not self.snr_full > self.snr_off:
            raise ValueError(f"snr_full = {self.snr_full} dB must exceed snr_off = "
                             f"{self.snr_off} dB")
        if not 0.0 <= self.excess_trusted < self.excess_rejected:
            raise ValueError(f"need 0 <= excess_trusted = {self.excess_trusted} < "
                             f"excess_rejected = {self.excess_rejected}")


@dataclass
class StartupFit:
    """What the start-up stage found.

    Attributes
    ----------
    weight : float
        Weight of ``mu_s`` against the limit of law (12), in [0, 1]: ``snr_weight *
        fit_weight``.
    snr_weight, fit_weight : float
        The two factors (module docstring).
    excess_ratio : float
        ``(min(cost) - sigma_omega^2) / (median(cost) - min(cost))`` (nan when not run).
    snr_db : float
        The record's signal-to-noise ratio [dB] (the lower of tau_m and omega_td).
    from_rest : bool
        Whether the record starts with the string at rest (|omega_td(0)| below omega_c plus
        three noise deviations); otherwise the stage does not apply.
    mu_s : float or None
        The midpoint of the best-fitting plateau of the final fine scan [-]; None when the
        scan was not run.
    mu_k : float or None
        The mu_k of the final fine scan [-]: the midpoint of the best plateau of the fine
        mu_k scan (law (13)'s limit when ``k_half_width`` is 0); None when not run.
    grid, cost : ndarray
        The final fine scan: mu_s and the mean e^2 [rad^2/s^2] of each copy at ``mu_k``
        (empty when not run); the fit factor and the plateau are taken on it.
    mu_k_grid, mu_k_cost : ndarray
        The fine mu_k scan (at the first fine mu_s fit) and its costs.
    coarse_mu_s, coarse_mu_k, coarse_cost : ndarray
        Every copy of the coarse scan: its mu_s, mu_k and cost.
    reason : str
        Why the weight is what it is.
    runtime : float
        Wall time of the stage [s].
    """

    weight: float
    snr_db: float
    from_rest: bool
    mu_s: float | None = None
    grid: np.ndarray = field(default_factory=lambda: np.empty(0))
    cost: np.ndarray = field(default_factory=lambda: np.empty(0))
    reason: str = ""
    runtime: float = 0.0
    snr_weight: float = 0.0
    fit_weight: float = 0.0
    excess_ratio: float = math.nan
    mu_k: float | None = None
    mu_k_grid: np.ndarray = field(default_factory=lambda: np.empty(0))
    mu_k_cost: np.ndarray = field(default_factory=lambda: np.empty(0))
    coarse_mu_s: np.ndarray = field(default_factory=lambda: np.empty(0))
    coarse_mu_k: np.ndarray = field(default_factory=lambda: np.empty(0))
    coarse_cost: np.ndarray = field(default_factory=lambda: np.empty(0))


def weight_of(snr: float, cfg: StartupConfig) -> float:
    """The stage's SNR factor at signal-to-noise ratio ``snr`` [dB]."""
    return float(np.clip((snr - cfg.snr_off) / (cfg.snr_full - cfg.snr_off), 0.0, 1.0))


def fit_factor(cost: np.ndarray, noise_variance: float, cfg: StartupConfig) -> tuple[float, float]:
    """(goodness-of-fit factor, excess ratio) of a scan's costs [rad^2/s^2] against the speed
    noise variance [rad^2/s^2] (module docstring)."""
    j_min = float(np.min(cost))
    contrast = float(np.median(cost)) - j_min
    if not contrast > 0.0:
        return 0.0, math.inf
    ratio = max(j_min - noise_variance, 0.0) / contrast
    factor = (cfg.excess_rejected - ratio) / (cfg.excess_rejected - cfg.excess_trusted)
    return float(np.clip(factor, 0.0, 1.0)), ratio


def startup_fit(tau_m: np.ndarray, omega_td: np.ndarray, sample_rate: float,
                start: Mapping[str, StartValue], omega_c: float, mu_s_law: float,
                mu_k: float, run_error: ErrorRun,
                cfg: StartupConfig | None = None) -> StartupFit:
    """Fit mu_s and mu_k to the start-up of a record (module docstring).

    Parameters
    ----------
    tau_m, omega_td : ndarray
        The measured motor torque [N*m] and top-drive speed [rad/s] of the whole record.
    sample_rate : float
        [Hz].
    start : mapping
        The observer FMU's start values used for the adaptive run (string, survey, gains).
    omega_c : float
        Stick-band half width [rad/s] (known to this method).
    mu_s_law, mu_k : float
        The limits of laws (12) and (13). The wide scan is centred on ``mu_k`` and does not
        use ``mu_s_law`` (the long-run limit can sit in another minimum of the fit); the local
        scan (below ``snr_wide``) runs at ``mu_k`` around ``mu_s_law``.
    run_error : callable
        ``run_error(tau_m, omega_td, start_values) -> e`` runs the observer FMU.
    cfg : StartupConfig, optional

    Returns
    -------
    StartupFit
    """
    cfg = cfg or StartupConfig()
    t0 = _time.perf_counter()
    snr = min(snr_db(tau_m, sample_rate), snr_db(omega_td, sample_rate))
    sigma_w = noise_level(omega_td, sample_rate).sigma
    from_rest = abs(float(omega_td[0])) <= omega_c + 3.0 * sigma_w
    weight = weight_of(snr, cfg) if from_rest else 0.0
    n = int(round(cfg.window * sample_rate)) + 1
    skipped = _skipped(omega_td, n, from_rest, weight, snr, cfg)
    if skipped:
        return StartupFit(0.0, snr, from_rest, reason=skipped, runtime=_time.perf_counter() - t0)
    costs = CostCache(copy_cost(tau_m[:n], omega_td[:n], start, run_error))
    wide = snr >= cfg.snr_wide
    try:
        scanned = _wide_scan(costs, mu_k, cfg) if wide else _local_scan(costs, mu_s_law, mu_k, cfg)
    except (FmuError, ValueError) as exc:
        # the refinement must not cost the estimate: the laws' values stand
        return StartupFit(0.0, snr, True, reason=_failure(costs, exc, wide),
                          runtime=_time.perf_counter() - t0)
    if scanned.final.grid.size == 0:
        return StartupFit(0.0, snr, True, reason="no mu_s above mu_k on the grid",
                          runtime=_time.perf_counter() - t0)
    final = scanned.final
    mu_s = final.plateau(cfg.plateau)
    fit_weight, ratio = fit_factor(final.cost, sigma_w**2, cfg)
    reason = (f"SNR {snr:.1f} dB (factor {weight:.2f})"
              + ("" if wide else f", below {cfg.snr_wide:g} dB: mu_s alone around law (12)'s "
                 "limit") + f"; best copy's excess over the noise {ratio:.2f} x the scan's "
              f"contrast (factor {fit_weight:.2f})")
    if scanned.edges:
        # the minimum may lie outside the scan: its value is no estimate
        fit_weight = 0.0
        reason += "; " + " and ".join(scanned.edges) + ": not used (factor 0)"
    column = scanned.column
    return StartupFit(weight * fit_weight, snr, True, mu_s, final.grid, final.cost, reason,
                      _time.perf_counter() - t0, weight, fit_weight, ratio, mu_k=final.fixed,
                      **({} if column is None else {"mu_k_grid": column.grid,
                                                    "mu_k_cost": column.cost}),
                      **scanned.coarse_points())


def copy_cost(tau_m: np.ndarray, omega_td: np.ndarray, start: Mapping[str, StartValue],
              run_error: ErrorRun) -> Cost:
    """The cost of a fixed-friction copy (adaptation off) driven by ``tau_m`` [N*m] and
    ``omega_td`` [rad/s]: the mean e^2 [rad^2/s^2] after the first sample, as a function of
    (mu_s, mu_k)."""
    fixed = dict(start)
    fixed.update({"l_s": 0.0, "l_k": 0.0})

    def cost(mu_s: float, mu_k: float) -> float:
        fixed["mu_s_0"], fixed["mu_k_0"] = mu_s, mu_k
        return float(np.mean(np.square(run_error(tau_m, omega_td, fixed)[1:])))

    return cost


def _skipped(omega_td: np.ndarray, n: int, from_rest: bool, weight: float, snr: float,
             cfg: StartupConfig) -> str:
    """Why the scan is not run ("" when it is)."""
    if not from_rest:
        return f"the record does not start at rest (omega_td(0) = {float(omega_td[0]):.3g} rad/s)"
    if len(omega_td) < n:
        return f"the record is shorter than the start-up window of {cfg.window:g} s"
    if weight <= 0.0:
        return f"SNR {snr:.1f} dB <= {cfg.snr_off:g} dB: the start-up fit is not informative"
    return ""


def _failure(costs: CostCache, exc: Exception, wide: bool) -> str:
    """The reason of a scan that raised: the pair it was running."""
    if costs.trying is None:
        return f"the scan failed: {exc}"
    mu_s, mu_k = costs.trying
    return (f"the scan failed at mu_s = {mu_s:.4f}" + (f", mu_k = {mu_k:.4f}" if wide else "")
            + f": {exc}")


@dataclass(frozen=True, eq=False)
class _Scanned:
    """The rows a scan ran: the final fine row of mu_s (where the plateau and the fit factor
    are taken), and for the wide scan the fine mu_k column, the coarse rows and why its
    minimum may lie outside it (``edges``, empty when it does not)."""

    final: ScannedRow
    column: ScannedRow | None = None
    coarse: tuple[ScannedRow, ...] = ()
    edges: tuple[str, ...] = ()

    def coarse_points(self) -> dict[str, np.ndarray]:
        """Every coarse trial as StartupFit's ``coarse_mu_s``, ``coarse_mu_k``, ``coarse_cost``."""
        if not self.coarse:
            return {}
        return {"coarse_mu_s": np.concatenate([r.grid for r in self.coarse]),
                "coarse_mu_k": np.concatenate([np.full(r.grid.size, r.fixed)
                                               for r in self.coarse]),
                "coarse_cost": np.concatenate([r.cost for r in self.coarse])}


def _local_scan(costs: CostCache, mu_s_law: float, mu_k: float, cfg: StartupConfig) -> _Scanned:
    """mu_s alone around law (12)'s limit, at law (13)'s mu_k."""
    return _Scanned(costs.row(mu_k, fine_grid(mu_s_law, cfg.half_width, cfg.step, mu_k)))


def _wide_scan(costs: CostCache, mu_k: float, cfg: StartupConfig) -> _Scanned:
    """Steps 1-4 of the module docstring."""
    # 1. coarse: mu_k rows around law (13)'s limit, mu_s over its whole physical range
    # (mu_k, ratio_max*mu_k] on each: the law's mu_s is not used, it can sit in another
    # minimum of the long-run fit (docs/well-file.md).
    j = int(round(cfg.k_half_width / cfg.k_step)) if cfg.k_half_width > 0.0 else 0
    rows = mu_k * (1.0 + cfg.k_step * np.arange(-j, j + 1))
    scan = Scan(costs)
    centre, coarse_mu_k = scan.coarse_rows(
        rows, lambda k: coarse_grid(k, cfg.coarse_step, cfg.ratio_max))
    mu_k_fit = coarse_mu_k
    # 2. fine mu_s around the coarse minimum, 3. fine mu_k at that mu_s over the coarse
    # rows' spacing either side, 4. fine mu_s again at the refitted mu_k: the fit's valley in
    # (mu_s, mu_k) is narrow and oblique (a lower mu_k matches a lower mu_s), so one
    # coordinate pass each way lands in it.
    mu_s_fit = costs.row(mu_k_fit, fine_grid(centre, 2.0 * cfg.coarse_step, cfg.step, mu_k_fit,
                                             cfg.ratio_max * mu_k_fit)).plateau(cfg.plateau)
    column = None
    if j > 0:
        r = int(round(cfg.k_step / cfg.k_fine_step))
        g_k = mu_k_fit * (1.0 + cfg.k_fine_step * np.arange(-r, r + 1))
        column = costs.column(mu_s_fit, g_k[g_k < mu_s_fit])
        mu_k_fit = column.plateau(cfg.plateau)
    final = costs.row(mu_k_fit, fine_grid(mu_s_fit, cfg.half_width, cfg.step, mu_k_fit,
                                          cfg.ratio_max * mu_k_fit))
    edges = []
    if j > 0 and coarse_mu_k in (rows[0], rows[-1]):
        edges.append(f"mu_k {mu_k_fit:.4f} at the edge of the scanned {rows[0]:.4f}-"
                     f"{rows[-1]:.4f}")
    mu_s = final.plateau(cfg.plateau)
    if not mu_s < cfg.ratio_max * mu_k_fit - cfg.step:
        edges.append(f"mu_s {mu_s:.4f} at the top of its range {cfg.ratio_max:g} x mu_k")
    return _Scanned(final, column, tuple(scan.coarse.values()), tuple(edges))
