"""How fast harness.read_rig_segments reads a long rig log, and how much memory it takes.

    .venv/bin/python benchmarks/rig_read_speed.py                  # a day at 10 Hz (864 000 rows)
    .venv/bin/python benchmarks/rig_read_speed.py --rows 2000000   # a longer log
    .venv/bin/python benchmarks/rig_read_speed.py --tree /tmp/old  # another harness tree

Writes a CSV as a rig exports it (7 columns: ISO 8601 timestamps; top-drive speed in rpm;
motor and surface torque in kft*lbf; bit and hole depth in ft; weight on bit in klbf, a column
the reader does not use; units in the headers, 2-4 decimals) with pyarrow's CSV writer
(harness.write_rig_data writes row by row: minutes for a day), then reads it in a fresh Python
process (``--repeat`` times, the best time is kept) and prints:

- rows/s: data rows over the wall time of ``read_rig_segments`` (the whole import: read,
  convert, check, grid, split, records; the well file is read before), for the first read
  (which also builds pint's unit registry) and the best of the others;
- peak RSS: the process's ``VmHWM`` (Linux ``/proc/self/status``: the peak resident memory
  of the whole process, Python, numpy, pyarrow, pint and the reads) after the reads, and the
  same before them (after the imports), so the reads' own share is their difference.
  (``resource.getrusage(RUSAGE_SELF).ru_maxrss`` is used where there is no /proc; on Linux it
  would count the parent's memory at the fork, here the log just written.)

``--tree DIR`` runs the read with DIR first on PYTHONPATH (e.g. ``git archive main harness
modelDescription | tar -x -C DIR`` for the code before a change).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
WELL = ROOT / "examples" / "example_well.toml"
RATE = 10.0  # Hz
FT, KFT_LBF = 0.3048, 0.3048 * 4.4482216152605e3  # m, N*m

CHILD = r"""
import json, resource, sys, time
import harness.rig_data as rd


def peak_kib():
    try:
        with open("/proc/self/status") as f:
            return int(next(ln for ln in f if ln.startswith("VmHWM:")).split()[1])
    except (OSError, StopIteration):
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


from harness.well_file import read_well_file
path, well, repeat = sys.argv[1], read_well_file(sys.argv[2]), int(sys.argv[3])
base = peak_kib()
times = []
for _ in range(repeat):
    t0 = time.perf_counter()
    rig = rd.read_rig_segments(path, well)
    times.append(time.perf_counter() - t0)
n = sum(r.time.size for r in rig.segments)
print(json.dumps({"cold": times[0], "warm": min(times[1:] or times), "before_kib": base,
                  "samples": n, "pieces": len(rig.segments), "sampling": rig.summary()[0],
                  "peak_kib": peak_kib(),
                  "module": rd.__file__}))
"""


def write_log(path: Path, rows: int, seed: int = 0) -> None:
    """A rig log of ``rows`` samples at 10 Hz: stick-slip-like speed and torque with noise."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    rng = np.random.default_rng(seed)
    t = np.arange(rows) / RATE
    omega_rpm = 60 + 40 * np.sin(2 * np.pi * t / 7.0) + rng.normal(0, 1, rows)
    tau_m = (12 + 3 * np.sin(2 * np.pi * t / 7.0 + 1) + rng.normal(0, 0.2, rows)) * 1e3 / KFT_LBF
    tau_s = tau_m * 0.97 + rng.normal(0, 0.2e3 / KFT_LBF, rows)
    bit_ft = (2300 + 0.001 * t) / FT
    hole_ft = np.maximum(bit_ft, 2300.5 / FT)
    wob = 20 + rng.normal(0, 1, rows)
    stamps = (np.datetime64("2026-03-14T00:00:00", "ms")
              + np.arange(rows) * np.timedelta64(100, "ms"))
    # rounded as a rig logs them (pyarrow writes the shortest text of each double)
    cols = {"TIME": pa.array(np.datetime_as_string(stamps, unit="ms")),
            "RPM [rpm]": np.round(omega_rpm, 2), "TORQUE [kft*lbf]": np.round(tau_m, 4),
            "STRQ [kft*lbf]": np.round(tau_s, 4), "BITDEPTH [ft]": np.round(bit_ft, 3),
            "HOLEDEPTH [ft]": np.round(hole_ft, 3), "WOB [klbf]": np.round(wob, 2)}
    with open(path, "wb") as f:  # the header unquoted, as rigs write it
        f.write((",".join(cols) + "\n").encode())
        pacsv.write_csv(pa.table(cols), f, write_options=pacsv.WriteOptions(
            include_header=False, quoting_style="none"))


def measure(path: Path, tree: str | None, repeat: int) -> dict:
    env = None
    if tree:
        import os

        env = {**os.environ, "PYTHONPATH": tree}
    # the log's headers; the depths only for a reader that knows them
    script = CHILD.replace("rd.read_rig_segments(path, well)", "rd.read_rig_segments(path, well, "
                           "{'time': 'TIME', 'omega_td': 'RPM', 'tau_m': 'TORQUE', "
                           "'tau_surface': 'STRQ'} | ({'bit_depth': 'BITDEPTH', 'hole_depth': "
                           "'HOLEDEPTH'} if 'bit_depth' in rd.CHANNELS else {}))")
    out = subprocess.run([sys.executable, "-c", script, str(path), str(WELL), str(repeat)],
                         capture_output=True, text=True, env=env, cwd="/" if tree else None)
    if out.returncode != 0:
        raise SystemExit(out.stderr)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rows", type=int, default=864_000, help="data rows (864000: a day at 10 Hz)")
    p.add_argument("--repeat", type=int, default=3,
                   help="reads in the process: the first (cold) and the best of the others")
    p.add_argument("--tree", default=None, help="a harness tree to put first on PYTHONPATH")
    p.add_argument("--keep", default=None, help="write the log here and keep it")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.keep) if args.keep else Path(tmp) / "day.csv"
        if not path.exists():
            write_log(path, args.rows)
        r = measure(path, args.tree, args.repeat)
        mb = path.stat().st_size / 1e6
    print(f"{args.rows} rows x 7 columns ({mb:.0f} MB CSV) read by {r['module']}: "
          f"{r['samples']} samples in {r['pieces']} piece(s); {r['sampling']}")
    print(f"  first read {r['cold']:.2f} s ({args.rows / r['cold']:.3g} rows/s; pint's registry "
          f"and pyarrow's first use included), best of {args.repeat - 1 or 1} more "
          f"{r['warm']:.2f} s ({args.rows / r['warm']:.3g} rows/s)")
    print(f"  peak RSS {r['peak_kib'] / 1024:.0f} MiB (VmHWM of the process, {args.repeat} "
          f"reads; {r['before_kib'] / 1024:.0f} MiB after the imports, before the first)")

if __name__ == "__main__":
    main()
