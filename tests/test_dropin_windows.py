"""The win64 DLLs run: Windows importers load binaries/win64, so it is run, not only inspected.

tests/c/fmu_driver.c, the importer of the memory checks, is cross-compiled with mingw-w64 and
run under Wine (Debian's wine64) on each FMU's binaries/win64 DLL, and natively on its
binaries/linux64 .so, with the reference run of tests/c/fmu_args.py: every call fmi2OK, no
error logged, every output finite, the FMU state serialised at half time and restored giving
the second half bit for bit, reset and one more second. The two platforms' outputs at every
step then agree to 1e-9 of each output's largest magnitude: the same C, but another compiler,
C runtime and libm, so not bit for bit (measured: 5.5e-14 over DrillString's 120 s of
stick-slip). The resource folder is passed to the DLL as a ``file:///Z:/...`` URI, the form a
Windows importer gives, and DrillString reads its survey from it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

import dropin

sys.path.insert(0, str(dropin.ROOT / "tests" / "c"))
from fmu_args import driver_args  # noqa: E402

#: Largest platform difference allowed, relative to each output's largest magnitude.
RELATIVE_TOLERANCE = 1e-9
HEADERS = Path(fmpy.__file__).parent / "c-code"
DRIVER = dropin.ROOT / "tests" / "c" / "fmu_driver.c"


def windows_path(path: Path) -> str:
    """``path`` as a Windows program under Wine sees it (Wine maps / to drive Z:)."""
    return "Z:" + str(path).replace("/", "\\")


@pytest.fixture(scope="module")
def drivers(tmp_path_factory) -> dict[str, Path]:
    """fmu_driver built natively and for win64, with the flags of the project's C."""
    out = tmp_path_factory.mktemp("drivers")
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{HEADERS}"]
    mingw = dropin.which("x86_64-w64-mingw32-gcc")
    # C99 printf (%zu) from mingw-w64's own stdio rather than msvcrt's
    subprocess.run([mingw, *flags, "-D__USE_MINGW_ANSI_STDIO=1", "-o", str(out / "driver.exe"),
                    str(DRIVER)], check=True)
    subprocess.run([os.environ.get("CC", "cc"), *flags, "-o", str(out / "driver"), str(DRIVER),
                    "-lm", "-ldl"], check=True)
    return {"win64": out / "driver.exe", "linux64": out / "driver"}


@pytest.fixture(scope="module")
def wine_env(tmp_path_factory):
    """Environment of a throw-away Wine prefix (about 700 MB, removed with the test's tmp)."""
    wine = dropin.wine64()
    prefix = tmp_path_factory.mktemp("wineprefix")
    env = dict(os.environ, WINEPREFIX=str(prefix), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")
    yield wine, env
    server = Path(wine).with_name("wineserver")
    if server.exists():
        subprocess.run([str(server), "-k"], env=env, check=False)
    subprocess.run(["rm", "-rf", str(prefix)], check=False)


def run_driver(cmd: list[str], env: dict[str, str] | None = None) -> str:
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0 and "PASS:" in proc.stdout, (proc.stdout[-4000:],
                                                            proc.stderr[-2000:])
    return proc.stdout


def string_vr(model_dir: Path, name: str) -> int:
    md = fmpy.read_model_description(str(model_dir / "modelDescription.xml"))
    return next(v.valueReference for v in md.modelVariables if v.name == name)


CASES = [("DrillString", None), ("DrillString", "WellB.csv"), ("FrictionObserver", None)]


@pytest.mark.parametrize("model,survey", CASES, ids=["DrillString", "DrillString-survey-file",
                                                    "FrictionObserver"])
def test_win64_dll_runs_under_wine_like_linux64(model, survey, drivers, wine_env, tmp_path):
    wine, env = wine_env
    fmu = tmp_path / "fmu"
    with zipfile.ZipFile(dropin.fmu_path(model)) as z:
        if f"binaries/win64/{model}.dll" not in z.namelist():
            dropin.missing_tool("mingw-w64 (dist FMU built without binaries/win64)")
        z.extractall(fmu)
    guid, *rest = driver_args(model)
    options = {}
    for platform in ("linux64", "win64"):
        csv = tmp_path / f"{platform}.csv"
        extra = [] if survey is None else ["--string", f"{string_vr(fmu, 'surveyFile')}={survey}"]
        if platform == "win64":
            cmd = [wine, str(drivers["win64"]), "--csv", windows_path(csv), *extra,
                   windows_path(fmu / "binaries" / "win64" / f"{model}.dll"), guid,
                   "file:///" + windows_path(fmu / "resources").replace("\\", "/"), *rest]
            options[platform] = run_driver(cmd, env)
        else:
            cmd = [str(drivers["linux64"]), "--csv", str(csv), *extra,
                   str(fmu / "binaries" / "linux64" / f"{model}.so"), guid,
                   (fmu / "resources").as_uri(), *rest]
            options[platform] = run_driver(cmd)
    lin = np.loadtxt(tmp_path / "linux64.csv", delimiter=",", ndmin=2)
    win = np.loadtxt(tmp_path / "win64.csv", delimiter=",", ndmin=2)
    stop, step = float(rest[0]), float(rest[1])
    assert lin.shape == win.shape and lin.shape[0] == round(stop / step)
    assert np.array_equal(lin[:, 0], win[:, 0])
    assert np.isfinite(win).all()
    scale = np.maximum(np.abs(lin[:, 1:]).max(axis=0), np.finfo(float).tiny)
    rel = (np.abs(win[:, 1:] - lin[:, 1:]).max(axis=0) / scale).max()
    assert rel <= RELATIVE_TOLERANCE, rel
    if survey is not None:
        # the survey really is read from that folder: without the file there, the DLL refuses
        # to initialise and names the variable and the file
        empty = tmp_path / "empty"
        empty.mkdir()
        proc = subprocess.run([wine, str(drivers["win64"]), *extra,
                               windows_path(fmu / "binaries" / "win64" / f"{model}.dll"), guid,
                               "file:///" + windows_path(empty).replace("\\", "/"), *rest],
                              capture_output=True, text=True, env=env, timeout=300)
        assert proc.returncode == 1, proc.stdout
        assert f"surveyFile: cannot open '{survey}'" in proc.stdout, proc.stdout
        assert "FAIL: fmi2ExitInitializationMode returned 3" in proc.stdout, proc.stdout
