"""``log``: a friction log from a rig's drilling log, one row per window off bottom."""

from __future__ import annotations

import argparse
from pathlib import Path

from .args import add_cluster_options, compute_options, positive_float
from .paths import output_dir
from .common import add_rig_columns, rig_columns

SUMMARY = "a friction log from a drilling log: every start-up after a connection, at its depth"
DESCRIPTION = (
    "Read a rig's drilling log (CSV, LAS 2.0 or Parquet of time, omega_td (surface RPM),\n"
    "tau_m (top-drive torque), bit_depth and hole_depth, any units), find the windows where\n"
    "the string rotates off bottom (the bit more than --off-bottom above the hole bottom),\n"
    "tell start-ups from rest from steady rotation and stick-slip, and estimate each window\n"
    "at its own bit depth (the well file's string with the drill pipe lengthened to it):\n"
    "start-ups by a replay through DrillString.fmu (mu_s and mu_k), steady rotation by the\n"
    "industry baseline, stick-slip by the RDF on the motor torque (mu_k). Writes\n"
    "DIR/friction_log.csv and .json (one row per window), DIR/friction_log.png (friction\n"
    "against depth, the log's broomstick, the trend) and DIR/fits/ (each start-up's replay).\n"
    "See docs/drilling-log.md. Example:\n"
    "python -m harness log examples/drilling_log.csv --well examples/wells/j_shaped.toml\n"
    "  --column time=Time --column 'bit_depth=Bit Depth' --column 'hole_depth=Hole Depth'\n"
    "  --column 'omega_td=Surface RPM' --column 'tau_m=TD Torque' --out out/log")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..drilling_log import LOG_BRIDGE_S
    from ..drilling_log.windows import OFF_BOTTOM_M

    add_rig_columns(p, "data", "the drilling log (.csv, .txt, .tsv, .las, .parquet)",
                    "the well file: string, survey, damping, top drive", True,
                    "time, omega_td, tau_m, tau_surface, bit_depth, hole_depth")
    p.add_argument("--out", type=output_dir("log"), required=True, metavar="DIR",
                   help="output folder (created; checked before any work)")
    p.add_argument("--off-bottom", type=positive_float, default=OFF_BOTTOM_M, metavar="M",
                   help=f"the bit is off bottom more than this above the hole bottom "
                        f"[m] ({OFF_BOTTOM_M:g})")
    p.add_argument("--bit-depth", type=positive_float, default=None, metavar="M",
                   help="a constant bit depth [m] for a log known to be at one depth without "
                        "depth channels (every rotation is then taken as off bottom)")
    p.add_argument("--max-bridge", type=positive_float, default=LOG_BRIDGE_S, metavar="S",
                   help=f"bridge dropouts up to this long [s] ({LOG_BRIDGE_S:g})")
    p.add_argument("--no-fits", action="store_true", help="no fit figure per window")
    add_cluster_options(p, default_workers="serial below 4 windows, else one per core")


def _progress(show: bool):  # type: ignore[no-untyped-def]
    def make(n: int):  # type: ignore[no-untyped-def]
        if not show or n < 2:
            return None
        from tqdm import tqdm

        bar = tqdm(total=n, desc="windows", unit="window")
        return bar.update
    return make


def _table(log: object) -> list[str]:
    from ..drilling_log.outputs import row

    lines = [f"{'#':>3} {'start':>23} {'t [s]':>13} {'depth [m]':>9} {'kind':<9} "
             f"{'mu_s':>18} {'mu_k':>18}  method / why not"]
    for i, r in enumerate(log.results):  # type: ignore[attr-defined]
        d = row(log, r)  # type: ignore[arg-type]

        def cell(p: str) -> str:
            return "-" if d[p] is None else f"{d[p]:.3f} [{d[p + '_lo']:.3f},{d[p + '_hi']:.3f}]"
        note = d["method"] + (f"; {d['reason']}" if d["reason"] else "")
        lines.append(f"{i:>3} {d['start_time'] or '-':>23} {d['t_start_s']:>6.0f}-"
                     f"{d['t_end_s']:<6.0f} {d['bit_depth_m']:>9.1f} {d['kind']:<9} "
                     f"{cell('mu_s'):>18} {cell('mu_k'):>18}  {note}")
    return lines


def run(args: argparse.Namespace) -> int:
    from harness.well_file import read_well_file

    from ..drilling_log import LogConfig, run_log
    from ..drilling_log.outputs import write_outputs

    out = Path(args.out)
    compute = compute_options(args)
    columns, units = rig_columns(args)
    wf = read_well_file(args.well)
    cfg = LogConfig(off_bottom=args.off_bottom, bit_depth=args.bit_depth,
                    max_bridge=args.max_bridge)
    from harness.rig_data import RigDataError, rename_parameters

    from .common import rig_flag

    try:
        log = run_log(args.data, wf, columns, units, cfg, compute=compute,
                      progress=_progress(not args.no_progress))
    except RigDataError as exc:  # the reader names its parameters; say the flags
        raise RigDataError(rename_parameters(str(exc).replace("bit_depth for a log", "--bit-depth "
                                                              "for a log"), rig_flag)) from None
    rep = log.rig.report
    print(f"data: {args.data} ({rep.format}, {rep.rows} rows, "
          f"{sum(r.time.size for r in log.rig.segments)} samples in {len(log.rig.segments)} "
          f"piece(s))")
    for line in log.rig.summary():
        print(f"  {line}")
    print(f"windows off bottom (bit more than {args.off_bottom:g} m above the hole bottom, "
          f"rotating above 10 rpm): {len(log.windows)}")
    print("\n".join(_table(log)))
    print(f"damping: {log.damping_sentence()}")
    for p in ("mu_k", "mu_s"):
        t = log.trends.get(p)
        print(f"trend: {t.sentence()}" if t else f"trend of {p}: fewer than 3 windows at "
              "different depths give it")
    paths = write_outputs(log, out, fits=not args.no_fits)
    print(f"wrote {out / 'friction_log.csv'}, {out / 'friction_log.json'}, "
          f"{out / 'friction_log.png'}" + (f" and {len(paths) - 3} fit figures in {out / 'fits'}"
                                           if len(paths) > 3 else ""))
    return 0


__all__ = ["DESCRIPTION", "SUMMARY", "add_arguments", "run"]
