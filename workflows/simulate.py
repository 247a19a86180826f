"""One simulation to files (the ``simulate`` command's work): the plant run once from rest,
its CSV and figure, optionally the run as a Record with its ground truth (with noise)."""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from harness.analysis import CycleStats, stick_slip_cycles
from harness.plots import plot_time_series
from harness.record import GroundTruth, Record
from harness.simulation import simulate_with_truth
from harness.units import RPM

#: The CSV's columns after time (SI units).
SIM_OUTPUTS = ["omega_td", "omega_bit", "tau_m", "tau_surface", "stuck_fraction", "min_omega"]


@dataclass
class SimulationFiles:
    """What :func:`simulate_to_files` wrote and found.

    Attributes
    ----------
    csv, png : Path
        The noise-free outputs and their figure.
    record : Path or None
        The Record file (with noise when asked for).
    channels : dict
        Output name -> noise-free samples (SI units), with ``time`` [s].
    calculated : dict
        The FMU's calculated parameters (``nNodes``, ``solverStep`` ...).
    t_min : float
        Start of the summary's window [s] (the start-up left out).
    cycles : CycleStats
        The stick-slip cycles found from ``t_min``.
    """

    csv: Path
    png: Path
    record: Path | None
    channels: dict[str, np.ndarray]
    calculated: dict[str, float]
    t_min: float
    cycles: CycleStats

    def summary(self) -> list[str]:
        """The lines the command prints after the files."""
        ch = self.channels
        sel = ch["time"] >= self.t_min
        lines = [f"grid: {self.calculated['nNodes']} nodes, solver step "
                 f"{self.calculated['solverStep']:.6g} s",
                 f"bit speed {ch['omega_bit'][sel].min() / RPM:.1f} .. "
                 f"{ch['omega_bit'][sel].max() / RPM:.1f} rpm, motor torque "
                 f"{ch['tau_m'][sel].min() / 1e3:.2f} .. {ch['tau_m'][sel].max() / 1e3:.2f} kN.m"]
        cyc = self.cycles
        if cyc.n_cycles:
            lines.append(f"stick-slip: {cyc.n_cycles} cycles, mean period {cyc.mean_period:.2f} "
                         f"s, mean peak-to-peak motor torque {cyc.mean_peak_to_peak / 1e3:.2f} kN.m")
        else:
            lines.append("no stick-slip cycle found (steady rotation or stuck)")
        return lines


def _noise_free(record: Record, truth: GroundTruth) -> dict[str, np.ndarray]:
    """The run's outputs without the record's noise."""
    measured = {c: truth.clean.get(c, record.channel(c))
                for c in ("omega_td", "tau_m", "tau_surface")}
    return {"time": record.time, **measured, "omega_bit": truth.omega_bit,
            "stuck_fraction": truth.stuck_fraction, "min_omega": truth.min_omega}


def write_csv(path: Path, channels: Mapping[str, np.ndarray]) -> Path:
    """``time`` and :data:`SIM_OUTPUTS` as CSV (6 and 9 significant digits)."""
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + SIM_OUTPUTS)
        for k in range(channels["time"].size):
            w.writerow([f"{channels['time'][k]:.6g}"]
                       + [f"{channels[n][k]:.9g}" for n in SIM_OUTPUTS])
    return path


def simulate_to_files(start: Mapping[str, Any], stop_time: float, step: float,
                      out: str | os.PathLike, *, fmu: str | os.PathLike, title: str,
                      record: str | os.PathLike | None = None, snr_db: float | None = None,
                      seed: int = 0) -> SimulationFiles:
    """Run the plant once from rest; write ``out/simulation.csv`` and ``out/simulation.png``
    (noise-free), and with ``record`` the run as a Record with its ground truth (noise at
    ``snr_db`` with ``seed`` when given)."""
    rec, truth = simulate_with_truth(dict(start), stop_time=stop_time, sample_rate=1.0 / step,
                                     fmu=fmu, snr_db=snr_db, seed=seed)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    saved = rec.save(record, truth) if record is not None else None
    ch = _noise_free(rec, truth)
    csv_path = write_csv(out_dir / "simulation.csv", ch)
    png = plot_time_series(ch["time"], ch["omega_td"], ch["omega_bit"], ch["tau_m"],
                           out_dir / "simulation.png", title=title, tau_surface=ch["tau_surface"])
    t_min = min(20.0, stop_time / 4)
    cycles = stick_slip_cycles(ch["time"], ch["omega_bit"], ch["tau_m"], t_min=t_min)
    return SimulationFiles(csv_path, png, saved, ch, dict(rec.calculated), t_min, cycles)


__all__ = ["SIM_OUTPUTS", "SimulationFiles", "simulate_to_files", "write_csv"]
