"""Synthetic drilling logs (harness.log_simulation, harness.log_plan, harness.log_file).

The expectations are derived here from the plan's numbers (depths, times, the friction law)
and from independent physics (the steady off-bottom torque of harness.well's integrals, the
bit torque adding to it), not from the generator's own schedule. The plans are short (stands
of 3 minutes instead of 14) so the module runs in a few seconds; nCells stays the FMU's default.
"""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from datetime import datetime, timedelta
from pathlib import Path

import numpy as np
import pyarrow.csv as pacsv
import pytest

from harness.log_file import read_log_truth, timestamps, truth_path, write_log_csv
from harness.log_simulation import (DEPTH_QUANTUM, FrictionLaw, LogPlan, StandPlan,
                                    benchmark_plan, consecutive_stands, simulate_log)
from harness.simulation import simulate_with_truth
from harness.well_file import WellFileError, read_well_file

REPO = Path(__file__).resolve().parent.parent
WELLS = REPO / "examples" / "wells"
J_WELL = WELLS / "j_shaped.toml"
RPM = 2 * math.pi / 60
FT = 0.3048
KFT_LBF = 1000 * FT * 4.4482216152605  # N*m (the international foot and pound-force)
#: Short phases for the tests [s] (the plan's defaults are a rig's: 180 s connection ...).
SHORT = dict(connection=20.0, startup=60.0, tag=5.0, drilling=40.0, pickup=5.0, offbottom=30.0,
             stop=10.0)
STAND_TIME = sum(SHORT.values())
FIRST_HOLE, LENGTH, PICKUP = 3200.0, 28.0, 3.0
LAW = FrictionLaw(mu_k_ref=0.22, depth_ref=3197.0, slope=3e-4, ratio=1.5)
#: Start-up and pick-up set-points of the three stands [rpm]: 70 rpm turns the J well's string
#: steadily (the steady-torque checks), 50 rpm leaves it in stick-slip.
STARTUP_RPM, PICKUP_RPM = (70.0, 90.0, 50.0), (70.0, 50.0, 70.0)
BIT_TORQUE = 4000.0


def plan_of(k_t: float | None = None, rate: float = 10.0) -> LogPlan:
    well = read_well_file(J_WELL)
    stands = consecutive_stands(FIRST_HOLE, [x * RPM for x in STARTUP_RPM],
                                [x * RPM for x in PICKUP_RPM], BIT_TORQUE, **SHORT)
    return LogPlan(well=well, sample_rate=rate, stands=stands, friction=LAW, k_t=k_t)


@pytest.fixture(scope="module")
def plan() -> LogPlan:
    return plan_of()


@pytest.fixture(scope="module")
def log(plan, runner):
    return simulate_log(plan, fmu=runner)


def at(log, t0: float, t1: float) -> slice:
    """Samples with t0 <= t < t1, from the log's time channel."""
    return slice(int(np.searchsorted(log.time, t0 - 1e-9)), int(np.searchsorted(log.time, t1 - 1e-9)))


def phase_times(k: int) -> dict[str, tuple[float, float]]:
    """(start, end) of each phase of stand k from SHORT, in the plan's order."""
    t, out = k * STAND_TIME, {}
    for kind, duration in SHORT.items():
        out[kind] = (t, t + duration)
        t += duration
    return out


