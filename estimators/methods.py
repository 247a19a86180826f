"""The one list of estimators: what each method is, takes and returns (the method descriptor).

Every part of the application that runs estimators (the command line's ``--method``, the
comparison with Tables II/III, the coverage study, rig data through ``estimate``) reads
:data:`METHODS`; none of them names a method. A method is a :class:`Method`: its name and
title, its module and config type, ``estimate(record, config)`` of the same shape for all,
the parameters it returns, the record it wants ("long": 600 s from rest, the observer's;
"short": 120 s from rest), the diagnostics a run document keeps, the files its config names
(shipped to workers on other machines), how its intervals are calibrated, and how estimates
from several pieces of one rig file are pooled.

Adding a method (docs/design.md, "Adding a method"): write ``estimate(record, config=None)
-> FrictionEstimate`` and a config dataclass in a module of its own, and append a
:class:`Method` to :data:`METHODS`; the CLI, the comparison and ``tests/test_contract.py``
pick it up from there.

The method modules are imported on first use (they pull in the FMU runner, CasADi or torch),
so reading this list is cheap.
"""

from __future__ import annotations

import dataclasses
import importlib
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .base import EstimateDocument, EstimationError, FrictionEstimate

#: Record lengths the estimators are made and calibrated for [s]: the observer's 600 s from
#: rest, and the 120 s from rest of the RDF, the ML networks and the baseline.
LONG_RECORD_S = 600.0
SHORT_RECORD_S = 120.0
RECORD_LENGTHS = {"long": LONG_RECORD_S, "short": SHORT_RECORD_S}


@dataclass(frozen=True)
class Asset:
    """A file a method's config names, which a worker on another machine needs.

    Attributes
    ----------
    field : str
        The config field that holds it (dotted for a nested config: ``"observer.fmu"``).
    files : tuple of Path
        The files that must sit side by side (a network's .npz, .json and intervals).
    name : str
        What the field holds relative to their folder (an FMU's file name, a network's stem).
    """

    field: str
    files: tuple[Path, ...]
    name: str


@dataclass(frozen=True)
class Calibrated:
    """How a method's intervals are calibrated (``benchmarks/coverage.py --calibrate``).

    Attributes
    ----------
    scale : str
        ``"module:function"``: ``scale(diagnostics, name) -> float``, the record's own scale
        of a parameter's error, read from a run document's kept diagnostics.
    scale_text : str
        That scale in words (written into the calibration file).
    path : str
        ``"module:function"``: ``path(config) -> Path``, where the method reads its calibration.
    field : str
        The config field that takes an :class:`~estimators.calibration.IntervalCalibration`.
    """

    scale: str
    scale_text: str
    path: str
    field: str = "calibration"


