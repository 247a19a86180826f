"""Command line: ``python -m harness COMMAND --help``.

One error path (:mod:`workflows.cli_args`): every argument is parsed and checked before any
work (types and ranges; start values against the FMU's XML); a user mistake prints one line
``error: ...`` and exits with status 2; ``--debug`` shows the traceback. Exit status 0 means
done, 3 a campaign or comparison left runs failed or pending, 1 an unexpected error.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import shlex
import sys
import traceback
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

from estimators import ESTIMATORS
from harness.analysis import stick_slip_cycles
from harness.campaign_folder import FolderLocked, SpecMismatch
from harness.fmu import FmuError, FmuRunner, default_fmu, enumeration_items
from harness.plots import plot_time_series
from harness.record import Record, RecordFileError, load_record
from harness.rig_data import MAX_BRIDGE, RigDataError, rename_parameters
from harness.start_values import check_start_values
from harness.units import RPM
from harness.well_file import WellFileError

from . import cases
from .cli_args import (CliError, OneLineParser, add_cluster_options, add_resume_options,
                       check_cluster_options, existing_file, finite_float, int_at_least,
                       nonnegative_int, parse_assignments, positive_float, positive_int,
                       refuse_unless, whole_steps)

if TYPE_CHECKING:
    from estimators.base import FrictionEstimate

SIM_OUTPUTS = ["omega_td", "omega_bit", "tau_m", "tau_surface", "stuck_fraction", "min_omega"]


# ---- shared checks ----------------------------------------------------------------------------
def _model_description(fmu: Path) -> Any:
    from fmpy import read_model_description

    try:
        return read_model_description(str(fmu))
    except Exception as exc:  # not a zip, no XML, a broken XML: all mean "not an FMU"
        raise CliError(f"{fmu}: not a readable FMU ({type(exc).__name__}: {exc})") from None


def _fmu_arg(path: Path | None, name: str = "DrillString") -> Path:
    if path is not None:
        return path
    try:
        return default_fmu(name)
    except FileNotFoundError as exc:
        raise CliError(str(exc)) from None


def start_values_of(items: Sequence[str], fmu: Path) -> dict[str, Any]:
    """``--set`` items checked against the FMU's XML (type, causality, limits)."""
    md = _model_description(fmu)
    enums = enumeration_items(fmu, md)
    out = {}
    for name, text in parse_assignments(items).items():
        try:
            out.update(check_start_values(md, {name: text}, enums))
        except ValueError as exc:
            raise CliError(f"--set {name}={text}: {exc}") from None
    return out


def _load_record(path: Path) -> Record:
    try:
        return load_record(path)
    except RecordFileError as exc:
        raise CliError(str(exc)) from None


def _torque_numbers(items: Sequence[str], option: str) -> dict[str, float]:
    """``CHANNEL=NUMBER`` items of ``--torque-offset``/``--torque-scale``, each a finite number."""
    out = {}
    for name, text in parse_assignments(items, option).items():
        try:
            value = float(text)
        except ValueError:
            raise CliError(f"{option} {name}={text}: not a number") from None
        refuse_unless(math.isfinite(value), f"{option} {name}={text}: not a finite number")
        out[name] = value
    return out


def _ml_model_arg(path: Path | None, methods: Sequence[str], default: Path) -> Path | None:
    """The ML network a command uses: refused when given without the ML method or when it
    does not exist."""
    if path is None:
        return default if "ml" in methods else None
    refuse_unless("ml" in methods, f"--ml-model {path} is for --method ml, which is not run")
    from estimators.ml.estimator import SHIPPED_NAME

    if path.is_dir():  # a folder from ml-study --well ... --ship holds DIR/model.{json,npz}
        path = path / SHIPPED_NAME
    stem = path.with_suffix("") if path.suffix in (".npz", ".json") else path
    refuse_unless(stem.with_suffix(".json").is_file() and stem.with_suffix(".npz").is_file(),
                  f"--ml-model {path}: no trained network there (expected {stem}.json and "
                  f"{stem}.npz, e.g. estimators/ml/models/reference_well)")
    return stem


def _network_label(stem: Path) -> str:
    from estimators.ml.estimator import get_model

    info = get_model(stem).info
    ds = info.get("dataset", {}).get("spec", {})
    trained = f", trained on {ds['name']}" if ds.get("name") else ""
    return f"{stem}{trained}"


# ---- commands ---------------------------------------------------------------------------------
def _well_start_values(path: Path, start: dict[str, Any]) -> dict[str, Any]:
    """A well file's start values (mu_s, mu_k and the set-point when it gives them) under
    ``--set``'s; refused when the PI controller it simulates is not given (every control mode
    but torqueInput runs it: softTorque, zTorque and switching feed torque into its reference)."""
    from harness.well_file import read_well_file

    merged = {**read_well_file(path).simulation_start_values(), **start}
    if merged.get("controlMode", "pi") not in ("torqueInput", 1):
        missing = [k for k in ("kp", "ki", "setpointTimeConstant") if k not in merged]
        refuse_unless(not missing, f"--well {path}: the simulation runs the top drive's PI speed "
                                   f"controller; the well file gives no {', '.join(missing)} "
                                   f"(add them to [top_drive] or give --set {missing[0] if missing else ''}=...)")
    return merged