def test_the_sequence_is_a_rigs_connection_sequence(log, plan):
    assert log.time.size == round(3 * STAND_TIME * 10) and log.time[1] == 0.1
    assert [s.kind for s in log.truth.segments] == list(SHORT) * 3
    for k in range(3):
        hole, ph = FIRST_HOLE + k * LENGTH, phase_times(k)
        conn = at(log, *ph["connection"])
        assert np.all(log.omega_td[conn] == 0) and np.all(log.tau_m[conn] == 0)
        assert np.ptp(log.bit_depth[conn]) == 0
        assert log.bit_depth[conn][0] == pytest.approx(hole - PICKUP, abs=DEPTH_QUANTUM / 2)
        for kind, bottom in (("startup", hole), ("offbottom", hole + LENGTH),
                             ("stop", hole + LENGTH)):
            s = at(log, *ph[kind])
            assert np.all(np.abs(log.hole_depth[s] - bottom) <= DEPTH_QUANTUM / 2)
            assert np.all(np.abs(log.hole_depth[s] - log.bit_depth[s] - PICKUP) <= DEPTH_QUANTUM)
        su = at(log, *ph["startup"])
        assert log.omega_td[su][0] == 0 and log.tau_m[su][0] == 0  # from rest
        assert log.omega_td[su][-1] == pytest.approx(STARTUP_RPM[k] * RPM, rel=0.1)
        drill = at(log, *ph["drilling"])
        assert np.array_equal(log.bit_depth[drill], log.hole_depth[drill])
        assert np.all(np.diff(log.hole_depth[drill]) >= 0)
        assert log.hole_depth[drill][0] == pytest.approx(hole, abs=DEPTH_QUANTUM / 2)
        rop = LENGTH / SHORT["drilling"]  # m/s
        assert log.hole_depth[drill][-1] == pytest.approx(hole + LENGTH - rop * 0.1,
                                                          abs=DEPTH_QUANTUM / 2)
        assert np.all(log.omega_td[drill] > 0.5 * STARTUP_RPM[k] * RPM)  # drilling rotates
    assert np.all(np.diff(log.hole_depth) >= 0)  # the hole never gets shallower
    stop = at(log, *phase_times(0)["stop"])
    assert abs(log.omega_td[stop][-1]) < 0.05 * PICKUP_RPM[0] * RPM  # the top drive stopped


def _start_values(plan: LogPlan, depth: float, rpm: float) -> dict:
    """Start values of a run from rest at ``depth``, built here from the well file and LAW."""
    mu_k = LAW.mu_k_ref + LAW.slope * (depth - LAW.depth_ref)
    sv = plan.well.at_depth(depth).simulation_start_values()
    sv.update({"mu_k": mu_k, "mu_s": LAW.ratio * mu_k, "k_t": plan.well.k_t,
               "omega_sp": rpm * RPM, "controlMode": "pi"})
    return sv


def test_a_startup_window_is_a_direct_simulation_bit_for_bit(log, plan, runner):
    """The generator composes FMU runs; it does not simulate otherwise: the second stand's
    start-up is simulate_with_truth from rest at its depth, and its off-bottom window the
    same from rest after the unlogged spin-up, to the bit."""
    depth = FIRST_HOLE + LENGTH - PICKUP
    sv = _start_values(plan, depth, STARTUP_RPM[1])
    assert plan.start_values(depth, STARTUP_RPM[1] * RPM) == sv
    rec, truth = simulate_with_truth(sv, stop_time=SHORT["startup"], sample_rate=10.0,
                                     fmu=runner, tau_surface=False)
    s = at(log, *phase_times(1)["startup"])
    assert np.array_equal(log.tau_m[s], rec.tau_m[:-1])
    assert np.array_equal(log.omega_td[s], rec.omega_td[:-1])
    assert np.array_equal(log.omega_bit[s], truth.omega_bit[:-1])
    depth = FIRST_HOLE + 2 * LENGTH - PICKUP
    spin = plan.spin_up
    rec, _ = simulate_with_truth(_start_values(plan, depth, PICKUP_RPM[1]),
                                 stop_time=spin + SHORT["offbottom"], sample_rate=10.0,
                                 fmu=runner, tau_surface=False)
    s = at(log, *phase_times(1)["offbottom"])
    assert np.array_equal(log.tau_m[s], rec.tau_m[round(spin * 10):-1])


def test_the_truth_follows_the_plans_law(log, plan):
    windows = log.windows
    assert [w.kind == "startup" for w in windows] == [True, False] * 3
    for k in range(3):
        su, off = windows[2 * k], windows[2 * k + 1]
        assert (su.t_start, su.t_end) == phase_times(k)["startup"]
        assert (off.t_start, off.t_end) == phase_times(k)["offbottom"]
        assert su.bit_depth == FIRST_HOLE + k * LENGTH - PICKUP
        assert off.bit_depth == FIRST_HOLE + (k + 1) * LENGTH - PICKUP
        for w in (su, off):
            mu_k = 0.22 + 3e-4 * (w.bit_depth - 3197.0)
            assert w.mu_k == pytest.approx(mu_k, rel=1e-12)
            assert w.mu_s == pytest.approx(1.5 * mu_k, rel=1e-12)
            assert w.k_t == 0.13 and w.hole_depth - w.bit_depth == PICKUP
        assert (su.set_point, off.set_point) == pytest.approx(
            (STARTUP_RPM[k] * RPM, PICKUP_RPM[k] * RPM), rel=1e-15)
    omega_c = plan.well.omega_c
    for w in windows:
        bit = log.omega_bit[log.window_samples(w)]
        if w.kind == "startup":
            assert bit[0] == 0 and w.breakaway is not None and 0 < w.breakaway < 30
            bit = bit[round(w.breakaway * 10):]
            assert bit[0] > omega_c and log.omega_bit[log.window_samples(w)][
                round(w.breakaway * 10) - 1] <= omega_c
        assert w.stick_slip == bool(bit.min() < omega_c)
        assert w.kind != "steady" or bit.min() >= omega_c
    kinds = [w.kind for w in windows[1::2]]
    assert kinds == ["steady", "stickslip", "steady"]  # 70, 50 and 70 rpm