@dataclass(frozen=True)
class Method:
    """One estimator.

    Attributes
    ----------
    name : str
        ``--method`` value and the key of every table and document.
    title : str
        What tables call it.
    summary : str
        One line for ``--method``'s help.
    module : str
        The module with ``estimate(record, config=None)`` and the config type.
    config_type : str
        The config dataclass's name in ``module``.
    returns : tuple of str
        The parameters it estimates (each returned with an interval or None with a reason).
    record : str
        ``"long"`` or ``"short"`` (:data:`RECORD_LENGTHS`).
    keep : tuple of str
        The diagnostics a run document keeps (JSON-able; a ``history`` is decimated,
        :meth:`kept`).
    paper : bool
        One of the paper's three (Tables II/III have their numbers).
    table : tuple of str
        The parameters the comparison tabulates.
    rows : dict
        Rows of their own in the comparison's tables: row name -> the source of one of the
        method's candidates (the hybrid's mu_s candidates), with their titles in ``row_titles``.
    assets : tuple of (str, str)
        ``(config field, kind)`` of the files the config names: kind ``"fmu:NAME"`` (default
        ``dist/NAME.fmu``) or ``"network"`` (default the method's own).
    network : str or None
        The config field of a network a user may choose (``--ml-model``).
    calibrated : Calibrated or None
        Intervals calibrated by the coverage study (else made from the method's own
        information).
    pool : str or None
        ``"module:function"``: ``pool({piece: estimate}) -> (FrictionEstimate, {piece:
        weight})`` combines the estimates of several pieces of one rig file; None: the longest piece alone (a dynamic
        observer and a spectrum both need one unbroken record).
    field_config : dict
        Config fields for rig data (:meth:`setup`'s ``field=True``): what a rig's export
        needs that a simulated record does not (the RDF reads the motor torque when there is
        no torque sub).
    domain : str
        What the method was trained on, when it knows one well only (a record of another well
        is refused); empty for the model-based methods, which take any well's metadata.
    min_duration : str
        ``"module:function"``: ``min_duration(config, well, sample_rate) -> float``, the
        shortest record [s] the method accepts with this config on this well
        (:class:`harness.well.Well`) at this rate, read from the same requirements its
        refusals apply (:meth:`Method.minimum_duration`).
    about : str
        A paragraph for the comparison's report (``str.format`` fields of its config).
    docs : str
        Its page under docs/.
    """

    name: str
    title: str
    summary: str
    module: str
    config_type: str
    returns: tuple[str, ...]
    record: str
    keep: tuple[str, ...] = ()
    paper: bool = False
    table: tuple[str, ...] = ("mu_s", "mu_k")
    rows: Mapping[str, str] = field(default_factory=dict)
    row_titles: Mapping[str, str] = field(default_factory=dict)
    assets: tuple[tuple[str, str], ...] = ()
    network: str | None = None
    calibrated: Calibrated | None = None
    pool: str | None = None
    domain: str = ""
    field_config: Mapping[str, Any] = field(default_factory=dict)
    min_duration: str = ""
    about: str = ""
    docs: str = ""

    def __post_init__(self) -> None:
        if self.record not in RECORD_LENGTHS:
            raise ValueError(f"{self.name}: record must be one of {tuple(RECORD_LENGTHS)}")
        if not self.min_duration:
            raise ValueError(f"{self.name}: give min_duration, the function of its shortest "
                             "record")

    # ---- the method's code, imported on first use ----------------------------------------
    def _module(self) -> Any:
        return importlib.import_module(self.module)

    @property
    def estimate(self) -> Callable[..., FrictionEstimate]:
        """``estimate(record, config=None) -> FrictionEstimate``."""
        return self._module().estimate

    @property
    def config_class(self) -> type:
        return getattr(self._module(), self.config_type)

    def config(self, **fields: Any) -> Any:
        """A config of this method: its defaults with ``fields`` (dotted names reach nested
        configs: ``config(**{"observer.fmu": path})``)."""
        return with_fields(self.config_class(), fields)

    def run(self, record: Any, config: Any = None) -> FrictionEstimate:
        """:attr:`estimate` on ``record`` with ``config`` (None: the defaults)."""
        return self.estimate(record, config if config is not None else self.config())

    @property
    def record_length(self) -> float:
        """The record length it is made for [s]."""
        return RECORD_LENGTHS[self.record]

    def setup(self, network: Any = None, fmus: Mapping[str, Any] | None = None,
              rig_data: bool = False, **fields: Any) -> Any:
        """A config of this method for a job: ``network`` into its :attr:`network` field (when it
        has one), an FMU of ``fmus`` (FMU name -> path) into each field that names that FMU,
        :attr:`field_config` for ``rig_data``, and ``fields`` (dotted names)."""
        given = {**(self.field_config if rig_data else {}), **fields}
        if network is not None and self.network is not None:
            given[self.network] = network
        for name, kind in self.assets:
            if kind.startswith("fmu:") and kind[4:] in (fmus or {}):
                given[name] = (fmus or {})[kind[4:]]
        return self.config(**given)

    def kept(self, diagnostics: Mapping[str, Any], history_step: float = 1.0) -> dict[str, Any]:
        """The diagnostics a run document keeps (:attr:`keep`; a ``history`` decimated to one
        sample per ``history_step`` seconds; a torque oscillation as its ratio)."""
        out = {k: diagnostics[k] for k in self.keep if k in diagnostics}
        if "history" in out:
            out["history"] = _decimate(out["history"], history_step)
        if "torque_oscillation" in diagnostics:
            out["torque_oscillation_ratio"] = diagnostics["torque_oscillation"].ratio
        return out

    def document(self, record: Any, config: Any = None,
                 history_step: float = 1.0) -> EstimateDocument:
        """:meth:`run` as a run document: the estimate with its kept diagnostics, or the refusal
        (an :class:`EstimationError`, or an FMU error) with the reason."""
        from harness.fmu import FmuError

        t0 = time.perf_counter()
        try:
            est = self.run(record, config)
        except (EstimationError, FmuError) as exc:
            return EstimateDocument.refused(exc, time.perf_counter() - t0)
        return EstimateDocument.of(est, time.perf_counter() - t0,
                                   self.kept(est.diagnostics, history_step))

    # ---- files, calibration, pooling -------------------------------------------------------
    def asset_list(self, config: Any) -> list[Asset]:
        """The files ``config`` names (its defaults where it names none)."""
        out = []
        for name, kind in self.assets:
            value = get_field(config, name)
            out.append(_asset(name, kind, value, self))
        return out

    def with_assets(self, config: Any, paths: Mapping[str, Any]) -> Any:
        """``config`` with the fields of :meth:`asset_list` set to ``paths`` (local copies)."""
        return with_fields(config, paths)

    def calibration_scale(self, diagnostics: Mapping[str, Any], name: str) -> float:
        assert self.calibrated is not None, f"{self.name} has no calibrated intervals"
        return float(_function(self.calibrated.scale)(diagnostics, name))

    def calibration_path(self, config: Any) -> Path:
        assert self.calibrated is not None, f"{self.name} has no calibrated intervals"
        return Path(_function(self.calibrated.path)(config))

    def minimum_duration(self, well: Any, sample_rate: float, config: Any = None) -> float:
        """The shortest record [s] this method accepts on ``well`` at ``sample_rate`` [Hz]
        with ``config`` (None: the defaults)."""
        cfg = config if config is not None else self.config()
        return float(_function(self.min_duration)(cfg, well, sample_rate))

    def pooled(self, estimates: Mapping[int, FrictionEstimate]
               ) -> tuple[FrictionEstimate, dict[int, int]]:
        """``pool(estimates)`` of the pieces (index -> estimate): the combined estimate and
        each piece's weight."""
        assert self.pool is not None, f"{self.name} does not pool pieces"
        return _function(self.pool)(estimates)