def cmd_simulate(args: argparse.Namespace) -> int:
    fmu = _fmu_arg(args.fmu)
    start = start_values_of(args.set, fmu)
    given = ", ".join(f"{k}={v}" for k, v in start.items())
    if args.well:
        start = _well_start_values(args.well, start)
    whole_steps(args.stop_time, args.step)
    if args.snr is not None:
        refuse_unless(args.record is not None,
                      f"--snr {args.snr:g} needs --record FILE: the noise goes into the record "
                      "(the CSV and the PNG are noise-free)")
    refuse_unless(args.seed is None or args.snr is not None,
                  f"--seed {args.seed} needs --snr DB: the seed is the noise's")
    runner = FmuRunner(fmu)
    try:
        res = runner.run(start, stop_time=args.stop_time, step=args.step, outputs=SIM_OUTPUTS)
    finally:
        runner.close()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.record:
        from harness.simulation import simulate_with_truth

        seed = 0 if args.seed is None else args.seed
        rec, truth = simulate_with_truth(start, stop_time=args.stop_time,
                                         sample_rate=1.0 / args.step, fmu=fmu,
                                         snr_db=args.snr, seed=seed)
        noise = f", {args.snr:g} dB noise, seed {seed}" if args.snr is not None else ""
        print(f"wrote {rec.save(args.record, truth)} (Record + ground truth{noise})")
    csv_path = out / "simulation.csv"
    with csv_path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + SIM_OUTPUTS)
        for k in range(res.time.size):
            w.writerow([f"{res.time[k]:.6g}"] + [f"{res[n][k]:.9g}" for n in SIM_OUTPUTS])
    title = (f"{args.well.name}" + (f": {given}" if given else "")) if args.well else \
        (given or "reference case (defaults)")
    png = plot_time_series(res.time, res["omega_td"], res["omega_bit"], res["tau_m"],
                           out / "simulation.png", title=title, tau_surface=res["tau_surface"])
    t_min = min(20.0, args.stop_time / 4)
    cyc = stick_slip_cycles(res.time, res["omega_bit"], res["tau_m"], t_min=t_min)
    print(f"wrote {csv_path} and {png}")
    print(f"grid: {res.calculated['nNodes']} nodes, solver step "
          f"{res.calculated['solverStep']:.6g} s")
    sel = res.time >= t_min
    print(f"bit speed {res['omega_bit'][sel].min() / RPM:.1f} .. "
          f"{res['omega_bit'][sel].max() / RPM:.1f} rpm, motor torque "
          f"{res['tau_m'][sel].min() / 1e3:.2f} .. {res['tau_m'][sel].max() / 1e3:.2f} kN.m")
    if cyc.n_cycles:
        print(f"stick-slip: {cyc.n_cycles} cycles, mean period {cyc.mean_period:.2f} s, "
              f"mean peak-to-peak motor torque {cyc.mean_peak_to_peak / 1e3:.2f} kN.m")
    else:
        print("no stick-slip cycle found (steady rotation or stuck)")
    return 0


EXAMPLE_SPEC = {
    "name": "ds1-small",
    "description": "DS1-like sample: mu_s, f_rat = mu_k/mu_s and bit depth drawn at random; 10 dB noise",
    "fixed": {"omega_c": cases.OMEGA_C},
    "random": {
        "n": 20,
        "seed": 1,
        "ranges": {"mu_s": [0.2, 0.83], "f_rat": [0.2, 0.65], "bitDepth": [2500.0, 2770.0]},
    },
    "seeds": [0],
    "noise": {"snr_db": cases.SNR_DB},
    "stop_time": cases.SHORT_DURATION,
    "sample_rate": cases.SAMPLE_RATE,
}

CAMPAIGN_EPILOG = """\
spec file (JSON, or TOML with the same keys); SI units throughout:
  name         campaign name (required)
  fmu          FMU file (default dist/DrillString.fmu; relative to the spec file)
  well         a well file (docs/well-file.md): its start values under fixed (relative to the spec)
  fixed        start values common to all runs, e.g. {"bitDepth": 2500.0}
  grid         {name: [values, ...]}: full factorial of the lists
  random       {"n": N, "seed": S, "ranges": {name: [low, high]}, "method": "uniform"|"lhs"}
               (grid and random combine as a product)
  f_rat        in grid or ranges: mu_k = f_rat * mu_s for each run, within (0, 1]
  noise        {"snr_db": 10} or {"snr_db": {"tau_m": 10, "omega_td": 10, "tau_surface": 20}};
               omit for noise-free records
  seeds        noise seeds, a list or a count (75 means 0..74); each point runs once per seed
  stop_time    record length [s] (120);  sample_rate  [Hz] (100);  tau_surface  true/false
Every name and value is checked against the FMU's limits before anything runs.

output folder:
  DIR/spec.json        the spec, DIR/runs/<id>.npz one per finished run (Record + ground truth),
  DIR/failed/<id>.json one per failed run (with the FMU's error message), DIR/summary.json,
  DIR/.lock            while the campaign runs (a second campaign into DIR is refused).
  Running the same command again resumes: runs already in DIR are skipped; runs lost with
  the cluster (scheduler gone) stay pending and run then.

exit status: 0 all runs done, 3 some runs failed or are still pending, 2 usage error,
1 unexpected error.

example:
  python -m harness campaign --example > ds1-small.json
  python -m harness campaign ds1-small.json --out out/ds1-small --workers 2
"""