def _steady_torque(plan: LogPlan, depth: float, omega: float, k_t: float) -> float:
    """mu_k*int(r_o F_N) + k_t*omega*int(rho J) of the string at ``depth`` (harness.well)."""
    well = plan.well.at_depth(depth).well()
    return (LAW.mu_k(depth) * well.coulomb_integral()
            + k_t * omega * well.damping_integral())


def test_the_steady_torque_has_the_depths_friction_the_damping_and_the_bit_torque(log, plan,
                                                                                 runner):
    """Independent physics: in steady rotation the top-drive torque is the string's Coulomb
    and damping torque at the window's depth (docs/model.md: within 7e-4 for softString),
    plus the bit torque on bottom (the string keeps the start-up's length and friction)."""
    for w in (log.windows[1], log.windows[5]):  # off bottom at 70 rpm, stands 1 and 3
        s = log.window_samples(w)
        tail = log.tau_m[s][-100:]  # the last 10 s
        expected = _steady_torque(plan, w.bit_depth, w.set_point, plan.well.k_t)
        assert np.mean(tail) == pytest.approx(expected, rel=2e-3)
    # one stand whose start-up settles (150 s at 70 rpm) and that drills 100 s
    stand = StandPlan(FIRST_HOLE, 70 * RPM, 70 * RPM, BIT_TORQUE,
                      **{**SHORT, "startup": 150.0, "drilling": 100.0})
    drilled = simulate_log(dataclasses.replace(plan, stands=(stand,)), fmu=runner)
    t_drill = SHORT["connection"] + 150.0 + SHORT["tag"]
    hold = drilled.samples(t_drill + 40.0, t_drill + 90.0)  # the ramps end at 10 and 90 s
    off_bottom = _steady_torque(plan, FIRST_HOLE - PICKUP, 70 * RPM, plan.well.k_t)
    assert np.mean(drilled.tau_m[hold]) - off_bottom == pytest.approx(BIT_TORQUE, rel=0.01)
    strong = simulate_log(plan_of(k_t=10 * 0.13), fmu=runner)
    w = strong.windows[1]
    well = plan.well.at_depth(w.bit_depth).well()
    extra = 9 * 0.13 * w.set_point * well.damping_integral()  # 10 x k_t minus 1 x k_t
    gained = (np.mean(strong.tau_m[strong.window_samples(w)][-100:])
              - np.mean(log.tau_m[log.window_samples(w)][-100:]))
    assert gained == pytest.approx(extra, rel=0.02) and strong.windows[1].k_t == 1.3


def test_noise_has_the_stated_snr_on_speed_and_torque_only(log):
    noisy = log.with_noise(20.0, seed=3)
    windows = np.concatenate([np.arange(log.time.size)[log.window_samples(w)]
                              for w in log.windows])
    for c in ("omega_td", "tau_m"):
        clean, x = getattr(log, c), getattr(noisy, c)
        noise = x - clean
        snr = 10 * math.log10(np.mean(clean[windows] ** 2) / np.mean(noise ** 2))
        assert snr == pytest.approx(20.0, abs=0.1)  # 5400 samples: 0.03 dB standard error
        r1 = np.corrcoef(noise[:-1], noise[1:])[0, 1]
        assert abs(r1) < 4 / math.sqrt(noise.size)  # white
        assert np.array_equal(noisy.clean[c], clean)
        assert noisy.truth.noise["snr_db"][c] == 20.0
    for c in ("bit_depth", "hole_depth", "time"):
        assert np.array_equal(getattr(noisy, c), getattr(log, c))
    assert np.array_equal(log.with_noise(20.0, seed=3).tau_m, noisy.tau_m)
    assert not np.array_equal(log.with_noise(20.0, seed=4).tau_m, noisy.tau_m)
    with pytest.raises(ValueError, match="already carries noise"):
        noisy.with_noise(30.0, seed=1)
    with pytest.raises(ValueError, match="depth channels stay clean"):
        log.with_noise({"bit_depth": 30.0}, seed=1)