def calibrated_in(module: str, scale_text: str) -> Calibrated:
    """Intervals calibrated as ``module``'s ``calibration_scale`` and ``calibration_path``
    say."""
    return Calibrated(f"{module}:calibration_scale", scale_text, f"{module}:calibration_path")


def _decimate(history: Mapping[str, Any], step: float) -> dict[str, list[float]]:
    """The estimate histories (``time``, ``mu_s_hat``, ``mu_k_hat``) at one sample per ``step``
    seconds."""
    t = np.asarray(history["time"])
    k = max(1, int(round(step / (t[1] - t[0])))) if t.size > 1 else 1
    return {name: np.asarray(history[name])[::k].tolist()
            for name in ("time", "mu_s_hat", "mu_k_hat")}


def _function(spec: str) -> Callable[..., Any]:
    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(module), name)


def _asset(field_name: str, kind: str, value: Any, method: Method) -> Asset:
    if kind.startswith("fmu:"):
        from harness.fmu import default_fmu

        path = Path(value) if value is not None else default_fmu(kind[4:])
        return Asset(field_name, (path,), path.name)
    if kind == "network":
        files = _function(f"{method.module}:network_files")(value)
        return Asset(field_name, tuple(files), files[0].stem)
    raise ValueError(f"{method.name}: unknown asset kind {kind!r}")


