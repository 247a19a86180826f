"""The fit a user can see: the well replayed with the estimated friction, beside the data.

:func:`replay` runs DrillString.fmu in torque-input mode (``controlMode = torqueInput``) on a
record's well (its metadata) with the estimated mu_s, mu_k: the motor torque is the measured
one plus a speed-tracking correction, so the replayed top drive follows the measured top-drive
speed. The correction is a critically damped PI loop of bandwidth ``TRACKING_HZ`` on the top
drive's inertia (kp = 2*J_TD*w, ki = J_TD*w^2, w = 2*pi*TRACKING_HZ), computed at every sample:
without it the string's rigid-body mode integrates every small torque error (a 50 Hz sample of
the motor torque, a few percent of mu_k) into a drift of tens of rpm. With noisy data the
measured speed and torque are low-passed (zero phase) at the comparison band's top before they
drive the replay.

What is compared, and why so. A stick-slip cycle is a self-sustained oscillation: its phase is
not held by the surface signals, so even the exact model replayed from a 50 Hz record runs out
of phase after a few cycles (measured on the example well: in step for about 25 s). The time
series are overlaid for the user to see, and the verdict rests on what does not depend on the
phase, after the start-up (``t_start``):

- ``spectral``: the relative rms difference of the amplitude spectra (Welch, 60 s segments,
  0 < f <= ``f_max``) of the compared torque, the measured spectrum with its white-noise floor
  removed (the floor is the median power above ``f_max``);
- ``mean``: the difference of the mean torques in units of the measured standard deviation
  (a wrong mu_k, a wrong Coulomb integral).

The compared torque is the surface torque when the record has it, else the motor torque (the
replay's being the measured one plus its correction). The verdict is ``good`` when both are at
most 0.3, ``poor`` when either exceeds 0.6, ``fair`` between (0.3: the replayed torque
spectrum is within 30% rms of the measured one). Measured on the example well
(docs/well-file.md): the exact well 0.13, bit depth 13% short 0.73 (poor).
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from scipy.signal import welch

from estimators.rdf.signals import lowpass
from harness.fmu import FmuError, FmuRunner, StartValue, get_runner
from harness.record import Record
from harness.units import KNM, RPM

#: Bandwidth of the replay's speed tracking [Hz].
TRACKING_HZ = 0.5
#: Verdict limits on the spectral and mean residuals [-].
GOOD, POOR = 0.3, 0.6
#: Welch segment length [s].
SEGMENT_S = 60.0


@dataclass
class FitReport:
    """A replay beside the data, its residuals and the verdict.

    Attributes
    ----------
    time : ndarray
        Sample times [s] (the record's).
    measured, replayed : dict
        ``omega_td`` [rad/s], ``tau_m`` [N*m] and (when measured) ``tau_surface`` [N*m].
    friction : dict
        The mu_s, mu_k, omega_c [rad/s] the replay used.
    compared : str
        The torque the verdict rests on (``tau_surface`` or ``tau_m``).
    residuals : dict
        ``spectral`` and ``mean`` [-] (module docstring), ``speed_rms`` [rad/s] (replayed minus
        measured top-drive speed, low-passed), ``correction_rms`` [N*m] (the tracking torque).
    smoothed : dict
        The measured channels low-passed at the comparison band's top (what the eye compares).
    spectrum : dict
        ``freq`` [Hz], ``measured`` (noise floor removed), ``measured_raw``, ``replayed``
        amplitude spectra [N*m/sqrt(Hz)] of the compared torque, ``floor`` the noise floor.
    verdict : str
        ``good``, ``fair`` or ``poor``.
    sentence : str
        The verdict in words, with its figures.
    """

    time: np.ndarray
    measured: dict[str, np.ndarray]
    replayed: dict[str, np.ndarray]
    friction: dict[str, float]
    compared: str
    residuals: dict[str, float]
    smoothed: dict[str, np.ndarray]
    spectrum: dict[str, Any]
    verdict: str
    sentence: str
    settings: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """The scalar part, for ``--json``."""
        return {"verdict": self.verdict, "sentence": self.sentence, "compared": self.compared,
                "residuals": self.residuals, "friction": self.friction, **self.settings}


def _band(fs: float) -> float:
    return min(5.0, 0.4 * fs)


def replay(record: Record, friction: Mapping[str, float], *, t_start: float = 20.0,
           fmu: str | Path | FmuRunner | None = None) -> FitReport:
    """Replay ``record``'s well with ``friction`` (mu_s, mu_k; omega_c optional) and compare.

    Parameters
    ----------
    record : Record
        Measured tau_m [N*m] and omega_td [rad/s] (tau_surface if any) with complete well
        metadata (a record from a well file).
    friction : mapping
        ``mu_s`` and ``mu_k`` [-] (both needed), ``omega_c`` [rad/s] to override the record's.
    t_start : float
        The comparison starts here [s] (the replay starts from rest).

    Raises
    ------
    ValueError
        Without mu_s or mu_k, or with a record shorter than t_start plus one Welch segment.
    harness.fmu.FmuError
        When the FMU refuses the well or the friction.
    """
    for k in ("mu_s", "mu_k"):
        if friction.get(k) is None:
            raise ValueError(f"the replay needs {k}; this estimate has none")
    fs = float(record.sample_rate)
    if record.duration < t_start + SEGMENT_S:
        raise ValueError(f"the record lasts {record.duration:g} s; the fit needs at least "
                         f"{t_start + SEGMENT_S:g} s")
    f_max = _band(fs)
    cut = f_max
    # the tracking follows only the slow part of the speed: filtered there, the speed's noise
    # does not enter the replay as torque (kp times the noise)
    omega_in = lowpass(record.omega_td, 2.0 * TRACKING_HZ, fs)
    tau_in = lowpass(record.tau_m, cut, fs)
    J = float(record.parameter("J_TD"))
    w = 2.0 * math.pi * TRACKING_HZ
    kp, ki = 2.0 * J * w, J * w * w
    start: dict[str, StartValue] = dict(record.parameters)
    start.update(mu_s=float(friction["mu_s"]), mu_k=float(friction["mu_k"]),
                 controlMode="torqueInput")
    if friction.get("omega_c") is not None:
        start["omega_c"] = float(friction["omega_c"])
    runner = fmu if isinstance(fmu, FmuRunner) else get_runner(fmu)
    out = _run(runner, start, omega_in, tau_in, 1.0 / fs, kp, ki)
    measured = {"omega_td": np.asarray(record.omega_td, float),
                "tau_m": np.asarray(record.tau_m, float)}
    replayed = {"omega_td": out["omega_td"], "tau_m": out["tau_m_in"]}
    if record.tau_surface is not None:
        measured["tau_surface"] = np.asarray(record.tau_surface, float)
        replayed["tau_surface"] = out["tau_surface"]
    compared = "tau_surface" if "tau_surface" in measured else "tau_m"
    sel = np.asarray(record.time) >= record.time[0] + t_start
    spec = _spectra(replayed[compared][sel], measured[compared][sel], fs, f_max)
    m = measured[compared][sel]
    mean_res = float((np.mean(replayed[compared][sel]) - np.mean(m)) / np.std(m))
    residuals = {
        "spectral": spec["residual"], "mean": mean_res,
        "speed_rms": float(np.sqrt(np.mean((out["omega_td"][sel] - omega_in[sel]) ** 2))),
        "correction_rms": float(np.sqrt(np.mean((out["tau_m_in"][sel] - tau_in[sel]) ** 2))),
    }
    verdict, sentence = _verdict(residuals, compared)
    return FitReport(
        time=np.asarray(record.time, float), measured=measured, replayed=replayed,
        friction={"mu_s": float(friction["mu_s"]), "mu_k": float(friction["mu_k"]),
                  "omega_c": float(start.get("omega_c", record.parameter("omega_c")))},
        compared=compared, residuals=residuals,
        smoothed={k: lowpass(v, f_max, fs) for k, v in measured.items()},
        spectrum={k: spec[k] for k in ("freq", "measured", "measured_raw", "replayed", "floor")},
        verdict=verdict, sentence=sentence,
        settings={"t_start": t_start, "f_max_hz": f_max, "tracking_hz": TRACKING_HZ,
                  "input_lowpass_hz": cut})


def _run(runner: FmuRunner, start: Mapping[str, StartValue], omega_ref: np.ndarray,
         tau_ff: np.ndarray, h: float, kp: float, ki: float) -> dict[str, np.ndarray]:
    """The torque-input replay: at sample k the motor torque tau_ff[k+1] + kp*e + ki*int(e),
    e = omega_ref[k] - omega_td, held over [t_k, t_k+1] (FMI calls made directly)."""
    runner.start(dict(start))
    calls = runner.direct_calls()
    c = calls.component
    in_vr = (ctypes.c_uint * 1)(runner.vr("tau_m_in"))
    out_vr = (ctypes.c_uint * 2)(runner.vr("omega_td"), runner.vr("tau_surface"))
    n = omega_ref.size
    data = np.empty((n, 2))
    u = np.empty(n)
    row = (ctypes.c_double * 2)()
    val = (ctypes.c_double * 1)()
    log = runner.log.messages

    def check(status: int, name: str, mark: int) -> None:
        if status > 1:
            raise FmuError(name, runner.log.errors_since(mark))

    check(calls.get_real(c, out_vr, 2, row), "fmi2GetReal", 0)
    data[0] = row[0], row[1]
    integral = 0.0
    for k in range(n - 1):
        mark = len(log)
        e = omega_ref[k] - data[k, 0]
        integral += e * h
        u[k] = tau_ff[k + 1] + kp * e + ki * integral
        val[0] = u[k]
        check(calls.set_real(c, in_vr, 1, val), "fmi2SetReal(tau_m_in)", mark)
        check(calls.do_step(c, k * h, h, 1), "fmi2DoStep", mark)
        check(calls.get_real(c, out_vr, 2, row), "fmi2GetReal", mark)
        data[k + 1] = row[0], row[1]
    u[-1] = u[-2] if n > 1 else tau_ff[-1]
    # the FMU's tau_m is the torque over the last step: sample k+1 holds u[k]
    tau_m = np.concatenate([[u[0]], u[:-1]])
    return {"omega_td": data[:, 0], "tau_surface": data[:, 1], "tau_m_in": tau_m}


def _spectra(sim: np.ndarray, meas: np.ndarray, fs: float, f_max: float) -> dict[str, Any]:
    nper = min(sim.size, int(round(SEGMENT_S * fs)))
    f, p_sim = welch(sim - sim.mean(), fs=fs, nperseg=nper)
    _, p_meas = welch(meas - meas.mean(), fs=fs, nperseg=nper)
    high = f > f_max
    floor = float(np.median(p_meas[high])) if high.any() else 0.0  # white noise, one-sided
    band = (f > 0) & (f <= f_max)
    a_sim = np.sqrt(p_sim[band])
    a_meas = np.sqrt(np.clip(p_meas[band] - floor, 0.0, None))
    res = float(np.sqrt(np.sum((a_sim - a_meas) ** 2) / np.sum(a_meas ** 2)))
    return {"freq": f[band], "measured": a_meas, "measured_raw": np.sqrt(p_meas[band]),
            "replayed": a_sim, "floor": math.sqrt(floor), "residual": res}


def _verdict(r: Mapping[str, float], compared: str) -> tuple[str, str]:
    worst = max(r["spectral"], abs(r["mean"]))
    verdict = "good" if worst <= GOOD else ("poor" if worst > POOR else "fair")
    figures = (f"the replayed {compared} spectrum differs from the measured one by "
               f"{100 * r['spectral']:.0f}% (rms), its mean by {r['mean']:+.2f} standard "
               f"deviations")
    if verdict == "good":
        return verdict, f"good fit: {figures}"
    if verdict == "fair":
        return verdict, (f"fair fit: {figures}; the model describes the well only roughly "
                         f"(check the bit depth, the string and the survey)")
    return verdict, (f"poor fit: {figures}: the model does not describe this well (check the "
                     f"bit depth, the string, the survey and the normal-force model) or the "
                     f"friction is wrong")


def fit_estimate(record: Record, est: Any, assumed_mu_s: float | None, png: str | Path,
                 title: str) -> FitReport:
    """Replay ``record``'s well with an estimate (mu_s from ``assumed_mu_s``, a well file's,
    when the method estimates none), write the figure to ``png``; the report, its
    ``settings["mu_s_source"]`` saying where mu_s came from.

    Raises
    ------
    ValueError
        When there is no mu_s to replay with, or the replay cannot run.
    """
    mu_s, source = est.mu_s, "estimated"
    if mu_s is None and assumed_mu_s is not None:
        mu_s, source = assumed_mu_s, "assumed in the well file"
    if mu_s is None:
        raise ValueError(f"the {est.method} estimates no mu_s and the replay needs one: give "
                         "friction.mu_s (an assumed value) in the well file, or use --method "
                         "observer")
    fit = replay(record, {"mu_s": mu_s, "mu_k": est.mu_k})
    fit.settings["mu_s_source"] = source
    plot_fit(fit, png, title=title)
    return fit


def plot_fit(report: FitReport, path: str | Path, title: str = "", window: float = 60.0) -> Path:
    """The fit as a PNG: speed and compared torque (replayed over measured, the first
    ``window`` seconds), the torque spectra, the verdict in the title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from harness.plots import save_figure

    t = report.time - report.time[0]
    sel = t <= window
    fig, axes = plt.subplots(3, 1, figsize=(10, 8.5))
    ax1, ax2, ax3 = axes
    band = report.settings["f_max_hz"]
    c = report.compared
    for ax, ch, scale, unit in ((ax1, "omega_td", RPM, "top-drive speed [rpm]"),
                                (ax2, c, KNM, f"{c} [kN.m]")):
        ax.plot(t[sel], report.measured[ch][sel] / scale, lw=0.5, color="0.8",
                label="measured")
        ax.plot(t[sel], report.smoothed[ch][sel] / scale, lw=0.9, color="0.35",
                label=f"measured, below {band:g} Hz")
        ax.plot(t[sel], report.replayed[ch][sel] / scale, lw=1.1, color="tab:red",
                label="replay")
        ax.set_ylabel(unit)
        ax.legend(loc="lower right", fontsize=8, ncol=3)
    ax2.set_xlabel(f"time [s] (the first {window:g} s of {t[-1]:.0f} s; the replay starts from "
                   "rest and runs out of step with a stick-slip cycle after some cycles)")
    s = report.spectrum
    ax3.semilogy(s["freq"], s["measured_raw"] / KNM, color="0.45", lw=1.0,
                 label=f"measured, after {report.settings['t_start']:g} s")
    if s["floor"] > 0:
        ax3.axhline(s["floor"] / KNM, color="0.45", ls="--", lw=0.8, label="its noise floor")
    ax3.semilogy(s["freq"], s["replayed"] / KNM, color="tab:red", lw=1.0, label="replay")
    ax3.set_xlabel("frequency [Hz]")
    ax3.set_ylabel(f"{c} amplitude [kN.m/sqrt(Hz)]")
    ax3.legend(loc="upper right", fontsize=8)
    for a in axes:
        a.grid(alpha=0.3)
    f = report.friction
    head = f"{title}: " if title else ""
    src = report.settings.get("mu_s_source")
    fig.suptitle(f"{head}replay with mu_s {f['mu_s']:.3f}" + (f" ({src})" if src else "")
                 + f", mu_k {f['mu_k']:.3f}\n"
                 f"{_wrap(report.sentence)}", fontsize=9)
    return save_figure(fig, path)


def _wrap(text: str, width: int = 120) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width))


__all__ = ["FitReport", "plot_fit", "replay"]