def _say_cluster_loss(summary: Any) -> None:
    if summary.lost_runs:
        print(f"the compute cluster was lost ({summary.cluster_lost}): {summary.lost_runs} runs "
              "stay pending, nothing was recorded as failed; run the same command again to "
              "resume")


def cmd_campaign(args: argparse.Namespace) -> int:
    from harness.campaign import CampaignSpec, run_campaign

    if args.example:
        refuse_unless(args.spec is None and args.out is None,
                      "--example prints a template spec and takes no spec file or --out")
        print(json.dumps(EXAMPLE_SPEC, indent=2))
        return 0
    refuse_unless(args.spec is not None and args.out is not None,
                  "give a spec file and --out DIR (or --example for a template)")
    check_cluster_options(args)
    try:
        spec = CampaignSpec.load(args.spec)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CliError(f"{args.spec}: {exc}") from None
    try:
        summary = run_campaign(
            spec, args.out, workers=args.workers, scheduler=args.scheduler,
            serial=args.workers == 0, progress=not args.no_progress, max_runs=args.limit,
            retry_failed=args.retry_failed, force=args.force, batch_size=args.batch_size,
        )
    except (FileNotFoundError, ValueError) as exc:
        raise CliError(f"{args.spec}: {exc}") from None
    where = f"{summary.workers} workers" if summary.workers else "serial"
    print(f"campaign {summary.name}: {summary.n_runs} runs: {summary.n_done} done, "
          f"{summary.n_failed} failed, {summary.n_pending} pending")
    print(f"this session: {summary.session_ok} ok, {summary.session_failed} failed, "
          f"{summary.skipped} already there; {summary.elapsed:.1f} s "
          f"({summary.runs_per_minute:.0f} runs/min, {where})")
    _say_cluster_loss(summary)
    for f in summary.failures[:20]:
        print(f"  failed {f['id']}: {f['error']}")
    if len(summary.failures) > 20:
        print(f"  ... and {len(summary.failures) - 20} more (see {args.out}/summary.json)")
    print(f"results in {args.out}/runs, summary in {args.out}/summary.json")
    return 0 if summary.n_failed == 0 and summary.n_pending == 0 else 3


def cmd_ml_study(args: argparse.Namespace) -> int:
    from estimators.ml.network import TrainConfig

    from .ml_study import StudyConfig, run_study

    cfg = StudyConfig(
        out=Path(args.out), workers=args.workers, scale=args.scale, k=args.folds,
        config=TrainConfig(lr=args.lr, steps=args.steps, seed=args.seed),
        retrain=args.retrain, ship=args.ship, n_case_runs=args.case_runs,
        progress=not args.no_progress,
    )
    if args.well:
        from harness.well_file import read_well_file

        from .ml_well import run_well_study

        run_well_study(cfg, read_well_file(args.well))
        return 0
    run_study(cfg)
    return 0


def cmd_rdf(args: argparse.Namespace) -> int:
    from estimators.rdf import RdfConfig, estimate
    from estimators.rdf.plot import plot_s_curve

    rec = _load_record(args.record)
    est = estimate(rec, RdfConfig(torque=args.torque, fit_damping=args.fit_damping))
    d = est.diagnostics
    print("\n".join(_estimate_text(est)))
    print(f"  samples {d['samples_used']}, residual {d['residual_rms']:.0f} N.m")
    if args.plot:
        plot_s_curve(est, args.plot)
        print(f"wrote {args.plot}")
    return 0


def _estimate_text(est: FrictionEstimate) -> list[str]:
    """Each parameter with its 90% interval ("n/a": the method does not estimate it), then
    one line per parameter not identified with the reason."""
    def one(name: str, unit: float = 1.0, fmt: str = ".4f", suffix: str = "") -> str:
        value = getattr(est, name)
        if value is None:
            return f"{name} {'not identified' if name in est.reasons else 'n/a'}"
        lo, hi = est.intervals[name]
        return (f"{name} {value / unit:{fmt}}{suffix} "
                f"[{lo / unit:{fmt}}, {hi / unit:{fmt}}]")
    lines = [f"{est.method}: {one('mu_s')}  {one('mu_k')}  "
             f"{one('omega_c', RPM, '.2f', ' rpm')}  ({est.runtime:.2f} s; "
             f"[...]: {est.level:.0%} intervals)"]
    lines += [f"  {name} not identified: {why}" for name, why in est.reasons.items()]
    zero = est.diagnostics.get("torque_zero")
    if zero is not None:
        lines.append(f"  {zero.describe()} (not applied; --torque-offset applies an offset)")
    return lines


def _corrected(rec: Record, args: argparse.Namespace) -> Record:
    """The record with the known torque offsets and scales of ``--torque-offset`` and
    ``--torque-scale`` applied (as is without them)."""
    from estimators.sensor import TorqueCorrection, correct_torque

    offset = _torque_numbers(args.torque_offset, "--torque-offset")
    scale = _torque_numbers(args.torque_scale, "--torque-scale")
    if not (offset or scale):
        return rec
    try:
        return correct_torque(rec, TorqueCorrection(offset, scale))
    except ValueError as exc:
        raise CliError(" ".join(str(exc).split())) from None