def get_field(config: Any, name: str) -> Any:
    """A (dotted) field of a config dataclass."""
    for part in name.split("."):
        config = getattr(config, part)
    return config


def with_fields(config: Any, fields: Mapping[str, Any]) -> Any:
    """A copy of a config dataclass with (dotted) fields replaced."""
    for name, value in fields.items():
        head, _, rest = name.partition(".")
        inner = with_fields(getattr(config, head), {rest: value}) if rest else value
        config = dataclasses.replace(config, **{head: inner})
    return config


#: The hybrid's mu_s candidates, reported as rows of their own: row name -> source.
HYBRID_ROWS = {"ml_given_mu_k": "ml | mu_k", "observer_given_mu_k": "observer | mu_k",
               "replay_given_mu_k": "replay | mu_k"}

#: Every method, in the tables' order (the paper's three first).
METHODS: tuple[Method, ...] = (
    Method(
        "observer", "adaptive observer",
        "Algorithm 1, the adaptive observer: mu_s and mu_k (needs long records, 600 s by default)",
        "estimators.observer", "ObserverConfig", ("mu_s", "mu_k"), "long",
        keep=("mu_s_0", "mu_k_0", "mu_s_std_in_window", "mu_k_std_in_window",
              "kinematic_share", "window_start", "interval_scale", "mu_s_unidentified",
              "history"),
        paper=True, assets=(("fmu", "fmu:FrictionObserver"),),
        min_duration="estimators.observer:min_duration",
        calibrated=calibrated_in("estimators.observer",
                                 "sqrt(s^2 + 0.01^2), s the standard deviation of the adapted "
                                 "history over the averaging window"),
        docs="docs/observer.md"),
    Method(
        "rdf", "recursive dynamics",
        "Algorithm 2, the recursive dynamics framework: mu_k and omega_c",
        "estimators.rdf", "RdfConfig", ("mu_k", "omega_c"), "short",
        keep=("samples_used", "residual_rms", "omega_c_hat", "omega_c_identified", "cutoffs",
              "omega_c_interval", "mu_k_sd", "torque"),
        paper=True, table=("mu_s", "mu_k", "omega_c"), pool="estimators.rdf.pool:pool",
        field_config={"torque": "auto"},
        min_duration="estimators.rdf.estimator:min_duration",
        docs="docs/rdf.md"),
    Method(
        "ml", "machine learning",
        "Algorithm 3, a network on the motor torque's spectrum: mu_s and mu_k (the network of "
        "--ml-model)",
        "estimators.ml.estimator", "MlConfig", ("mu_s", "mu_k"), "short",
        keep=("features", "outside_training_range", "mu_s_unidentified"),
        paper=True, assets=(("model", "network"),), network="model",
        min_duration="estimators.ml.estimator:min_duration",
        domain="the prior of wells its every-well network was trained on (harness/well_prior.py), "
               "or on Well B its Well B network's well and depths (a network named with "
               "--ml-model: the well it was trained on)",
        calibrated=calibrated_in("estimators.ml.estimator", "1 (a constant width)"),
        docs="docs/ml.md"),
    Method(
        "hybrid", "hybrid (RDF mu_k fixed)",
        "the paper's combined methodology: the RDF's mu_k fixed into a replay of the start-up, "
        "the observer and a network for mu_s",
        "estimators.hybrid", "HybridConfig", ("mu_s", "mu_k", "omega_c"), "long",
        keep=("sources", "candidates", "weights", "rdf", "replay"),
        rows=HYBRID_ROWS,
        row_titles={"ml_given_mu_k": "ML network, mu_k given (hybrid's)",
                    "observer_given_mu_k": "observer, mu_k given (hybrid's)",
                    "replay_given_mu_k": "start-up replay, mu_k given (hybrid's)"},
        assets=(("observer.fmu", "fmu:FrictionObserver"),),
        min_duration="estimators.hybrid.estimator:min_duration",
        about=("The **hybrid** (paper VI-D, docs/hybrid.md) gets the long record: mu_k is the "
               "RDF's on its first {short_duration:g} s, fixed into three mu_s sources whose "
               "rows are shown too: a replay of the first 20 s by the plant model under the "
               "record's own controller and set-point, from rest (least squares on mu_s), the "
               "observer with law (13) off at that mu_k (its start-up stage scanning mu_s "
               "alone) and a network trained for mu_s with mu_k given (on the same first "
               "seconds). mu_s is the replay's where it reproduces the record (decisive), else "
               "the others' combination by intervals."),
        docs="docs/hybrid.md"),
    Method(
        "startup", "start-up replay (field data)",
        "a start-up from rest replayed through DrillString.fmu: mu_s and mu_k fitted together "
        "from top-drive speed and torque alone, at 1-10 Hz, on 60-180 s windows",
        "estimators.startup.estimator", "StartupConfig", ("mu_s", "mu_k"), "short",
        keep=("drive", "drives", "head_cost", "misfit", "t_on", "interval_scale",
              "torque_and_drag_guess", "mu_s_unidentified", "mu_k_unidentified"),
        assets=(("fmu", "fmu:DrillString"),),
        min_duration="estimators.startup.estimator:min_duration",
        calibrated=calibrated_in("estimators.startup.estimator",
                                 "1% of mu_k; for mu_s the likelihood set's half-width with 3% "
                                 "of mu_s in quadrature (calibrated apart below 4 Hz)"),
        about=("The **start-up replay** (docs/drilling-log.md) gets the short record: the "
               "start from rest replayed through the plant at trial frictions under the "
               "record's own controller (or its measured speed), mu_s and mu_k fitted together "
               "to the breakaway and the mean torque after it."),
        docs="docs/drilling-log.md"),
    Method(
        "baseline", "industry baseline (one factor)",
        "the industry practice: one friction factor from the mean rotating torque",
        "estimators.baseline", "BaselineConfig", ("mu_k",), "short",
        keep=("window", "tau_mean", "normal_force_model", "samples"),
        min_duration="estimators.baseline.estimator:min_duration",
        about=("The **industry baseline** (docs/baseline.md) gets the short record: one "
               "friction factor from the mean surface torque after the start-up with the "
               "soft-string normal force of the well, returned as mu_k (no mu_s). The plant's "
               "normal force is the gravity model, so the baseline's bias here is mostly that "
               "model's difference."),
        docs="docs/baseline.md"),
)