def test_decimation_keeps_every_nth_sample(log):
    noisy = log.with_noise(30.0, seed=1)
    slow = noisy.decimated(10)
    assert slow.sample_rate == 1.0 and slow.truth.decimation == 10
    for c in ("time", "bit_depth", "hole_depth", "omega_td", "tau_m", "omega_bit"):
        assert np.array_equal(getattr(slow, c), getattr(noisy, c)[::10])
    assert np.array_equal(slow.clean["tau_m"], log.tau_m[::10])
    assert slow.windows == noisy.windows
    w = slow.windows[2]
    t = slow.time[slow.window_samples(w)]
    assert t[0] == w.t_start and t[-1] == w.t_end - 1.0
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="factor"):
            noisy.decimated(bad)


def test_the_csv_round_trips_through_pyarrow_in_field_units(log, tmp_path):
    noisy = log.with_noise(30.0, seed=2)
    csv, truth = write_log_csv(noisy, tmp_path / "log.csv")
    assert truth == tmp_path / "log.truth.json" == truth_path(csv)
    table = pacsv.read_csv(csv)
    assert table.column_names == ["Time", "Bit Depth [ft]", "Hole Depth [ft]",
                                  "Surface RPM [rpm]", "TD Torque [kft*lbf]"]
    assert table.num_rows == log.time.size
    stamps = table.column("Time").to_numpy()
    assert stamps[0] == np.datetime64("2026-03-14T06:00:00.000")
    assert np.all(np.diff(stamps) == np.timedelta64(100, "ms"))
    depth = table.column("Bit Depth [ft]").to_numpy()
    assert np.allclose(depth * 10, np.round(depth * 10), rtol=0, atol=1e-9)  # 0.1 ft steps
    assert np.allclose(depth * FT, log.bit_depth, rtol=0, atol=1e-6)
    assert np.allclose(table.column("Hole Depth [ft]").to_numpy() * FT, log.hole_depth,
                       rtol=0, atol=1e-6)
    assert np.allclose(table.column("Surface RPM [rpm]").to_numpy() * RPM, noisy.omega_td,
                       rtol=0, atol=0.0051 * RPM)
    assert np.allclose(table.column("TD Torque [kft*lbf]").to_numpy() * KFT_LBF, noisy.tau_m,
                       rtol=0, atol=0.00051 * KFT_LBF)
    assert read_log_truth(csv) == noisy.truth
    doc = json.loads(truth.read_text())
    assert doc["csv"]["units"]["tau_m"] == "kft*lbf" and doc["csv"]["rows"] == log.time.size


def test_edr_timestamps_drop_the_zero_padding_and_cross_midnight():
    start = datetime(2009, 7, 3, 23, 59, 58)
    seconds = np.array([0.0, 0.1, 1.9, 2.0, 3.5])
    expected = []
    for s in seconds:
        t = start + timedelta(seconds=float(s))
        expected.append(f"{t.year}-{t.month}-{t.day} {t.hour}:{t.minute:02d}:{t.second:02d}."
                        f"{t.microsecond // 100000}")
    assert timestamps(start, seconds, "edr").to_pylist() == expected
    assert expected[3] == "2009-7-4 0:00:00.0"
    assert timestamps(start, np.array([0.0, 0.25]), "edr").to_pylist()[1] == \
        "2009-7-3 23:59:58.250"
    assert timestamps(start, seconds[:1]).to_pylist() == ["2009-07-03T23:59:58.000"]
    with pytest.raises(ValueError, match="time_format"):
        timestamps(start, seconds, "excel")