def cmd_estimate(args: argparse.Namespace) -> int:
    from estimators import get_estimator
    from estimators.ml.estimator import DEFAULT_MODEL

    model = _ml_model_arg(args.ml_model, [args.method], DEFAULT_MODEL)
    if args.well or args.record.suffix.lower() != ".npz":
        return cmd_estimate_data(args, model)
    for flag, value in (("--column", args.column), ("--unit", args.unit),
                        ("--sample-rate", args.sample_rate), ("--max-bridge", args.max_bridge)):
        refuse_unless(not value, f"{flag} is for rig data (CSV, LAS, Parquet) with --well; "
                                 f"{args.record} is a harness record")
    rec = _corrected(_load_record(args.record), args)
    estimate = get_estimator(args.method)
    est = estimate(rec, model) if args.method == "ml" else estimate(rec)
    row: dict[str, Any] = est.as_dict()
    if model is not None:
        row["ml_model"] = str(model)
    fit = _fit_plot(rec, est, None, args.plot, args.record.name) if args.plot else None
    if fit is not None:
        row["fit"] = fit.as_dict()
    if args.json:
        print(json.dumps(row))
        return 0
    if model is not None:
        print(f"network: {_network_label(model)}")
    print("\n".join(_estimate_text(est)))
    if rec.true_friction:
        tf = rec.true_friction
        fmt = lambda x: "n/a" if x is None else f"{x:.4f}"  # noqa: E731
        print(f"true:  mu_s {fmt(tf.get('mu_s'))}  mu_k {fmt(tf.get('mu_k'))}")
    if fit is not None:
        _say_fit(fit, args.plot)
    return 0


def _pairs(items: Sequence[str], flag: str) -> dict[str, str]:
    """``["omega_td=TD_RPM"]`` -> ``{"omega_td": "TD_RPM"}``."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        example = "rpm" if flag == "--unit" else "TD_RPM"
        refuse_unless(bool(sep and key.strip() and value.strip()),
                      f"{flag} {item!r}: expected CHANNEL=VALUE, e.g. {flag} omega_td={example}")
        refuse_unless(key.strip() not in out, f"{flag} {key.strip()} is given twice")
        out[key.strip()] = value.strip()
    return out


#: The rig reader's parameters (harness.rig_data.read_rig_segments) as this command's flags.
_RIG_FLAGS = {"columns": "--column", "units": "--unit", "sample_rate": "--sample-rate",
              "max_bridge": "--max-bridge"}


def _rig_flag(name: str, key: str | None, value: str | None) -> str:
    """A reader's parameter as its flag: ``units["tau_m"] = "x"`` -> ``--unit tau_m=x``."""
    flag = _RIG_FLAGS.get(name, name)  # a parameter without a flag keeps its name
    if key is not None:
        return f"{flag} {key}={'...' if value is None else value}"
    return flag if value is None else f"{flag} {value}"


def _fit_plot(rec: Record, est: Any, wf: Any, png: str, title: str) -> Any:
    """Replay the record's well with the estimate (the well file's assumed mu_s when the
    method estimates none) and write the figure; the :class:`FitReport`."""
    from .fit_replay import plot_fit, replay

    mu_s, source = est.mu_s, "estimated"
    if mu_s is None and wf is not None and wf.mu_s is not None:
        mu_s, source = wf.mu_s, "assumed in the well file"
    refuse_unless(mu_s is not None,
                  f"--plot: the {est.method} estimates no mu_s and the replay needs one: give "
                  "friction.mu_s (an assumed value) in the well file, or use --method observer")
    try:
        fit = replay(rec, {"mu_s": mu_s, "mu_k": est.mu_k})
    except ValueError as exc:
        raise CliError(f"--plot: {exc}") from None
    fit.settings["mu_s_source"] = source
    plot_fit(fit, png, title=title)
    return fit


def _say_fit(fit: Any, png: str) -> None:
    print(f"fit (replay with mu_s {fit.friction['mu_s']:.4f} {fit.settings['mu_s_source']}, "
          f"mu_k {fit.friction['mu_k']:.4f}): {fit.sentence}; wrote {png}")


