"""Load an FMU once per process and run it many times (fmpy's efficient-loop pattern).

An :class:`FmuRunner` extracts the FMU, reads its model description and instantiates it once;
each :meth:`FmuRunner.run` resets the instance, applies start values, and steps it at a fixed
communication step while recording outputs. Messages the FMU logs are captured, so a rejected
parameter surfaces as an :class:`FmuError` that carries the FMU's own explanation.
"""

from __future__ import annotations

import atexit
import ctypes
import os
import shutil
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.model_description import ModelDescription, ScalarVariable

REPO_ROOT = Path(__file__).resolve().parent.parent
DIST = REPO_ROOT / "dist"
#: The tool name of the FMI 2 model descriptions' annotation that lists the Integers' items
#: (the FMI 2 FMUs declare their enumerations as Integers: fmu_src/gen_md.py).
ITEMS_TOOL = "drillstring-friction"

StartValue = float | int | str | bool
#: Most communication points one run records: 2e7 points of the 7 recorded outputs are about
#: 1.1 GB, what a machine of 8 GB can hold beside a worker per core; a longer run is refused
#: before it starts (split it into several records).
MAX_SAMPLES = 20_000_000


def default_fmu(name: str = "DrillString", fmi_version: int = 2) -> Path:
    """Path of a built FMU: ``dist/<name>.fmu`` (FMI 2, the harness's), or
    ``dist/fmi<version>/<name>.fmu`` when ``fmi_version`` is 3 (``./build.sh`` makes both)."""
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version = {fmi_version}: the FMUs exist as FMI 2 and FMI 3")
    path = DIST / f"{name}.fmu" if fmi_version == 2 else DIST / "fmi3" / f"{name}.fmu"
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: run ./build.sh first")
    return path


def check_samples(n: int, what: str) -> None:
    """Refuse a run of more than :data:`MAX_SAMPLES` communication points (``what`` says
    whose), before anything is allocated."""
    if n > MAX_SAMPLES:
        raise ValueError(f"{what} is {n:.3g} samples; a record holds at most {MAX_SAMPLES:.0e} "
                         f"(about {MAX_SAMPLES * 7 * 8 / 1e9:.1f} GB of outputs): split the run "
                         "into shorter records")


#: Item name -> value of each enumerated variable of an FMU.
EnumerationItems = dict[str, dict[str, int]]


def enumeration_items(fmu: str | os.PathLike, md: ModelDescription | None = None) -> EnumerationItems:
    """Item name -> value of each enumerated variable: an Enumeration's declared items, or an
    FMI 2 Integer's items from ``<VendorAnnotations><Tool name="drillstring-friction">``.

    ``fmu`` is the FMU file or the folder it was extracted to; ``md`` its model description
    (read from ``fmu`` when not given).
    """
    md = md or read_model_description(str(fmu))
    out = {v.name: {i.name: int(i.value) for i in v.declaredType.items}
           for v in md.modelVariables if v.type == "Enumeration"}
    path = Path(fmu)
    if path.is_dir():
        root = ET.parse(path / "modelDescription.xml").getroot()
    else:
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
    for enum in root.iterfind(f"VendorAnnotations/Tool[@name='{ITEMS_TOOL}']/Enumerations/Enumeration"):
        out[enum.get("variable", "")] = {i.get("name", ""): int(i.get("value", "0"))
                                         for i in enum.iter("Item")}
    return out


class FmuError(RuntimeError):
    """An FMI call failed; ``messages`` holds what the FMU logged for it.

    ``steps_done`` is set by the stepping loops (:meth:`FmuRunner.step_loop`): the number of
    communication steps completed (set, step and get all done) before the failing call.
    """

    def __init__(self, call: str, messages: Sequence[str], steps_done: int | None = None):
        self.call = call
        self.messages = list(messages)
        self.steps_done = steps_done
        detail = "; ".join(self.messages) if self.messages else "no message logged"
        super().__init__(f"{call} failed: {detail}")


class FmuFileError(FmuError):
    """An FMU file the harness cannot use: not a readable FMU, another FMI version than 2.0,
    or another model than the job needs (variables missing)."""

    def __init__(self, message: str):
        self.call, self.messages, self.steps_done = "FMU file", [], None
        RuntimeError.__init__(self, message)


