"""Survey input: the CSV of the resources folder reproduces the built-in default exactly."""

from __future__ import annotations

import numpy as np
import pytest

from reference import RPM, reference_string, steady_surface_torque

OUTS = ["tau_m", "omega_bit", "tau_surface"]


def test_resource_csv_equals_builtin(runner):
    builtin = runner.run({}, stop_time=20.0, outputs=OUTS)
    csv = runner.run({"surveyFile": "WellB.csv"}, stop_time=20.0, outputs=OUTS)  # in resources/
    for name in OUTS:
        np.testing.assert_array_equal(builtin[name], csv[name])


def test_survey_file_changes_the_normal_force(runner, tmp_path):
    vertical = tmp_path / "vertical.csv"
    vertical.write_text("# vertical well\n0,0,0\n4000,0,0\n")
    res = runner.run({"surveyFile": str(vertical)}, stop_time=120.0,
                     outputs=["tau_surface", "stuck_fraction"])
    # gravity model, vertical hole: no side force, so in steady rotation at 60 rpm the surface
    # torque is the damping torque alone, int k_t*rho*J*omega ds (tests/reference.py, mu_k 0);
    # the start-up oscillation has died out over the last 40 s
    assert res["stuck_fraction"][-1] == 0.0
    damping_only = steady_surface_torque(reference_string(), 0.0, 60 * RPM, 0.1)
    assert res["tau_surface"][-4000:].mean() == pytest.approx(damping_only, rel=0.01)


# ---- one survey reader: the FMU's and the harness's give the same verdict (issue 28) ---------
from hostile import BINARY, PLAIN, SURVEYS  # noqa: E402

from harness.fmu import FmuError  # noqa: E402
from harness.survey_file import SurveyFileError, read_survey  # noqa: E402


def _fmu_verdict(runner, path) -> str:
    """What DrillString.fmu says of a survey file: "ok", or its surveyFile message."""
    try:
        runner.start({"surveyFile": str(path), "nCells": 100})
    except FmuError as exc:
        return "; ".join(m for m in exc.messages if m.startswith("surveyFile")) or str(exc)
    return "ok"


def _python_verdict(path) -> str:
    try:
        read_survey(path)
    except SurveyFileError as exc:
        return str(exc)
    return "ok"


@pytest.mark.parametrize("name", sorted(SURVEYS))
def test_both_readers_give_the_same_verdict(runner, tmp_path, name):
    """Every hostile survey: the C reader in DrillString.fmu and harness.survey_file refuse it
    with the same message word for word (naming the line and the rule), or both read it; a
    legitimate variant (BOM, CRLF, semicolons, tabs, no header, units in words) reads to the
    same stations as the plain file."""
    data, fragment = SURVEYS[name]
    path = tmp_path / "survey.csv"
    path.write_bytes(data)
    python, fmu = _python_verdict(path), _fmu_verdict(runner, path)
    if fragment is None:
        assert python == fmu == "ok", (python, fmu)
        plain = tmp_path / "plain.csv"
        plain.write_bytes(PLAIN)
        assert read_survey(path) == read_survey(plain)
        return
    assert fragment in python, python
    assert python.startswith(f"surveyFile: '{path}'"), python
    if name in BINARY:
        assert fmu.startswith(f"surveyFile: '{path}'"), fmu
    else:
        assert fmu == python


def test_the_limits_are_the_fmus_own():
    """The C reader is built with harness/survey_file.py's limits (build/gen/survey_limits.h
    is generated from it), so a change there reaches both readers."""
    from pathlib import Path

    from harness import survey_file

    generated = Path(__file__).resolve().parent.parent / "build" / "gen" / "survey_limits.h"
    assert generated.read_text() == survey_file.c_header()
    assert "#define DS_SURVEY_INC_MAX 180.0" in generated.read_text()