def cmd_estimate_data(args: argparse.Namespace, model: Path | None) -> int:
    """``estimate DATA --well WELL.toml``: rig data (CSV, LAS, Parquet) through one estimator,
    on the pieces of the data it can use (:mod:`workflows.field`)."""
    from estimators import EstimationError

    from harness.rig_data import read_rig_segments
    from harness.well_file import read_well_file

    from .field import estimate_rig_data

    refuse_unless(args.well is not None, f"{args.record} is rig data: give its well with "
                                         "--well WELL.toml (docs/well-file.md)")
    wf = read_well_file(args.well)
    try:
        rig = read_rig_segments(args.record, wf, _pairs(args.column, "--column"),
                                _pairs(args.unit, "--unit"), sample_rate=args.sample_rate,
                                max_bridge=MAX_BRIDGE if args.max_bridge is None
                                else args.max_bridge)
    except RigDataError as exc:  # the reader names its parameters; say the flags
        raise RigDataError(rename_parameters(str(exc), _rig_flag)) from None
    rig = replace(rig, segments=[_corrected(r, args) for r in rig.segments])
    try:
        fe = estimate_rig_data(rig, args.method, ml_model=model)
    except EstimationError as exc:
        raise EstimationError(f"{args.record}: {exc}") from None
    est = fe.estimate
    fit = _fit_plot(rig.segments[fe.replay_segment], est, wf, args.plot,
                    f"{wf.name}, {args.record.name}") if args.plot else None
    if args.json:
        row = {**est.as_dict(), "well": wf.describe(), "data": rig.report.to_dict(),
               **fe.as_dict(),
               "fit": None if fit is None else fit.as_dict()}
        if model is not None:
            row["ml_model"] = str(model)
        print(json.dumps(row, default=float))
        return 0
    rep = rig.report
    print(f"data: {args.record} ({rep.format}, {rep.rows} rows; " + ", ".join(
        f"{ch} <- '{col}' [{rep.units.get(ch)}]" for ch, col in rep.columns.items()) + ")")
    for line in rig.summary():
        print(f"  {line}")
    if model is not None:
        print(f"network: {_network_label(model)}")
    print(f"{est.method} on {fe.how}")
    print("\n".join(_estimate_text(est)))
    if fit is not None:
        _say_fit(fit, args.plot)
    return 0


def cmd_well_show(args: argparse.Namespace) -> int:
    """``well show WELL.toml``: what the well file says, and its figures."""
    from harness.plots import plot_normal_force, plot_well_path
    from harness.well_file import read_well_file

    from .field import describe_well

    wf = read_well_file(args.well_file)
    for line in describe_well(wf):
        print(line)
    out = Path(args.out) if args.out else Path("out") / "well" / args.well_file.stem
    labels = [s.name for s in reversed(wf.sections)]
    a = plot_well_path(wf.well(), out / "well_path.png", title=wf.name, labels=labels)
    b = plot_normal_force(wf.well(), out / "normal_force.png", labels=labels)
    print(f"\nwrote {a} and {b}")
    return 0


def _check_compare_args(args: argparse.Namespace, methods: Sequence[str]) -> None:
    check_cluster_options(args)
    refuse_unless(len(set(methods)) == len(methods), f"--method: each once, got {list(methods)}")
    refuse_unless(len(set(args.case or ())) == len(args.case or ()),
                  f"--case: each once, got {args.case}")
    refuse_unless(args.duration <= args.observer_duration,
                  f"--duration {args.duration:g} is longer than --observer-duration "
                  f"{args.observer_duration:g}: the short record is the first part of the long one")
    whole_steps(args.observer_duration, 1.0 / cases.SAMPLE_RATE, "--observer-duration",
                "sample step")
    whole_steps(args.duration, 1.0 / cases.SAMPLE_RATE, "--duration", "sample step")


def _say_compare_outcome(res: Any) -> int:
    for c, cs in res.cases.items():
        for m, ms in cs["methods"].items():
            if ms["n_failed"]:
                first = ms["errors"][0]
                print(f"case {c}: {m} refused {ms['n_failed']} of {ms['n_ok'] + ms['n_failed']} "
                      f"records, e.g. seed {first['seed']}: {first['error']}")
    doc = res.doc
    print(f"runs: {doc['wall_s']:.0f} s wall on {doc['workers'] or 'no'} dask workers; total "
          f"{doc['total_wall_s']:.0f} s; load average {doc['machine']['load_avg_start']} -> "
          f"{doc['machine']['load_avg_end']}")
    print(f"wrote {res.out / 'compare.json'}" + (f" and {res.report}" if res.report else ""))
    lost = sum(s.get("lost_runs", 0) for s in doc["campaigns"].values())
    if lost:
        print(f"the compute cluster was lost: {lost} runs stay pending; run the same command "
              "again to resume")
    incomplete = any(cs["n_done"] < cs["n_runs"] for cs in res.cases.values())
    failed = any(ms["n_failed"] for cs in res.cases.values() for ms in cs["methods"].values())
    return 3 if incomplete or failed else 0


def cmd_compare(args: argparse.Namespace) -> int:
    from estimators.ml.estimator import CASE_DEPTH_MODEL

    from .compare import CompareConfig, run_compare
    from .report import summary_table

    methods = tuple(args.method or cases.METHODS)
    _check_compare_args(args, methods)
    model = _ml_model_arg(args.ml_model, methods, CASE_DEPTH_MODEL)
    cfg = CompareConfig(
        cases=tuple(args.case or cases.CASES), runs=args.runs, first_seed=args.first_seed,
        snr_db=args.snr, observer_duration=args.observer_duration,
        short_duration=args.duration, methods=methods,
        ml_model=str(model) if model is not None else None,
    )
    command = shlex.join(["python", "-m", "harness", *sys.argv[1:]]) \
        if sys.argv[1:2] == ["compare"] else None
    res = run_compare(cfg, args.out, workers=args.workers, scheduler=args.scheduler,
                      progress=not args.no_progress, retry_failed=args.retry_failed,
                      force=args.force, figures=not args.no_report, command=command,
                      say=print)
    print()
    print(summary_table(res.doc))
    print()
    return _say_compare_outcome(res)


