"""Survey input: the CSV of the resources folder reproduces the built-in default exactly."""

from __future__ import annotations

import numpy as np

OUTS = ["tau_m", "omega_bit", "tau_surface"]


def test_resource_csv_equals_builtin(runner):
    builtin = runner.run({}, stop_time=20.0, outputs=OUTS)
    csv = runner.run({"surveyFile": "WellB.csv"}, stop_time=20.0, outputs=OUTS)  # in resources/
    for name in OUTS:
        np.testing.assert_array_equal(builtin[name], csv[name])


def test_survey_file_changes_the_normal_force(runner, tmp_path):
    vertical = tmp_path / "vertical.csv"
    vertical.write_text("# vertical well\n0,0,0\n4000,0,0\n")
    res = runner.run({"surveyFile": str(vertical)}, stop_time=20.0, outputs=["tau_surface", "stuck_fraction"])
    # gravity model, vertical hole: no side force, so only damping and inertia load the string
    assert res["stuck_fraction"][-1] == 0.0
    assert abs(res["tau_surface"][-500:].mean()) < 2000.0