def test_a_plan_refuses_what_no_rig_logs():
    well = read_well_file(J_WELL)
    good = consecutive_stands(3200.0, [60 * RPM], [80 * RPM], 4000.0, **SHORT)

    def plan(**change):
        args = dict(well=well, sample_rate=10.0, stands=good, friction=LAW)
        args.update(change)
        return LogPlan(**args)

    plan()
    cases = [
        (dict(sample_rate=0.5), "sample_rate = 0.5 Hz: must be in \\[1, 100\\]"),
        (dict(stands=(dataclasses.replace(good[0], startup=60.05),)),
         "stands\\[0\\].startup 60.05 s is not a whole number of samples at 10.0 Hz"),
        (dict(stands=(good[0], dataclasses.replace(good[0], hole_depth=3230.0))),
         "stands\\[1\\].hole_depth = 3230 m: the stand before ends at 3228 m"),
        (dict(friction=FrictionLaw(0.7, 3197.0, 0.0, 1.5)), "mu_s = 1.05 at 3197.0 m"),
        (dict(stands=(dataclasses.replace(good[0], omega_pickup=0.0),)),
         "stands\\[0\\].omega_pickup = 0.0 rad/s"),
        (dict(stands=consecutive_stands(3990.0, [60 * RPM], [60 * RPM], 0.0)),
         "bit_depth = 4015 m is below the end of the survey"),
        (dict(n_cells=8), "n_cells = 8"),
        (dict(k_t=-0.1), "k_t = -0.1"),
    ]
    for change, message in cases:
        with pytest.raises((ValueError, WellFileError), match=message):
            plan(**change)
    with pytest.raises(ValueError, match="ratio = 0.9"):
        FrictionLaw(0.2, 0.0, 0.0, 0.9)


def test_a_benchmark_plan_draws_from_its_stated_ranges():
    well = read_well_file(J_WELL)
    plan = benchmark_plan(well, seed=5, n_stands=20, k_t_factor=10.0)
    assert plan.true_k_t == pytest.approx(1.3) and len(plan.stands) == 20
    rpm = np.array([(s.omega_startup, s.omega_pickup) for s in plan.stands]) / RPM
    assert rpm.min() >= 50 and rpm.max() <= 120 and np.ptp(rpm) > 40
    assert 1.3 <= plan.friction.ratio <= 1.8 and 5e-5 <= plan.friction.slope <= 3e-4
    assert [s.hole_depth for s in plan.stands] == [3200.0 + 28.0 * k for k in range(20)]
    for s in plan.stands:
        assert 120 <= s.connection <= 240 and 60 <= s.startup <= 180
        assert s.connection == round(s.connection) and s.startup == round(s.startup)
    again = benchmark_plan(well, seed=5, n_stands=20, k_t_factor=10.0)
    assert again == plan


@pytest.mark.parametrize("name", ["deep_vertical", "j_shaped", "horizontal"])
def test_each_well_shows_and_breaks_free_from_rest_at_60_rpm(name, runner, tmp_path):
    """The wells of the benchmarks: `well show` accepts each, and from rest at 60 rpm with the
    file's friction the bit turns faster than omega_c within 15 s (6.2, 10.9, 9.7 s)."""
    path = WELLS / f"{name}.toml"
    r = subprocess.run([sys.executable, "-m", "harness", "well", "show", str(path), "--out",
                        str(tmp_path)], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr
    well = read_well_file(path)
    sv = {**well.simulation_start_values(), "omega_sp": 60 * RPM}
    _, truth = simulate_with_truth(sv, stop_time=60.0, sample_rate=10.0, fmu=runner)
    free = np.flatnonzero(truth.omega_bit > well.omega_c)
    assert free.size and 2.0 < free[0] / 10 < 15.0


def test_the_example_log_is_what_its_script_makes(runner, tmp_path):
    """examples/drilling_log.csv and its truth, made again by examples/make_drilling_log.py's
    plan, are the committed files byte for byte; 84 minutes, six stands, 0.22-0.26."""
    sys.path.insert(0, str(REPO / "examples"))
    try:
        import make_drilling_log as example
    finally:
        sys.path.pop(0)
    log = simulate_log(example.example_plan(), fmu=runner).with_noise(30.0, seed=1)
    csv, truth = write_log_csv(log, tmp_path / "drilling_log.csv")
    committed = REPO / "examples" / "drilling_log.csv"
    assert csv.read_bytes() == committed.read_bytes()
    doc, again = (json.loads(p.read_text()) for p in (truth_path(committed), truth))
    again["plan"]["well_file"] = "wells/j_shaped.toml"  # relative to tmp_path here
    assert doc == again
    assert log.time.size == 84 * 60 * 10 and len(log.truth.plan["stands"]) == 6
    mu_k = [w.mu_k for w in log.windows]
    assert min(mu_k) == pytest.approx(0.22) and max(mu_k) == pytest.approx(0.2603, abs=1e-4)