# ---- the parser -------------------------------------------------------------------------------
DESCRIPTIONS = {
    "simulate": (
        "run DrillString.fmu once (Well B, or --well WELL.toml); write a CSV and a PNG",
        "Run DrillString.fmu from rest and write DIR/simulation.csv (SI units: rad/s, N.m)\n"
        "and DIR/simulation.png (rpm, kN.m). Example: python -m harness simulate\n"
        "--set mu_s=0.45 --set mu_k=0.28 --set bitDepth=2700 --out out/run1"),
    "campaign": (
        "run many simulations from a spec file (grid / random sampling, noise, seeds) on dask",
        "Run every run of a campaign spec and write one file per run into DIR;\n"
        "re-running resumes. Runs go to a local dask cluster (one worker process per\n"
        "core) unless --workers 0 (serial, in this process) or --scheduler ADDR."),
    "ml-study": (
        "ML estimator: DS1/DS2/TS datasets, NN1/NN2 generalisation study, Tables II/III",
        "Generate the paper's ML datasets (DS1, DS2, TS and a training set at the case\n"
        "depth 2500 m) through campaigns into DIR (resumed if there), train NN1 (DS1),\n"
        "NN2 (DS2) and NN-case with k-fold cross-validation, score NN1/NN2 on TS (R2, MAE,\n"
        "inside/outside DS1's depth range, scatter plots as Figures 2-3) and apply NN-case\n"
        "to 75 noisy runs of cases 1, 2 and 1-text. Writes DIR/report.md, DIR/metrics.json,\n"
        "DIR/models/, DIR/fig2_nn1_ts_scatter.png, DIR/fig3_nn2_ts_scatter.png.\n"
        "See docs/ml.md."),
    "rdf": (
        "recursive dynamics framework estimator (Algorithm 2) on a saved record",
        "Estimate mu_k and omega_c from a record saved by the harness (.npz), using\n"
        "tau_surface and omega_td (or only tau_m with --torque motor). Example:\n"
        "python -m harness rdf out/campaign/runs/0000-abc.npz --plot s_curve.png"),
    "compare": (
        "the main job: Tables II/III, the three estimators on N noisy runs per case",
        "For each case, N noisy runs (noise seeds), each estimated by the adaptive observer\n"
        "(600 s record), the RDF and the ML estimator (its first 120 s, same noise seed),\n"
        "on a local dask cluster with a progress bar; one file per run in\n"
        "DIR/cases/<case>/runs/ (a re-run resumes; failures are recorded). Writes\n"
        "DIR/compare.json (mean, std, bias, RMSE, n, the paper's mean and std, runtime per\n"
        "estimate), DIR/report.md (Tables II/III beside the paper's) and DIR/figures/.\n"
        "Exit status 0 when every run is done and estimated, 3 when some failed or are\n"
        "pending, 2 on a usage error."),
    "estimate": (
        "estimate the friction factors of rig data or a saved record with one method",
        "Run one estimator with its default settings and print mu_s, mu_k, omega_c with\n"
        "their 90% intervals (n/a where the method does not estimate it; 'not identified'\n"
        "with the reason where this record does not identify it; a record the method cannot\n"
        "use gives one line: what is wrong). DATA is rig data (CSV, LAS 2.0 or Parquet of\n"
        "time, omega_td, tau_m and optionally tau_surface) with --well WELL.toml, or a\n"
        "record (.npz) written by the harness. --plot replays the well with the estimate and\n"
        "says how well it fits (docs/well-file.md). Examples:\n"
        "python -m harness estimate rig.csv --well well.toml --method rdf --unit omega_td=rpm\n"
        "  --unit tau_m=kft*lbf --plot fit.png\n"
        "python -m harness simulate --record rec.npz --snr 10 &&\n"
        "python -m harness estimate rec.npz --method rdf"),
    "well": (
        "a well file: what follows from it (well show)",
        "Commands on a well file (docs/well-file.md): well show WELL.toml [--out DIR]."),
}


def _subcommand(sub: Any, common: argparse.ArgumentParser, name: str, func: Any,
                epilog: str | None = None) -> argparse.ArgumentParser:
    """A subcommand's parser with its :data:`DESCRIPTIONS` entry, ``--debug`` and ``func``."""
    summary, description = DESCRIPTIONS[name]
    parser = sub.add_parser(name, parents=[common], help=summary, description=description,
                            epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.set_defaults(func=func)
    return parser


def _simulate_parser(s: argparse.ArgumentParser) -> None:
    s.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="start value of an FMU parameter or input (repeatable); SI units, e.g. "
                        "omega_c=1.466; checked against the FMU's limits")
    s.add_argument("--stop-time", type=positive_float, default=cases.SHORT_DURATION,
                   help=f"record length [s] ({cases.SHORT_DURATION:g})")
    s.add_argument("--step", type=positive_float, default=1.0 / cases.SAMPLE_RATE,
                   help=f"communication/sample step [s] ({1.0 / cases.SAMPLE_RATE:g})")
    s.add_argument("--out", default="out/simulate", help="output folder (out/simulate)")
    s.add_argument("--fmu", type=existing_file, default=None,
                   help="FMU file (dist/DrillString.fmu)")
    s.add_argument("--record", metavar="FILE.npz", default=None,
                   help="also save the run as a Record (what the estimators read)")
    s.add_argument("--snr", type=finite_float, default=None, metavar="DB",
                   help="with --record: measurement noise at this SNR [dB] on every channel")
    s.add_argument("--seed", type=nonnegative_int, default=None,
                   help="with --snr: noise seed (0)")
    s.add_argument("--well", type=existing_file, metavar="WELL.toml", default=None,
                   help="the well and string of a well file (docs/well-file.md); --set "
                        "overrides its values")


