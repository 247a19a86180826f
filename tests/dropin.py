"""Shared helpers of the drop-in checks (README "Drop-in checks"): where the independent tools
are, the two FMUs, and one reference input signal for the observer.

A tool that ``.ci/install-tools.sh`` installs is required under CI (``CI=true``): a drop-in
test whose tool is missing there fails, so a missing install step cannot pass as a skip. On a
developer machine without the tool the test is skipped with the install command.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path
from typing import Callable, Mapping

import numpy as np
import pytest

from harness.fmu import FmuRunner, RunOutput, StartValue, default_fmu

ROOT = Path(__file__).resolve().parent.parent
MODELS = ("DrillString", "FrictionObserver")
FMI_SIM_VERSION = "0.7.0"
INSTALL_HINT = "run .ci/install-tools.sh"


def in_ci() -> bool:
    """True when running under CI (``CI`` set to a true value, as ``.ci/run`` is run)."""
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def missing_tool(what: str) -> None:
    """Fail under CI, skip elsewhere: ``what`` is not installed."""
    message = f"{what} is not installed ({INSTALL_HINT})"
    if in_ci():
        pytest.fail(message)
    pytest.skip(message)


def unpack_with_binary(fmu_file: Path | str, binary: str, dest: Path, tool: str) -> Path:
    """Unzip ``fmu_file`` into ``dest`` after checking it holds ``binary`` (e.g.
    ``binaries/win64/DrillString.dll``); fails/skips naming ``tool`` when the build had none."""
    with zipfile.ZipFile(fmu_file) as z:
        if binary not in z.namelist():
            missing_tool(f"{tool} (dist FMU built without {binary})")
        z.extractall(dest)
    return dest


def which(program: str) -> str:
    """Path of ``program`` on PATH or in ``.venv/bin``; fails/skips as :func:`missing_tool`."""
    venv = ROOT / ".venv" / "bin" / program
    if venv.exists():
        return str(venv)
    found = shutil.which(program)
    if found is None:
        missing_tool(program)
    return str(found)


def fmi_sim() -> str:
    """The fmi-sim binary that ``.ci/install-tools.sh`` built into its cache folder."""
    root = os.environ.get(
        "FMI_SIM_ROOT",
        str(Path.home() / ".cache" / "drillstring-friction" / f"fmi-sim-{FMI_SIM_VERSION}"),
    )
    path = Path(root) / "bin" / "fmi-sim"
    if not path.exists():
        missing_tool(f"fmi-sim {FMI_SIM_VERSION} ({path})")
    return str(path)


def wine64() -> str:
    """Debian's 64-bit Wine loader (package wine64; ``wine64`` on PATH elsewhere)."""
    for candidate in (shutil.which("wine64"), "/usr/lib/wine/wine64"):
        if candidate and Path(candidate).exists():
            return candidate
    missing_tool("wine64")
    raise AssertionError("unreachable")


def fmu_path(model: str) -> Path:
    """The built ``dist/<model>.fmu``."""
    return default_fmu(model)


def strip_binaries(src: Path, dst: Path) -> None:
    """Copy the FMU ``src`` to ``dst`` without its ``binaries/`` folder (a source-only FMU)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            if not info.filename.startswith("binaries/"):
                zout.writestr(info, zin.read(info))


def plant_record(stop_time: float = 20.0, step: float = 0.01) -> RunOutput:
    """The reference plant run (DrillString defaults) whose measurements feed the observer."""
    runner = FmuRunner(fmu_path("DrillString"), instance_name="dropin-plant")
    try:
        return runner.run({}, stop_time=stop_time, step=step, outputs=["tau_m", "omega_td"])
    finally:
        runner.close()


def observer_inputs(record: RunOutput, step: float = 0.01) -> Callable[[float], Mapping[str, float]]:
    """Input function for FrictionObserver: the plant's tau_m and omega_td at t."""

    def inputs(t: float) -> Mapping[str, float]:
        k = int(round(t / step))
        return {"tau_m_meas": float(record["tau_m"][k]),
                "omega_td_meas": float(record["omega_td"][k])}

    return inputs


def reference_run(model: str, path: Path, stop_time: float, record: RunOutput | None = None) -> RunOutput:
    """Every output of ``model`` (the FMU at ``path``) over ``stop_time`` at 0.01 s, defaults;
    the observer is fed ``record`` (a :func:`plant_record`)."""
    runner = FmuRunner(path, instance_name=f"dropin-{model}")
    try:
        inputs = observer_inputs(record) if model == "FrictionObserver" else None
        return runner.run({}, stop_time=stop_time, step=0.01, inputs=inputs)
    finally:
        runner.close()


