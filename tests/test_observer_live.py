"""FrictionObserver.fmu's own start-up stage, live beside the plant (harness.rig_loop: the
plain fixed-step loop of a rig simulator), FMU defaults: the stage records the first 10 s, scans
from 80 s over 30 s of steps and switches mu_s_hat at about 110 s.

- Noise-free case 1: mu_s_hat within 1.5% of 0.34 by 120 s; until the switch it is the static
  law's estimate (mu_s_law), afterwards the stage's value.
- The refined value does not depend on the master's order: Jacobi and Gauss-Seidel agree to
  0.5% (cases 1 and 2), while the static law alone moves with the order.
- Checked by a second method: separate observer instances at fixed friction (what the offline
  stage runs), fed the same start-up, fit worse at mu_s 0.005 and 0.01 either side of the
  stage's answer than at it.
- At 10 dB the stage measures the noise and stands aside: mu_s_hat stays the law's.
- ``estimateStatus``: ok all along under the calibrated (Jacobi) order; a Gauss-Seidel master
  (the plant stepped first: inputs one step fresher) is detected on these noise-free runs from
  rest when the stage has measured the noise at 80 s, and said from then on
  (tests/test_observer_range.py: the step, and noisy inputs, where the order is not judged).
"""

from __future__ import annotations

import numpy as np
import pytest

import harness
from estimators import observer as ob
from harness.cosim import Connection, CoSimulation, FmuBlock
from harness.fmu import default_fmu
from harness.rig_loop import run_live

REFINED, NOT_APPLICABLE = 2, 3  # the observer's StartupStatus items
OK, ORDER = 0, 2  # its EstimateStatus items ok, inputOrderOutsideCalibration
CASES = {"1": (0.34, 0.187), "2": (0.45, 0.28)}


@pytest.fixture(scope="module")
def live() -> dict[tuple[str, str], object]:
    return {(case, order): run_live({"mu_s": mu_s, "mu_k": mu_k}, 120.0, order=order)
            for case, (mu_s, mu_k) in CASES.items() for order in ("jacobi", "gauss-seidel")}


def test_noise_free_case_1_mu_s_hat_within_1_5_percent_by_120_s(live):
    run = live[("1", "jacobi")]
    out = run.outputs
    assert out["startup"][-1] == REFINED
    assert abs(out["mu_s_hat"][-1] / 0.34 - 1.0) <= 0.015, out["mu_s_hat"][-1]
    switch = int(np.argmax(out["startup"] == REFINED))
    assert 80.0 < run.time[switch] <= 110.0 + 1e-9  # the scan: from 80 s over 30 s
    np.testing.assert_array_equal(out["mu_s_hat"][:switch], out["mu_s_law"][:switch])
    # afterwards the stage's value: weight 1 on a clean run, the fit itself
    assert out["startupWeight"][-1] == 1.0
    np.testing.assert_array_equal(out["mu_s_hat"][switch:], out["startupMuSFit"][switch:])
    # the law alone is far off at 120 s (it adapts slowly from mu_s_0 = 0.3)
    assert abs(out["mu_s_law"][-1] / 0.34 - 1.0) > 0.03


@pytest.mark.parametrize("case", CASES)
def test_refined_value_does_not_depend_on_the_master_order(case, live):
    jac, gs = live[(case, "jacobi")].outputs, live[(case, "gauss-seidel")].outputs
    assert jac["startup"][-1] == gs["startup"][-1] == REFINED
    a, b = jac["mu_s_hat"][-1], gs["mu_s_hat"][-1]
    print(f"case {case}: refined mu_s Jacobi {a:.5f}, Gauss-Seidel {b:.5f} "
          f"({abs(a - b) / a:.2%}); law {jac['mu_s_law'][-1]:.5f} / {gs['mu_s_law'][-1]:.5f}")
    assert abs(a - b) <= 0.005 * a
    assert abs(a / CASES[case][0] - 1.0) <= 0.015


def test_stage_answer_is_the_best_fit_of_separate_fixed_friction_observers(live):
    out = live[("1", "jacobi")].outputs
    mu_k, fit = float(out["startupMuK"][-1]), float(out["startupMuSFit"][-1])
    # the start-up the live observer saw: the plant's samples at t_k (Jacobi), 10 s
    rec = harness.simulate({"mu_s": 0.34, "mu_k": 0.187}, stop_time=10.0)
    runner = ob.observer_fmu()
    start = dict(ob.FMU_STAGE_OFF, l_s=0.0, l_k=0.0, mu_k_0=mu_k)

    def cost(mu_s: float) -> float:
        e = ob.run_inputs(rec.tau_m, rec.omega_td, 100.0, dict(start, mu_s_0=mu_s), runner,
                          outputs=("e",))["e"]
        return float(np.mean(np.square(e[1:])))

    at = cost(fit)
    others = {d: cost(fit + d) for d in (-0.01, -0.005, 0.005, 0.01)}
    assert all(at < c for c in others.values()), (at, others)


def test_at_10_db_the_stage_stands_aside():
    clean = harness.simulate({}, stop_time=100.0)
    sigma = {ch: harness.noise_sigma(getattr(clean, ch), 10.0) for ch in ("tau_m", "omega_td")}
    outs = ["mu_s_hat", "mu_s_law", "startupWeight", "startupSnr"]
    sim = CoSimulation(
        [FmuBlock("plant", default_fmu("DrillString"), {}, outputs=["tau_m", "omega_td"]),
         FmuBlock("observer", default_fmu("FrictionObserver"), {}, outputs=outs,
                  inputs=["tau_m_meas", "omega_td_meas"])],
        [Connection("plant.tau_m", "observer.tau_m_meas", sigma["tau_m"]),
         Connection("plant.omega_td", "observer.omega_td_meas", sigma["omega_td"])])
    res = sim.run(100.0, seed=1)
    o = res.outputs["observer"]
    assert 5.0 < o["startupSnr"][-1] < 20.0  # measured near 10 dB, below the stage's 20 dB
    assert np.all(o["startupWeight"] == 0.0)
    np.testing.assert_array_equal(o["mu_s_hat"], o["mu_s_law"])


@pytest.mark.parametrize("case", CASES)
def test_estimate_status_says_when_the_order_is_not_the_calibrated_one(case, live):
    jac, gs = live[(case, "jacobi")], live[(case, "gauss-seidel")]
    assert np.all(jac.outputs["estimateStatus"] == OK)
    status = gs.outputs["estimateStatus"]
    # judged when the stage has measured the noise (scan start, 80 s), kept afterwards
    first = int(np.argmax(status != OK))
    assert np.all(status[:first] == OK) and np.all(status[first:] == ORDER)
    assert abs(gs.time[first] - 80.0) <= 0.01 + 1e-9