def _campaign_parser(c: argparse.ArgumentParser) -> None:
    c.add_argument("spec", nargs="?", type=existing_file,
                   help="campaign spec file (.json or .toml)")
    c.add_argument("--out", metavar="DIR", help="output folder (created; resumed if it exists)")
    add_cluster_options(c)
    c.add_argument("--limit", type=positive_int, default=None, metavar="N",
                   help="run at most N pending runs now (the rest wait for a re-run)")
    add_resume_options(c, "continue in DIR although its spec.json differs (runs match by id)")
    c.add_argument("--batch-size", type=positive_int, default=None, metavar="N",
                   help="parameter points per dask task (default: automatic, at most 4)")
    c.add_argument("--example", action="store_true", help="print an example spec and exit")


def _ml_study_parser(m: argparse.ArgumentParser) -> None:
    m.add_argument("--out", required=True, metavar="DIR", help="output folder (e.g. out/ml)")
    m.add_argument("--workers", type=nonnegative_int, default=2, metavar="N",
                   help="dask worker processes for the campaigns (2; 0: serial)")
    m.add_argument("--scale", type=positive_float, default=1.0,
                   help="fraction of the paper's dataset sizes (1.0: 1000/1000/125 points)")
    m.add_argument("--folds", type=int_at_least(2), default=5, help="cross-validation folds (5)")
    m.add_argument("--steps", type=positive_int, default=2000, help="full-batch Adam steps (2000)")
    m.add_argument("--lr", type=positive_float, default=0.01,
                   help="constant Adam learning rate (0.01)")
    m.add_argument("--seed", type=nonnegative_int, default=0,
                   help="seed of the initial weights (0)")
    m.add_argument("--case-runs", type=int_at_least(2), default=cases.N_RUNS,
                   help=f"noisy runs per test case ({cases.N_RUNS})")
    m.add_argument("--retrain", action="store_true",
                   help="train again even if DIR/models holds models of the same data")
    m.add_argument("--ship", action="store_true",
                   help="copy NN2 and NN-case to estimators/ml/models/ (the shipped models)")
    m.add_argument("--no-progress", action="store_true", help="no progress bars")
    m.add_argument("--well", type=existing_file, metavar="WELL.toml", default=None,
                   help="train for this well instead (a campaign on it, then training; "
                        "--ship writes DIR/model.{npz,json} for --ml-model DIR)")


def _rdf_parser(r: argparse.ArgumentParser) -> None:
    r.add_argument("record", type=existing_file, help="a record file (.npz) written by the harness")
    r.add_argument("--torque", choices=["surface", "motor"], default="surface",
                   help="surface: tau_surface (default); motor: rebuild it from tau_m")
    r.add_argument("--fit-damping", action="store_true", help="fit k_t jointly with mu_k")
    r.add_argument("--plot", metavar="PNG", help="write the S-versus-bound curve")


def _compare_parser(k: argparse.ArgumentParser) -> None:
    k.add_argument("--case", action="append", choices=list(cases.CASES), default=None,
                   help=f"a case (repeatable; default: {', '.join(cases.CASES)})")
    k.add_argument("--runs", type=positive_int, default=cases.N_RUNS,
                   help=f"noisy runs per case ({cases.N_RUNS}, the paper's)")
    k.add_argument("--out", required=True, metavar="DIR",
                   help="output folder (resumed if it exists)")
    add_cluster_options(k, progress="no progress bars")
    k.add_argument("--snr", type=finite_float, default=cases.SNR_DB,
                   help=f"SNR of the noise [dB] ({cases.SNR_DB:g})")
    k.add_argument("--first-seed", type=nonnegative_int, default=0, help="first noise seed (0)")
    k.add_argument("--observer-duration", type=positive_float, default=cases.OBSERVER_DURATION,
                   help=f"simulated record, the observer's [s] ({cases.OBSERVER_DURATION:g})")
    k.add_argument("--duration", type=positive_float, default=cases.SHORT_DURATION,
                   help=f"the RDF's and ML estimator's record, its first part [s] "
                        f"({cases.SHORT_DURATION:g})")
    k.add_argument("--method", action="append", choices=list(cases.ALL_METHODS), default=None,
                   help=f"an estimator (repeatable; default all: {', '.join(cases.METHODS)})")
    k.add_argument("--ml-model", type=Path, default=None, metavar="PATH",
                   help="the ML network (default estimators/ml/models/case_depth_2500m)")
    add_resume_options(k, "continue in DIR although it was made with other settings")
    k.add_argument("--no-report", action="store_true",
                   help="compare.json only: no report, no figures")