def assert_runs_identical(a: RunOutput, b: RunOutput) -> None:
    """Bit-identical outputs, every variable, every point."""
    assert set(a.values) == set(b.values)
    for name in a.values:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def fmi3_path(model: str) -> Path:
    """The built ``dist/fmi3/<model>.fmu``."""
    return default_fmu(model, fmi_version=3)


def fmu_of(model: str, version: int) -> Path:
    """The built FMU of ``model`` in FMI ``version`` (2 or 3)."""
    return default_fmu(model, fmi_version=version)


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| over the rows of two masters' CSV tables (time first), each output
    column relative to its largest magnitude in ``a``."""
    assert a.shape == b.shape, (a.shape, b.shape)
    assert np.array_equal(a[:, 0], b[:, 0])
    scale = np.maximum(np.abs(a[:, 1:]).max(axis=0), np.finfo(float).tiny)
    return float((np.abs(b[:, 1:] - a[:, 1:]).max(axis=0) / scale).max())


def compile_c(compiler: str, out: Path, sources: list[str], libs: tuple[str, ...] = ("-lm", "-ldl"),
              extra: tuple[str, ...] = ()) -> Path:
    """A test master built with the project's C flags and the FMI headers fmpy ships."""
    import fmpy

    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([compiler, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{headers}",
                    *extra, "-o", str(out), *sources, *libs], check=True)
    return out


def run_master(cmd: list[str], env: dict[str, str] | None = None, timeout: float = 600) -> str:
    """Run a test master; it must exit 0 with its PASS line. Returns its output."""
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    assert proc.returncode == 0 and "PASS:" in proc.stdout, (proc.stdout[-4000:],
                                                            proc.stderr[-2000:])
    return proc.stdout



def run_steps(runner: FmuRunner, start: Mapping[str, StartValue], step: float, n: int,
              outputs: list[str], inputs: Mapping[str, np.ndarray] | None = None
              ) -> dict[str, np.ndarray]:
    """``n`` communication steps of ``step`` of an FMI 2 runner from t = 0, through the
    many-steps path: ``inputs`` maps input names to their n values, set before each step.
    Returns each output at the n + 1 points."""
    runner.start(start)
    data = np.empty((n + 1, len(outputs)))
    names = list(inputs or {})
    u = np.ascontiguousarray(np.column_stack([inputs[k] for k in names]), dtype=float) \
        if inputs and names else None
    runner.step_loop(data, step, [runner.vr(o) for o in outputs],
                     [runner.vr(k) for k in names], u)
    return {o: data[:, j].copy() for j, o in enumerate(outputs)}


class Fmi3Runner:
    """DrillString's FMI 3 build stepped by fmpy's FMU3Slave, for tests that run the same
    check on both FMI versions (:func:`run_steps` is the FMI 2 one): start values by name
    (Float64, Int32, or an Enumeration by its value), the FMU's messages kept in
    ``messages``."""

    def __init__(self, model: str = "DrillString"):
        from fmpy import extract, read_model_description
        from fmpy.fmi3 import FMU3Slave

        self.unzipdir = extract(str(fmi3_path(model)))
        md = read_model_description(self.unzipdir)
        self.variables = {v.name: v for v in md.modelVariables}
        self.messages: list[str] = []
        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmi3")
        self.fmu.instantiate(
            logMessage=lambda env, status, cat, msg: self.messages.append(msg.decode()))

    def close(self) -> None:
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)

    def set(self, values: Mapping[str, float | int]) -> None:
        """Set variables by name: Float64, an Enumeration (Int64, by value) or Int32."""
        for name, value in values.items():
            v = self.variables[name]
            if v.type == "Float64":
                self.fmu.setFloat64([v.valueReference], [float(value)])
            elif v.type == "Enumeration":
                self.fmu.setInt64([v.valueReference], [int(value)])
            else:
                self.fmu.setInt32([v.valueReference], [int(value)])

    def run_steps(self, start: Mapping[str, float | int], step: float, n: int,
                  outputs: list[str], inputs: Mapping[str, np.ndarray] | None = None
                  ) -> dict[str, np.ndarray]:
        """As :func:`run_steps`: reset, start values, initialise, ``n`` steps of ``step``."""
        self.fmu.reset()
        self.set(start)
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()
        vrs = [self.variables[o].valueReference for o in outputs]
        data = np.empty((n + 1, len(vrs)))
        data[0] = self.fmu.getFloat64(vrs)
        for k in range(n):
            self.set({name: values[k] for name, values in (inputs or {}).items()})
            self.fmu.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
            data[k + 1] = self.fmu.getFloat64(vrs)
        return {o: data[:, j].copy() for j, o in enumerate(outputs)}
