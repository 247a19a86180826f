"""Case 1 (Well B, 2500 m, 60 rpm) under each top-drive control mode: pi, softTorque, zTorque,
switching. Prints the bit-speed oscillation (peak-to-peak over 60-120 s) and writes the figure
of bit speed and surface torque; with ``--estimators`` also what the RDF, the observer and the
ML network make of each mode's record.

Usage::

    .venv/bin/python benchmarks/control_modes.py [--out out/control_modes] [--estimators] [--snr 10]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import harness  # noqa: E402
from estimators import EstimationError, get_estimator  # noqa: E402
from harness.units import RPM  # noqa: E402
from workflows.cases import CASES  # noqa: E402

MODES = ("pi", "softTorque", "zTorque", "switching")
WINDOW = (60.0, 120.0)


def _oscillation(time_s: np.ndarray, omega_bit: np.ndarray) -> tuple[float, float]:
    """Peak-to-peak and mean of the bit speed over WINDOW [rad/s]."""
    w = omega_bit[(time_s >= WINDOW[0]) & (time_s <= WINDOW[1])]
    return float(np.ptp(w)), float(np.mean(w))


def _ml_raw(record: Any) -> tuple[float, float]:
    """The shipped Well B network's (NN2) mu_s, mu_k on a record without its domain check
    (what it would have said had it not refused)."""
    from estimators.ml.estimator import REFERENCE_WELL_MODEL, get_model
    from estimators.ml.features import record_features

    net = get_model(REFERENCE_WELL_MODEL)
    mu_s, mu_k = (float(v) for v in net.predict(record_features(record).as_array())[0])
    return mu_s, mu_k


def _estimators(start: dict[str, Any], snr: float) -> None:
    truth = CASES["1"]
    print(f"\nestimators on each mode's record (true mu_s {truth.mu_s}, mu_k {truth.mu_k}; "
          f"{snr:g} dB seed 1 beside noise-free)")
    for mode in MODES:
        sv = {**start, "controlMode": mode}
        rec120 = harness.simulate(sv, stop_time=120.0)
        rec600 = harness.simulate(sv, stop_time=600.0)
        for label, r120, r600 in (
                ("noise-free", rec120, rec600),
                (f"{snr:g} dB", harness.add_noise(rec120, snr, seed=1),
                 harness.add_noise(rec600, snr, seed=1))):
            rdf = get_estimator("rdf")(r120)
            t0 = time.perf_counter()
            obs = get_estimator("observer")(r600)
            t_obs = time.perf_counter() - t0
            try:
                ml = get_estimator("ml")(r120)
                ml_text = f"mu_s {ml.mu_s}, mu_k {ml.mu_k} {ml.reasons or ''}"
            except EstimationError as exc:
                ml_text = f"refused ({str(exc).split(': ', 1)[1].split(';')[0]})"
            try:
                raw = _ml_raw(r120)
                ml_text += f"; unchecked network: mu_s {raw[0]:.4f}, mu_k {raw[1]:.4f}"
            except (EstimationError, ValueError) as exc:
                ml_text += f"; unchecked network: no features ({exc})"

            def rel(v: float | None, true: float) -> str:
                return "None" if v is None else f"{v:.4f} ({100 * (v / true - 1):+.2f}%)"

            def obs_rel(k: str, true: float) -> str:
                # a refused value (a mitigation mode, steady rotation) is in the diagnostics
                v = getattr(obs, k)
                held = obs.diagnostics.get(f"{k}_unidentified")
                return rel(v, true) if v is not None or held is None else \
                    f"None (held back: {rel(held, true)})"

            print(f"{mode:>10} {label:>10}: RDF mu_k {rel(rdf.mu_k, truth.mu_k)}; observer mu_s "
                  f"{obs_rel('mu_s', truth.mu_s)}, mu_k {obs_rel('mu_k', truth.mu_k)} "
                  f"({t_obs:.1f} s){'' if not obs.reasons else ' ' + str(obs.reasons)}")
            print(f"{'':>22}ML: {ml_text}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default="out/control_modes")
    p.add_argument("--estimators", action="store_true",
                   help="also run the RDF, the observer (600 s records) and the ML network")
    p.add_argument("--snr", type=float, default=10.0)
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = dict(CASES["1"].start_values)
    runs = {}
    for mode in MODES:
        runs[mode] = harness.get_runner(None).run(
            {**start, "controlMode": mode}, stop_time=120.0,
            outputs=["omega_bit", "tau_surface", "omega_td", "min_omega", "controlStage",
                     "stageSwitches", "tau_m"])
    ref = _oscillation(runs["pi"].time, runs["pi"]["omega_bit"])[0]
    print(f"case 1 (mu_s {CASES['1'].mu_s}, mu_k {CASES['1'].mu_k}, 2500 m, 60 rpm): bit speed "
          f"over {WINDOW[0]:g}-{WINDOW[1]:g} s")
    for mode, res in runs.items():
        p2p, mean = _oscillation(res.time, res["omega_bit"])
        late = res.time >= WINDOW[0]
        tau = res["tau_surface"][late]
        extra = ""
        if mode == "switching":
            st, sw = res["controlStage"], res["stageSwitches"]
            changes = np.flatnonzero(np.diff(sw)) + 1
            extra = (f"; stage 2 from t = {res.time[changes[-1]]:.2f} s on "
                     f"({int(sw[-1])} stage changes, the last at {res.time[changes[-1]]:.2f} s; "
                     f"final stage {int(st[-1])})")
        print(f"{mode:>10}: peak-to-peak {p2p / RPM:6.1f} rpm ({p2p / ref:6.1%} of pi), mean "
              f"{mean / RPM:5.1f} rpm; surface torque {tau.min() / 1e3:.1f}-{tau.max() / 1e3:.1f} "
              f"kN.m; top drive {res['omega_td'][late].min() / RPM:.1f}-"
              f"{res['omega_td'][late].max() / RPM:.1f} rpm; motor torque peak over 0-120 s "
              f"{res['tau_m'].max() / 1e3:.1f} kN.m{extra}")
    calc = runs["zTorque"].calculated
    # the speed-only alternative (a PI tuned to the pipe's impedance at the lowest mode:
    # kp = Z, ki = w_mode^2*J_TD), through controlMode = pi
    z, w_mode = calc["pipeImpedance"], calc["torsionalModeFrequency"]
    for factor in (1.0, 4.0):
        tuned = {**start, "kp": factor * z, "ki": w_mode**2 * 2900.0}
        res = harness.get_runner(None).run(tuned, stop_time=120.0, outputs=["omega_bit"])
        p2p, mean = _oscillation(res.time, res["omega_bit"])
        print(f"pi tuned kp = {factor:g}*Z = {tuned['kp']:.0f}, ki = w_mode^2*J_TD = "
              f"{tuned['ki']:.0f}: peak-to-peak {p2p / RPM:.1f} rpm ({p2p / ref:.1%} of pi), "
              f"mean {mean / RPM:.1f} rpm")
    print(f"pipeImpedance {calc['pipeImpedance']:.1f} N.m.s/rad, torsionalModeFrequency "
          f"{calc['torsionalModeFrequency']:.4f} rad/s (period "
          f"{2 * np.pi / calc['torsionalModeFrequency']:.2f} s)")

    fig, ax = plt.subplots(len(MODES), 2, figsize=(13, 10), sharex=True, constrained_layout=True)
    for k, (mode, res) in enumerate(runs.items()):
        p2p, _ = _oscillation(res.time, res["omega_bit"])
        ax[k, 0].plot(res.time, res["omega_bit"] / RPM, lw=0.8, label="bit")
        ax[k, 0].plot(res.time, res["omega_td"] / RPM, lw=0.8, label="top drive")
        ax[k, 0].set_ylabel(f"{mode}\nspeed [rpm]")
        ax[k, 0].set_title(f"{mode}: bit speed peak-to-peak {p2p / RPM:.1f} rpm over "
                           f"{WINDOW[0]:g}-{WINDOW[1]:g} s", fontsize=9)
        ax[k, 0].axvspan(*WINDOW, color="0.93", zorder=0)
        ax[k, 0].legend(fontsize=8, loc="upper right")
        ax[k, 1].plot(res.time, res["tau_surface"] / 1e3, lw=0.8, color="C2")
        ax[k, 1].set_ylabel("surface torque [kN.m]")
        if mode == "switching":
            a2 = ax[k, 1].twinx()
            a2.plot(res.time, res["controlStage"], color="C3", lw=1.0)
            a2.set_ylabel("controlStage", color="C3")
            a2.set_ylim(0.5, 2.5)
            a2.set_yticks([1, 2])
    for a in ax[-1]:
        a.set_xlabel("time [s]")
    fig.suptitle("Case 1 (Well B, 2500 m, mu_s 0.34, mu_k 0.187, 60 rpm) under each controlMode")
    path = out / "control_modes.png"
    fig.savefig(path, dpi=100)
    print(f"figure: {path}")
    if args.estimators:
        _estimators(start, args.snr)


if __name__ == "__main__":
    main()