def _estimate_parser(e: argparse.ArgumentParser) -> None:
    e.add_argument("record", type=existing_file, metavar="DATA",
                   help="rig data (.csv, .txt, .tsv, .las, .parquet) or a harness record (.npz)")
    e.add_argument("--well", type=existing_file, metavar="WELL.toml", default=None,
                   help="the well file of rig data: its string, survey, damping, top drive")
    e.add_argument("--column", action="append", default=[], metavar="CHANNEL=HEADER",
                   help="the column of a channel (time, omega_td, tau_m, tau_surface); default: "
                        "the channel's name (repeatable)")
    e.add_argument("--unit", action="append", default=[], metavar="CHANNEL=UNIT",
                   help="the unit of a channel (pint: rpm, ft*lbf, kN*m, kft*lbf, ms ...); "
                        "default: a header's [UNIT], the LAS/Parquet unit, else SI (repeatable)")
    e.add_argument("--sample-rate", type=positive_float, default=None, metavar="HZ",
                   help="resample the rig data to this rate (default: its own)")
    e.add_argument("--max-bridge", type=finite_float, default=None, metavar="S",
                   help=f"bridge holes in the rig data up to this long by linear interpolation; "
                        f"longer ones split it ({MAX_BRIDGE:g} s)")
    e.add_argument("--plot", metavar="PNG", default=None,
                   help="replay the well with the estimate, compare with the data, write the "
                        "figure and say how good the fit is")
    e.add_argument("--method", choices=list(ESTIMATORS), required=True,
                   help="observer: Algorithm 1 (needs long records, 600 s by default); rdf: "
                        "Algorithm 2; ml: Algorithm 3 (the network of --ml-model); baseline: "
                        "the industry practice, one friction factor from the mean torque")
    e.add_argument("--ml-model", type=Path, default=None, metavar="PATH",
                   help="with --method ml: the network, a model stem or a folder from ml-study "
                        "--well ... --ship (default estimators/ml/models/reference_well, NN2: "
                        "Well B, 1700-2870 m)")
    e.add_argument("--json", action="store_true",
                   help="print one JSON object (estimates, intervals, reasons)")
    e.add_argument("--torque-offset", action="append", default=[], metavar="CHANNEL=N.m",
                   help="a known zero offset of tau_m or tau_surface, subtracted first")
    e.add_argument("--torque-scale", action="append", default=[], metavar="CHANNEL=FACTOR",
                   help="a known scale of tau_m or tau_surface (reading = scale*true + offset)")


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true",
                        help="on an error, show the Python traceback too")
    p = OneLineParser(prog="python -m harness", parents=[common],
                      description="Run the drill-string FMU and friction estimators.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser,
                           metavar="COMMAND")
    _simulate_parser(_subcommand(sub, common, "simulate", cmd_simulate))
    _campaign_parser(_subcommand(sub, common, "campaign", cmd_campaign, CAMPAIGN_EPILOG))
    _ml_study_parser(_subcommand(sub, common, "ml-study", cmd_ml_study))
    _rdf_parser(_subcommand(sub, common, "rdf", cmd_rdf))
    _compare_parser(_subcommand(
        sub, common, "compare", cmd_compare,
        "example: python -m harness compare --case 1 --case 2 --runs 75 --out out/compare"))
    _estimate_parser(_subcommand(sub, common, "estimate", cmd_estimate))
    w = _subcommand(sub, common, "well", None)
    wsub = w.add_subparsers(dest="well_command", required=True, parser_class=OneLineParser,
                            metavar="SUBCOMMAND")
    ws = wsub.add_parser(
        "show", parents=[common],
        help="sections, wave travel time, Coulomb integral, impedances, FMU start values",
        description=(
            "Read and check a well file (docs/well-file.md), print what follows from it (the "
            "sections and their lengths, wave speeds and impedances, the surface-to-bit travel "
            "time, the Coulomb integral C = int r_o F_N ds, the top drive, the FMU start "
            "values) and draw the well path in 3D and the normal force along the string. "
            "Example: python -m harness well show examples/example_well.toml"))
    ws.add_argument("well_file", type=existing_file, metavar="WELL.toml", help="the well file")
    ws.add_argument("--out", metavar="DIR", default=None,
                    help="folder of the figures (out/well/<file name>)")
    ws.set_defaults(func=cmd_well_show)
    return p


# ---- the one error path -----------------------------------------------------------------------
def _user_errors() -> tuple[type[BaseException], ...]:
    """Exceptions that mean "what you gave cannot be used", each with a message that says why."""
    from estimators.base import EstimationError

    from .compare import ExperimentMismatch

    return (CliError, EstimationError, FmuError, FolderLocked, SpecMismatch, ExperimentMismatch,
            RecordFileError, WellFileError, RigDataError)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 done, 2 a user mistake, 3 runs failed
    or pending, 1 an unexpected error, 130 interrupted)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except KeyboardInterrupt:
        print("error: interrupted; what was written stays, a re-run resumes", file=sys.stderr)
        return 130
    except Exception as exc:
        if debug:
            traceback.print_exc()
        one_line = " ".join(str(exc).split())
        if isinstance(exc, _user_errors()):
            print(f"error: {one_line}", file=sys.stderr)
            return 2
        print(f"error: unexpected {type(exc).__name__}: {one_line} (a bug? --debug shows the "
              "traceback)", file=sys.stderr)
        return 1
