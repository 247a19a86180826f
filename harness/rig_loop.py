"""A rig simulator's plain fixed-step loop: DrillString.fmu feeding FrictionObserver.fmu live.

What an integrator writes around the two FMUs (no harness master, no post-processing): at
every communication point the plant's measured motor torque and top-drive speed go into the
observer, in one of the two orders a co-simulation master uses:

- ``"jacobi"``: both FMUs step from t_k to t_k + h, the observer with the plant's outputs at
  t_k (the harness's master, libcosim, Ecos);
- ``"gauss-seidel"``: the plant steps first and the observer then steps from t_k with the
  plant's outputs at t_k + h (one step fresher).

The observer's outputs are read after every step; the FMU's own start-up stage refines
mu_s_hat during the run (docs/observer.md, "Live start-up").
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .fmu import FmuRunner, StartValue, default_fmu

#: The observer's outputs a live run records (Real; ``startup`` is read as an Integer).
LIVE_OUTPUTS = ("mu_s_hat", "mu_s_law", "mu_k_hat", "startupMuK", "startupMuSFit",
                "startupWeight", "startupSnr")
#: The observer's enumerated outputs a live run records, as their item values.
STATUS_OUTPUTS = ("startup", "estimateStatus")
ORDERS = ("jacobi", "gauss-seidel")


@dataclass
class LiveRun:
    """What :func:`run_live` returns.

    Attributes
    ----------
    time : ndarray
        Communication points t_1 .. t_n [s] (after each step).
    outputs : dict of ndarray
        Each of :data:`LIVE_OUTPUTS` after every step; ``startup`` the stage's state and
        ``estimateStatus`` whether the estimates are in their calibrated range (the
        observer's StartupStatus and EstimateStatus item values).
    step_seconds : ndarray
        Wall time of each of the observer's steps [s].
    """

    time: np.ndarray
    outputs: dict[str, np.ndarray]
    step_seconds: np.ndarray


def run_live(plant_start_values: Mapping[str, StartValue], stop_time: float, *,
             order: str = "jacobi", step: float = 0.01,
             observer_start_values: Mapping[str, StartValue] | None = None,
             outputs: Sequence[str] = LIVE_OUTPUTS,
             plant_fmu: str | Path | None = None,
             observer_fmu: str | Path | None = None) -> LiveRun:
    """Run plant -> observer in a plain loop (module docstring) for ``stop_time`` seconds."""
    if order not in ORDERS:
        raise ValueError(f"order = {order!r}: one of {ORDERS}")
    n = round(stop_time / step)
    if n < 1 or abs(n * step - stop_time) > 1e-9 * max(1.0, stop_time):
        raise ValueError(f"stop_time {stop_time} is not a whole number of steps {step}")
    plant = FmuRunner(plant_fmu or default_fmu("DrillString"), "plant")
    obs = FmuRunner(observer_fmu or default_fmu("FrictionObserver"), "observer")
    try:
        plant.start(dict(plant_start_values))
        obs.start(dict(observer_start_values or {}))
        p, o = plant.fmu, obs.fmu
        meas = [plant.vr("tau_m"), plant.vr("omega_td")]
        inputs = [obs.vr("tau_m_meas"), obs.vr("omega_td_meas")]
        out_vrs = [obs.vr(name) for name in outputs]
        status_vrs = [obs.vr(name) for name in STATUS_OUTPUTS]
        data = np.empty((n, len(outputs)))
        status = np.empty((n, len(status_vrs)), dtype=int)
        seconds = np.empty(n)
        for k in range(n):
            t = k * step
            if order == "jacobi":
                o.setReal(inputs, p.getReal(meas))
                p.doStep(t, step)
            else:
                p.doStep(t, step)
                o.setReal(inputs, p.getReal(meas))
            t0 = time.perf_counter()
            o.doStep(t, step)
            seconds[k] = time.perf_counter() - t0
            data[k] = o.getReal(out_vrs)
            status[k] = o.getInteger(status_vrs)
    finally:
        plant.close()
        obs.close()
    values = {name: data[:, j].copy() for j, name in enumerate(outputs)}
    values.update({name: status[:, j].copy() for j, name in enumerate(STATUS_OUTPUTS)})
    return LiveRun(time=(np.arange(n) + 1) * step, outputs=values, step_seconds=seconds)