class FmiVersionError(FmuFileError):
    """An FMU of an FMI version the harness does not run (it runs FMI 2.0 only)."""

    def __init__(self, path: str | os.PathLike, version: str):
        fmi2 = DIST / "fmi2" / Path(path).name
        super().__init__(
            f"{path} is an FMI {version} FMU; the harness runs FMI 2.0 FMUs only (fmpy's FMI 2 "
            f"co-simulation interface): give the FMI 2.0 build of the same model, e.g. {fmi2}")


def read_fmu_description(path: str | os.PathLike) -> ModelDescription:
    """The model description of an FMU file; :class:`FmuFileError` when it is no readable FMU
    (not a zip, no modelDescription.xml, a broken XML)."""
    try:
        return read_model_description(str(path))
    except Exception as exc:  # fmpy raises what zipfile and lxml raise: all mean "not an FMU"
        raise FmuFileError(f"{path}: not a readable FMU ({type(exc).__name__}: {exc})") from None


def require_variables(md: ModelDescription, path: str | os.PathLike, names: Sequence[str],
                      job: str) -> None:
    """Refuse an FMU whose model description lacks any of ``names`` (:class:`FmuFileError`),
    naming them and the ``job`` that needs them, before it is run."""
    have = {v.name for v in md.modelVariables}
    missing = [n for n in names if n not in have]
    if missing:
        raise FmuFileError(f"{path} (model {md.modelName}) has no {', '.join(missing)}, which "
                           f"{job} needs: give the plant, e.g. {DIST / 'DrillString.fmu'}")


def check_fmi2(md: ModelDescription, path: str | os.PathLike) -> None:
    """Refuse an FMU whose model description is not FMI 2.0 (:class:`FmiVersionError`)."""
    if not str(md.fmiVersion).startswith("2."):
        raise FmiVersionError(path, str(md.fmiVersion))


@dataclass
class LogCapture:
    """Collects the FMU's log messages (status >= warning are always kept)."""

    messages: list[tuple[int, str, str]] = field(default_factory=list)
    echo: bool = False

    def __call__(self, component, instance_name, status, category, message, arg) -> None:
        # Our FMUs log with the format "%s" and the text as its one argument.
        raw = arg if message == b"%s" and arg is not None else message
        text = (raw or b"").decode("utf-8", "replace")
        cat = category.decode("utf-8", "replace")
        self.messages.append((int(status), cat, text))
        if self.echo:
            print(f"[{cat}] {text}")

    def errors_since(self, mark: int) -> list[str]:
        return [m for s, _, m in self.messages[mark:] if s >= 1]


@dataclass
class RunOutput:
    """Outputs recorded at every communication point, starting at t = 0."""

    time: np.ndarray
    values: dict[str, np.ndarray]
    calculated: dict[str, float]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]


InputFunction = Callable[[float], Mapping[str, float]]


@dataclass(frozen=True)
class DirectCalls:
    """An instance's stepping functions as plain ctypes calls, for loops of many thousand steps.

    fmpy's wrappers (``FMU2Slave.doStep``, ``getReal``, ...) cost several microseconds of
    Python per call; these are the same C functions of the FMU's library, looked up by name on
    ``FMU2Slave.dll`` with our own signatures (``dll[name]`` makes a new function object, so
    fmpy's are left as they are). Each returns the fmi2Status as an int.
    """

    component: int
    do_step: Callable[..., int]   # (c, t, h, noSetFMUStatePriorToCurrentPoint)
    get_real: Callable[..., int]  # (c, vr[], nvr, value[])
    set_real: Callable[..., int]  # (c, vr[], nvr, value[])
    #: The project's non-standard many-steps call (fmu_src/fmi/fmu_steps.h), None when the
    #: binary does not export it (an FMU built elsewhere): (c, t0, h, n, in_vr[], k, u[],
    #: out_vr[], m, y[], *done, *failed).
    do_steps: Callable[..., int] | None = None