#: name -> :class:`Method`.
BY_NAME: dict[str, Method] = {m.name: m for m in METHODS}
#: The method names, in order.
NAMES: tuple[str, ...] = tuple(BY_NAME)
#: The paper's three, in the tables' order.
PAPER_METHODS: tuple[str, ...] = tuple(m.name for m in METHODS if m.paper)


def method(name: str) -> Method:
    """The :class:`Method` called ``name``."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r}: {', '.join(NAMES)}") from None


def table_rows(names: Sequence[str] = NAMES) -> tuple[str, ...]:
    """The rows of the comparison's tables for these methods, in order: each method after its
    own candidate rows."""
    return tuple(r for m in METHODS if m.name in names for r in (*m.rows, m.name))


def row_titles() -> dict[str, str]:
    """Row name -> title, for every method and candidate row."""
    out: dict[str, str] = {}
    for m in METHODS:
        out.update(m.row_titles)
        out[m.name] = m.title
    return out


def row_source(row: str) -> tuple[str, str] | None:
    """(method, candidate source) of a candidate row, None for a method's own row."""
    for m in METHODS:
        if row in m.rows:
            return m.name, m.rows[row]
    return None


def method_help() -> str:
    """``--method``'s help: every method with its summary."""
    return "; ".join(f"{m.name}: {m.summary}" for m in METHODS)


__all__ = ["Asset", "BY_NAME", "Calibrated", "HYBRID_ROWS", "LONG_RECORD_S", "METHODS", "Method",
           "NAMES", "PAPER_METHODS", "RECORD_LENGTHS", "SHORT_RECORD_S", "get_field",
           "method", "method_help", "row_source", "row_titles", "table_rows",
           "with_fields"]
