"""The estimator contract, over every method of :data:`estimators.methods.METHODS`.

A method is covered by being listed: each test here is parametrised over the list. The
contract (estimators/base.py): a record the method cannot use raises EstimationError naming
the real cause (a NaN with its time, a gap with where, time going back, a missing parameter
by name, a record too short with the minimum, a well outside those it was trained on); on a
usable record every returned parameter has a finite 90% interval holding its value, every
parameter the method estimates but does not return has a reason, and nothing it does not
estimate is returned. ``test_the_contract_catches_a_number_without_an_interval`` adds a
throwaway method to the list that breaks the contract and shows the suite failing for it.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

import harness
import estimators.methods as methods_module
from estimators import EstimationError, FrictionEstimate
from estimators.base import PARAMETERS
from estimators.methods import METHODS, Method
from harness.simulation import simulate_with_truth
from workflows.cases import case as paper_case



def estimate(record: Any, config: Any = None) -> FrictionEstimate:
    """A throwaway method that breaks the contract: the RDF's mu_k with its interval dropped
    after the fact (FrictionEstimate's own check has passed by then)."""
    est = methods_module.method("rdf").run(record)
    est.intervals.pop("mu_k")
    est.method = "throwaway"
    return est


THROWAWAY = Method("throwaway", "throwaway", "returns mu_k without an interval", __name__,
                   "RdfConfig", ("mu_k",), "short",
                   min_duration="estimators.rdf.estimator:min_duration")
RdfConfig = methods_module.method("rdf").config_class
if os.environ.get("CONTRACT_THROWAWAY"):  # test_the_suite_fails_for_a_method_that_breaks_it
    methods_module.METHODS += (THROWAWAY,)
    methods_module.BY_NAME["throwaway"] = THROWAWAY
NAMES = [m.name for m in methods_module.METHODS]


@pytest.fixture(scope="module")
def records() -> dict[str, Any]:
    """Case 1 at 10 dB: the long record (600 s from rest) and its first 120 s."""
    clean = simulate_with_truth(paper_case("1").start_values, 600.0)[0]
    long = harness.add_noise(clean, 10.0, 0)
    return {"long": long, "short": long.head(120.0, measured=True)}


def record_for(m: Method, records: dict[str, Any]) -> Any:
    return records[m.record]


def check_contract(m: Method, est: FrictionEstimate) -> None:
    """What every estimate of ``m`` must satisfy (independent of FrictionEstimate's own
    checks, which a method could bypass)."""
    assert est.method == m.name, (m.name, est.method)
    for p in PARAMETERS:
        value = getattr(est, p)
        if p not in m.returns:
            assert value is None and p not in est.intervals, (m.name, p, value)
            continue
        if value is None:
            assert p not in est.intervals, (m.name, p)
            assert est.reasons.get(p), f"{m.name}: {p} is None without a reason"
            continue
        assert math.isfinite(value), (m.name, p, value)
        assert p in est.intervals, f"{m.name}: {p} = {value} has no interval"
        lo, hi = est.intervals[p]
        assert math.isfinite(lo) and math.isfinite(hi) and lo <= value <= hi, (m.name, p, lo,
                                                                                value, hi)
        assert p not in est.reasons, (m.name, p, est.reasons[p])
    assert est.level == 0.9


def refusal(m: Method, record: Any) -> str:
    with pytest.raises(EstimationError) as err:
        m.run(record)
    msg = str(err.value)
    assert "\n" not in msg, msg
    return msg


@pytest.mark.parametrize("name", NAMES)
def test_a_usable_record_gives_intervals_and_reasons(records, name):
    m = methods_module.method(name)
    check_contract(m, m.run(record_for(m, records)))


@pytest.mark.parametrize("name", NAMES)
def test_a_nan_is_named_with_its_time(records, name):
    m = methods_module.method(name)
    rec = record_for(m, records)
    chans = {c: rec.channel(c).copy() for c in ("tau_m", "omega_td", "tau_surface")}
    for c, k in (("tau_m", 5321), ("omega_td", 777), ("tau_surface", 4321)):
        chans[c][k] = np.nan
    msg = refusal(m, replace(rec, **chans))
    assert "non-finite sample(s) (NaN) at t = " in msg, msg
    assert any(f"{c} has 1 non-finite" in msg for c in chans), msg


@pytest.mark.parametrize("name", NAMES)
def test_a_time_gap_is_named_with_where(records, name):
    m = methods_module.method(name)
    rec = record_for(m, records)
    t = rec.time.copy()
    t[4001:] += 2.5  # 2.5 s missing after t = 40 s
    msg = refusal(m, replace(rec, time=t))
    assert "the time jumps by 2.51 s from t = 40 s to 42.51 s (samples 4000-4001): a gap" in msg


@pytest.mark.parametrize("name", NAMES)
def test_time_going_back_is_named(records, name):
    m = methods_module.method(name)
    rec = record_for(m, records)
    t = rec.time.copy()
    t[300], t[301] = t[301], t[300]
    assert "time goes back or stands still from t = 3.01 s" in refusal(m, replace(rec, time=t))


@pytest.mark.parametrize("name", NAMES)
def test_missing_metadata_is_named_never_filled_in(records, name):
    """No estimator fills in Well B's defaults for a parameter the record lacks."""
    m = methods_module.method(name)
    rec = record_for(m, records)
    params = {k: v for k, v in rec.parameters.items() if k != "bitDepth"}
    msg = refusal(m, replace(rec, parameters=params, start_values={}))
    assert "the record has no bitDepth:" in msg and "never assume default values" in msg, msg


@pytest.mark.parametrize("name", NAMES)
def test_too_short_names_the_minimum(records, name):
    m = methods_module.method(name)
    msg = refusal(m, record_for(m, records).head(2.0, measured=True))
    assert "needs at least" in msg and " s" in msg, msg


def _torques(rec: Any, f: Any) -> dict[str, Any]:
    """Both torque channels through ``f``."""
    return {"tau_m": f(rec.tau_m), "tau_surface": f(rec.tau_surface)}


#: Records that cannot be friction on their string (issue 28), each made from the usable one,
#: and what the refusal must name.
IMPOSSIBLE = {
    "all-zero torque": (lambda r: replace(r, **_torques(r, np.zeros_like)),
                        "does not move (flat): every sample is 0 N.m"),
    "torque 738x too small (kN.m read as ft*lbf)": (
        lambda r: replace(r, **_torques(r, lambda x: x / 737.56)),
        "of this string's own damping torque"),
    "torque 1000x too large (N.m read as kN.m)": (
        lambda r: replace(r, **_torques(r, lambda x: x * 1000.0)),
        "times what a friction factor of 1 gives on this string"),
    "flat RPM beside stick-slip torque": (
        lambda r: replace(r, omega_td=np.full_like(r.omega_td, 2 * np.pi)),
        "omega_td does not move (flat): every sample is 6.28319 rad/s"),
    "negated torque": (lambda r: replace(r, **_torques(r, np.negative)),
                       "while the string turns forwards"),
    "negated speed": (lambda r: replace(r, omega_td=-r.omega_td),
                      "the string does not turn forwards"),
    "speed and motor torque swapped": (
        lambda r: replace(r, omega_td=r.tau_m.copy(), tau_m=r.omega_td.copy(),
                          tau_surface=r.omega_td.copy()),
        "beyond the model's 1000 rad/s: not a top-drive speed"),
    "0.05 Hz (time in ms read as s)": (
        lambda r: replace(r, time=r.time * 2000.0, sample_rate=r.sample_rate / 2000.0),
        "lowest torsional mode (stick-slip is no faster) is at 1/(4T)"),
}


@pytest.mark.parametrize("situation", sorted(IMPOSSIBLE))
@pytest.mark.parametrize("name", NAMES)
def test_a_record_that_cannot_be_friction_is_refused_naming_why(records, name, situation):
    """Every method refuses a record that is impossible on its own string (checked against
    the well's damping torque, its Coulomb integral, its lowest torsional mode and the model's
    speed range: estimators/checks.py), naming that, never as noise."""
    m = methods_module.method(name)
    make, fragment = IMPOSSIBLE[situation]
    msg = refusal(m, make(record_for(m, records)))
    assert fragment in msg and "noise" not in msg, msg


@pytest.mark.parametrize("name", NAMES)
def test_the_minimum_duration_is_what_the_method_refuses_below(records, name):
    """A method's descriptor gives its shortest record (Method.minimum_duration on the
    record's well and rate); a record a little shorter is refused naming that minimum."""
    from harness.well import Well

    m = methods_module.method(name)
    rec = record_for(m, records)
    need = m.minimum_duration(Well.from_record(rec), rec.sample_rate)
    assert 0 < need < rec.duration
    msg = refusal(m, rec.head(max(need - 1.0, 0.5), measured=True))
    assert "needs at least" in msg, msg


@pytest.mark.parametrize("name", [m.name for m in METHODS if m.domain])
def test_a_well_outside_the_domain_is_refused(records, name):
    """A method trained on wells (its descriptor's ``domain``) refuses a record of a well
    outside them: here the same string with a drill pipe of shear modulus 40 GPa (an
    aluminium-like pipe: neither Well B's steel nor inside the prior of wells' 60-81 GPa)."""
    m = methods_module.method(name)
    rec = record_for(m, records)
    softer = replace(rec, parameters={**rec.parameters, "pipe.G": 40e9},
                     start_values={**rec.start_values, "pipe.G": 40e9})
    assert "trained on" in refusal(m, softer)


def test_every_method_is_described():
    """The list's own facts hold: each method's module and config load, its defaults build,
    and its estimate takes (record, config)."""
    import inspect

    for m in METHODS:
        cfg = m.config()
        assert type(cfg).__name__ == m.config_type
        params = list(inspect.signature(m.estimate).parameters)
        assert params[:2] in (["record", "config"],), (m.name, params)
        assert set(m.returns) <= set(PARAMETERS) and m.returns
        assert m.record in ("long", "short")


# ---- a method that breaks the contract is caught --------------------------------------------
def test_the_suite_fails_for_a_method_that_breaks_it(records):
    """The throwaway method listed (in a child pytest): its usable-record case fails, naming
    the number without an interval; the same suite passes for the method it was made from."""
    r = subprocess.run([sys.executable, "-m", "pytest", __file__, "-q", "-p", "no:cacheprovider",
                        "-k", "usable_record and (throwaway or rdf)"],
                       capture_output=True, text=True, timeout=600,
                       env={**os.environ, "CONTRACT_THROWAWAY": "1"})
    assert r.returncode == 1, r.stdout[-2000:]
    assert "1 failed, 1 passed" in r.stdout, r.stdout[-2000:]
    assert "test_a_usable_record_gives_intervals_and_reasons[throwaway]" in r.stdout
    assert "throwaway: mu_k = " in r.stdout and "has no interval" in r.stdout, r.stdout[-2000:]
    # in this process the throwaway is not listed
    assert "throwaway" not in [m.name for m in METHODS]