_REAL_ARRAY_CALL = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                    ctypes.POINTER(ctypes.c_double)]

#: The symbol of the FMUs' optional many-steps extension (fmu_src/fmi/fmu_steps.h).
FAST_PATH_SYMBOL = "drillstringDoSteps"
_DO_STEPS_CALL = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_size_t,
                  ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t, ctypes.POINTER(ctypes.c_double),
                  ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t, ctypes.POINTER(ctypes.c_double),
                  ctypes.POINTER(ctypes.c_size_t), ctypes.POINTER(ctypes.c_int)]

# fmi2CallbackLogger(env, instanceName, status, category, message, ...) with the first
# variadic argument read as a string (register/stack position as for a sixth argument).
_LOGGER_WITH_ARG = ctypes.CFUNCTYPE(
    None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
    ctypes.c_char_p,
)


class FmuRunner:
    """One extracted FMU and one instance of it, reused for every run in this process."""

    def __init__(self, fmu_path: str | os.PathLike, instance_name: str = "instance"):
        self.fmu_path = Path(fmu_path)
        check_fmi2(read_fmu_description(self.fmu_path), self.fmu_path)
        self.unzipdir = extract(str(self.fmu_path))
        self.md: ModelDescription = read_model_description(self.unzipdir)
        self.variables: dict[str, ScalarVariable] = {v.name: v for v in self.md.modelVariables}
        self.items = enumeration_items(self.unzipdir, self.md)
        self.log = LogCapture()
        self._callbacks = fmi2CallbackFunctions()
        # fmpy's logger proxy keeps one global target for all instances, which breaks when
        # several runners live in a process; read the "%s" argument ourselves instead.
        self._logger = _LOGGER_WITH_ARG(self.log)
        self._callbacks.logger = ctypes.cast(self._logger, fmi2CallbackLoggerTYPE)
        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
        libc.free.argtypes = [ctypes.c_void_p]
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(libc.calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(libc.free)
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.fmu.instantiate(callbacks=self._callbacks)
        #: Use the FMU's many-steps extension in :meth:`step_loop` when the binary has it;
        #: False forces the plain fmi2SetReal/fmi2DoStep/fmi2GetReal calls (tests compare).
        self.fast_path = True

    @property
    def guid(self) -> str:
        return self.md.guid

    def close(self) -> None:
        """Free the instance and remove the extracted files."""
        try:
            self.fmu.terminate()
        except Exception:
            pass
        try:
            self.fmu.freeInstance()
        except Exception:
            pass
        shutil.rmtree(self.unzipdir, ignore_errors=True)

    def direct_calls(self) -> DirectCalls:
        """:class:`DirectCalls` of this instance (valid until :meth:`close`)."""
        dll = self.fmu.dll

        def lookup(name: str, argtypes: list[Any]) -> Callable[..., int]:
            fn = dll[name]
            fn.argtypes, fn.restype = argtypes, ctypes.c_int
            return fn

        try:
            do_steps: Callable[..., int] | None = lookup(FAST_PATH_SYMBOL, _DO_STEPS_CALL)
        except AttributeError:  # not one of this project's binaries: the standard calls only
            do_steps = None
        return DirectCalls(
            component=self.fmu.component,
            do_step=lookup("fmi2DoStep", [ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                          ctypes.c_int]),
            get_real=lookup("fmi2GetReal", _REAL_ARRAY_CALL),
            set_real=lookup("fmi2SetReal", _REAL_ARRAY_CALL),
            do_steps=do_steps,
        )

    @property
    def has_fast_path(self) -> bool:
        """True if the loaded binary exports the many-steps extension."""
        return hasattr(self.fmu.dll, FAST_PATH_SYMBOL)

    def _call(self, name: str, fn: Callable[..., object], *args) -> object:
        mark = len(self.log.messages)
        try:
            return fn(*args)
        except FMICallException:
            raise FmuError(name, self.log.errors_since(mark)) from None

    def vr(self, name: str) -> int:
        try:
            return self.variables[name].valueReference
        except KeyError:
            raise KeyError(f"{self.md.modelName} has no variable '{name}'") from None

    def set_values(self, values: Mapping[str, StartValue]) -> None:
        """Set variables by name; enumerated variables accept an item name or its integer."""
        for name, value in values.items():
            var = self.variables.get(name)
            if var is None:
                raise KeyError(f"{self.md.modelName} has no variable '{name}'")
            vr = [var.valueReference]
            if var.type == "Real":
                self._call(f"fmi2SetReal({name})", self.fmu.setReal, vr, [float(value)])
            elif var.type in ("Integer", "Enumeration"):
                if isinstance(value, str) and name in self.items:
                    items = self.items[name]
                    if value not in items:
                        raise ValueError(f"{name}: '{value}' is not one of {sorted(items)}")
                    value = items[value]
                self._call(f"fmi2SetInteger({name})", self.fmu.setInteger, vr, [int(value)])
            elif var.type == "Boolean":
                self._call(f"fmi2SetBoolean({name})", self.fmu.setBoolean, vr, [bool(value)])
            elif var.type == "String":
                self._call(f"fmi2SetString({name})", self.fmu.setString, vr, [str(value)])
            else:  # pragma: no cover
                raise TypeError(f"{name}: unsupported type {var.type}")

    def get_real(self, names: Sequence[str]) -> list[float]:
        return list(self.fmu.getReal([self.vr(n) for n in names]))

    def start(self, start_values: Mapping[str, StartValue] | None = None) -> None:
        """Reset, apply start values, initialise: the instance is at t = 0, ready to step."""
        self._call("fmi2Reset", self.fmu.reset)
        self._call("fmi2SetupExperiment", self.fmu.setupExperiment, None, 0.0)
        self.set_values(start_values or {})
        self._call("fmi2EnterInitializationMode", self.fmu.enterInitializationMode)
        self._call("fmi2ExitInitializationMode", self.fmu.exitInitializationMode)
        self.time = 0.0

    def do_step(self, h: float) -> None:
        self._call("fmi2DoStep", self.fmu.doStep, self.time, h)
        self.time += h

    def calculated_parameters(self) -> dict[str, float]:
        out: dict[str, float] = {}
        for v in self.md.modelVariables:
            if v.causality == "calculatedParameter":
                if v.type == "Real":
                    out[v.name] = float(self.fmu.getReal([v.valueReference])[0])
                elif v.type in ("Integer", "Enumeration"):
                    out[v.name] = int(self.fmu.getInteger([v.valueReference])[0])
        return out

    def parameter_values(self, exclude: Sequence[str] = ()) -> dict[str, StartValue]:
        """Values of all ``causality="parameter"`` variables as the instance holds them now.

        Call after :meth:`start` (or :meth:`run`): these are the values the run used, FMU
        defaults and start values alike. Enumerated variables are given by item name, e.g.
        ``{"normalForceModel": "gravity"}``; units are SI as in the model description.
        """
        groups: dict[str, list[ScalarVariable]] = {}
        for v in self.md.modelVariables:
            if v.causality == "parameter" and v.name not in exclude:
                groups.setdefault(v.type, []).append(v)
        out: dict[str, StartValue] = {}
        getters = {
            "Real": (self.fmu.getReal, float),
            "Integer": (self.fmu.getInteger, int),
            "Enumeration": (self.fmu.getInteger, int),
            "Boolean": (self.fmu.getBoolean, bool),
            "String": (self.fmu.getString, None),
        }
        for vtype, variables in groups.items():
            getter, conv = getters[vtype]
            raw = self._call(f"fmi2Get{vtype}(parameters)", getter, [v.valueReference for v in variables])
            for v, value in zip(variables, raw):
                if vtype == "String":
                    value = value.decode("utf-8") if isinstance(value, bytes) else str(value)
                elif v.name in self.items:
                    names = {code: item for item, code in self.items[v.name].items()}
                    value = names.get(int(value), int(value))
                else:
                    value = conv(value)
                out[v.name] = value
        return out

    def run(
        self,
        start_values: Mapping[str, StartValue] | None = None,
        stop_time: float = 120.0,
        step: float = 0.01,
        outputs: Sequence[str] | None = None,
        inputs: InputFunction | None = None,
    ) -> RunOutput:
        """Run from t = 0 to stop_time with communication step ``step``.

        ``inputs(t)`` returns input values to set before the step that starts at t (held over
        that step). Outputs (default: every Real output) are recorded at t = 0, step, 2*step,
        ...
        """
        if outputs is None:  # every Real output (the recorded arrays are floats)
            outputs = [v.name for v in self.md.modelVariables
                       if v.causality == "output" and v.type == "Real"]
        n = int(round(stop_time / step))
        if n < 1 or abs(n * step - stop_time) > 1e-9 * max(1.0, stop_time):
            raise ValueError(f"stop_time {stop_time} is not a whole number of steps {step}")
        check_samples(n + 1, f"stop_time {stop_time:g} s at a step of {step:g} s")
        self.start(start_values)
        vrs = [self.vr(name) for name in outputs]
        data = np.empty((n + 1, len(vrs)))
        if inputs is None and getattr(self.fmu, "fmiCallLogger", None) is None and vrs:
            self.step_loop(data, step, vrs)
            return self._finish_run(data, n, step, outputs)
        get_real = self.fmu.getReal
        data[0] = get_real(vrs)
        input_vrs: dict[str, int] = {}
        for k in range(n):
            t = k * step
            if inputs is not None:
                values = inputs(t)
                names = list(values)
                for name in names:
                    if name not in input_vrs:
                        input_vrs[name] = self.vr(name)
                self._call(
                    "fmi2SetReal(inputs)",
                    self.fmu.setReal,
                    [input_vrs[x] for x in names],
                    [float(values[x]) for x in names],
                )
            self._call("fmi2DoStep", self.fmu.doStep, t, step)
            data[k + 1] = get_real(vrs)
        return self._finish_run(data, n, step, outputs)

    def _finish_run(self, data: np.ndarray, n: int, step: float, outputs: Sequence[str]) -> RunOutput:
        self.time = n * step
        calc = self.calculated_parameters()
        return RunOutput(
            time=np.arange(n + 1) * step,
            values={name: data[:, j].copy() for j, name in enumerate(outputs)},
            calculated=calc,
        )

    def step_loop(self, data: np.ndarray, step: float, out_vrs: Sequence[int],
                  in_vrs: Sequence[int] = (), u: np.ndarray | None = None,
                  set_call: str = "fmi2SetReal(inputs)", fast: bool | None = None) -> None:
        """Step a started instance from t = 0 and record Real outputs, without fmpy's wrappers.

        Parameters
        ----------
        data : numpy.ndarray
            C-contiguous float64, shape ``(n + 1, len(out_vrs))``: row 0 receives the outputs
            at t = 0, row ``i + 1`` those after step ``i`` (``n`` steps in all).
        step : float
            Communication step [s]; step ``i`` is fmi2DoStep(i*step, step).
        out_vrs : sequence of int
            Value references of the Real outputs, in the columns' order.
        in_vrs : sequence of int
            Value references of Real inputs set before each step (none by default).
        u : numpy.ndarray, optional
            C-contiguous float64, shape ``(n, len(in_vrs))``: row ``i`` is set before step
            ``i``. Required when ``in_vrs`` is not empty.
        set_call : str
            The name a failing set is reported under (:class:`FmuError`'s ``call``).
        fast : bool, optional
            True/False: use/avoid the FMU's many-steps extension; None (default): the
            runner's :attr:`fast_path`. Without the symbol in the binary the plain calls are
            made whatever this says.

        Raises
        ------
        FmuError
            At the first call that returns more than fmi2Warning, with the FMU's messages for
            that step and ``steps_done``: rows ``1 .. steps_done`` of ``data`` are filled.

        Notes
        -----
        Both paths make the same C calls with the same arguments: the extension makes them
        inside the FMU (fmu_src/fmi/fmu_steps.h), the plain path one ctypes call at a time.
        The outputs are therefore identical to the bit, and so are the errors.
        """
        n = data.shape[0] - 1
        m, k = len(out_vrs), len(in_vrs)
        if n < 0 or data.ndim != 2 or data.shape[1] != m or data.dtype != np.float64 \
                or not data.flags.c_contiguous:
            raise ValueError(f"data must be C-contiguous float64 of shape (n + 1, {m})")
        if k > 0:
            if u is None or u.shape != (n, k) or u.dtype != np.float64 \
                    or not u.flags.c_contiguous:
                raise ValueError(f"u must be C-contiguous float64 of shape ({n}, {k})")
        calls = self.direct_calls()
        c, get_real = calls.component, calls.get_real
        out_arr = (ctypes.c_uint * m)(*out_vrs)
        in_arr = (ctypes.c_uint * k)(*in_vrs)
        dptr = ctypes.POINTER(ctypes.c_double)
        cast = ctypes.cast
        base, row = data.ctypes.data, data.strides[0]
        log = self.log.messages
        mark = len(log)
        if get_real(c, out_arr, m, cast(base, dptr)) > 1:
            raise FmuError("fmi2GetReal", self.log.errors_since(mark), steps_done=0)
        names = {1: set_call, 2: "fmi2DoStep", 3: "fmi2GetReal"}
        use_fast = self.fast_path if fast is None else fast
        if use_fast and calls.do_steps is not None:
            done, failed = ctypes.c_size_t(0), ctypes.c_int(0)
            uptr = cast(u.ctypes.data, dptr) if k > 0 and u is not None else None
            mark = len(log)
            status = calls.do_steps(c, 0.0, step, n, in_arr, k, uptr, out_arr, m,
                                    cast(base + row, dptr), ctypes.byref(done),
                                    ctypes.byref(failed))
            # the FMU's time: the steps whose fmi2DoStep succeeded (a failed get follows one)
            self.time = (done.value + (1 if failed.value == 3 else 0)) * step
            if status > 1:
                # The steps before the failing one log no warning (a model's step has no
                # logger), so what was logged since the call is the failing step's, as the
                # plain path's mark at the start of that step collects it.
                raise FmuError(names.get(failed.value, FAST_PATH_SYMBOL),
                               self.log.errors_since(mark), steps_done=done.value)
            return
        do_step, set_real = calls.do_step, calls.set_real
        ubase = u.ctypes.data if k > 0 and u is not None else 0
        ustride = 8 * k
        for i in range(n):
            mark = len(log)
            if k > 0 and set_real(c, in_arr, k, cast(ubase + i * ustride, dptr)) > 1:
                self.time = i * step
                raise FmuError(set_call, self.log.errors_since(mark), steps_done=i)
            if do_step(c, i * step, step, 1) > 1:
                self.time = i * step
                raise FmuError("fmi2DoStep", self.log.errors_since(mark), steps_done=i)
            if m > 0 and get_real(c, out_arr, m, cast(base + (i + 1) * row, dptr)) > 1:
                self.time = (i + 1) * step
                raise FmuError("fmi2GetReal", self.log.errors_since(mark), steps_done=i)
        self.time = n * step


_RUNNERS: dict[tuple[str, int], FmuRunner] = {}


def get_runner(fmu_path: str | os.PathLike | None = None) -> FmuRunner:
    """The process's runner for this FMU, created on first use (load once, reuse)."""
    path = Path(fmu_path) if fmu_path is not None else default_fmu()
    key = (str(path.resolve()), os.getpid())
    runner = _RUNNERS.get(key)
    if runner is None:
        runner = FmuRunner(path)
        _RUNNERS[key] = runner
    return runner


def discard_runner(fmu_path: str | os.PathLike | None = None) -> None:
    """Close and forget this process's cached runner (the next :func:`get_runner` makes a new one).

    Use after an FMU error that may leave the instance unusable (fmi2Fatal).
    """
    path = Path(fmu_path) if fmu_path is not None else default_fmu()
    runner = _RUNNERS.pop((str(path.resolve()), os.getpid()), None)
    if runner is not None:
        runner.close()


@atexit.register
def _close_runners() -> None:
    """Free cached instances and their extracted files when the process exits."""
    for key in [k for k in _RUNNERS if k[1] == os.getpid()]:
        try:
            _RUNNERS.pop(key).close()
        except Exception:
            pass
