"""Fuzzer of one FMU's FMI 2.0 interface, run as a separate process by tests/test_fuzz.py so
that a crash is a test failure, not a dead pytest.

    python tests/fuzz_worker.py MODEL FMU SEED SEQUENCES JOURNAL

Each sequence is a random mix of legal and illegal calls on one instance: every setter with
random and hostile values (NaN, +-Inf, huge, tiny, negative, just outside the XML limits, every
variable including the computed ones, wrong types, NULL arrays), survey files that are empty,
unreadable (a folder), binary, non-numeric, non-finite or too long, calls in the wrong state,
steps of any size and at the wrong time, FMU states taken, restored, serialised, truncated and
corrupted. The variables come from the XML, so a parameter added on main is fuzzed too.

After every call: a call that returned fmi2Error must have logged an error message, and every
Real output read back must be finite. Each call is written to JOURNAL (flushed) before it is
made, so the last line after a crash is the call that crashed. Prints one JSON summary line;
exits 1 if a property failed.
"""

from __future__ import annotations

import ctypes
import json
import math
import random
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, TextIO

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fmpy.model_description import ScalarVariable  # noqa: E402

from harness.fmu import FmuRunner  # noqa: E402

OK, WARNING, ERROR = 0, 1, 3
VR_T = ctypes.c_uint
STATE_T = ctypes.c_void_p
MAX_WORK = 4.0e7  # node updates per sequence, so that a legal but fine grid stays cheap


@dataclass
class Stats:
    """What the fuzzer did and what it found."""

    sequences: int = 0
    calls: int = 0
    rejected: int = 0
    steps: int = 0
    initialised: int = 0
    outputs_read: int = 0
    failures: list[str] = field(default_factory=list)


class Fuzzer:
    """Random FMI call sequences on one instance of ``fmu``."""

    def __init__(self, fmu: str, seed: int, journal: TextIO, files: Path):
        self.rng = random.Random(seed)
        self.journal = journal
        self.runner = FmuRunner(fmu, instance_name="fuzz")
        self.f = self.runner.fmu._functions
        self.c = self.runner.fmu.component
        self.stats = Stats()
        self.vars = self.runner.md.modelVariables
        self.by_type: dict[str, list[ScalarVariable]] = {}
        for v in self.vars:
            key = "Integer" if v.type == "Enumeration" else v.type
            self.by_type.setdefault(key, []).append(v)
        self.outputs = [v.valueReference for v in self.vars
                        if v.causality == "output" and v.type == "Real"]
        self.params = [v for v in self.vars if v.causality in ("parameter", "input")]
        self.survey_files = self._survey_files(files)
        self.states: list[int] = []
        self.blobs: list[bytes] = []
        self.time = 0.0
        self.work = 0.0
        self.cost_per_second = 0.0  # node updates per simulated second, once initialised

    # ----------------------------------------------------------------- values

    def _survey_files(self, d: Path) -> list[bytes]:
        """Survey paths: good, missing, a folder, and malformed contents."""
        d.mkdir(parents=True, exist_ok=True)
        contents = {
            "empty.csv": b"",
            "binary.csv": bytes(range(256)) * 8,
            "nan.csv": b"0,0,0\n1000,nan,0\n3000,inf,0\n",
            "text.csv": b"md,inc,azi\n0,zero,0\n",
            "huge.csv": b"0,0,0\n1e308,45,0\n",
            "negative.csv": b"0,0,0\n-100,10,0\n3000,20,0\n",
            "longline.csv": b"0,0,0," + b"9" * 100000 + b"\n",
            "good.csv": b"0,0,0\n300,0,0\n700,40,0\n1250,40,0\n1325,45,0\n3000,45,0\n",
        }
        paths = []
        for name, data in contents.items():
            (d / name).write_bytes(data)
            paths.append(str(d / name).encode())
        (d / "folder.csv").mkdir(exist_ok=True)
        return paths + [str(d / "folder.csv").encode(), b"/nonexistent/x.csv", b"", b"WellB.csv",
                        b"\xff\xfe\x00bad", b"x" * 5000, b"../../../../etc/passwd"]

    def real_value(self, v: ScalarVariable, hostile: bool = True) -> float:
        """A hostile value (non-finite, extreme, at and past the XML limits) or, with
        ``hostile`` False or by chance, one near the start value or inside the limits."""
        lo = float(v.min) if v.min is not None else -1e300
        hi = float(v.max) if v.max is not None else 1e300
        start = float(v.start) if v.start is not None else 0.0
        pick = self.rng.random() if hostile else 0.4 + 0.6 * self.rng.random()
        if pick < 0.25:
            return self.rng.choice([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0,
                                    0.0, -1.0, 1e30, -1e30, 1e-300])
        if pick < 0.4:
            return self.rng.choice([lo, hi, math.nextafter(lo, -math.inf),
                                    math.nextafter(hi, math.inf), lo - 1.0, hi + 1.0])
        if pick < 0.7:
            return start * self.rng.choice([0.5, 0.9, 1.0, 1.0, 1.1, 2.0])
        a, b = max(lo, -1e6), min(hi, 1e6)
        return self.rng.uniform(a, b) if a < b else start

    def int_value(self, v: ScalarVariable, hostile: bool = True) -> int:
        """As :meth:`real_value` for Integer and Enumeration variables."""
        lo = int(v.min) if v.min is not None else -(2**31)
        hi = int(v.max) if v.max is not None else 2**31 - 1
        if v.type == "Enumeration" and v.declaredType is not None:
            values = [int(i.value) for i in v.declaredType.items]
            lo, hi = min(values), max(values)
        start = int(v.start) if v.start is not None else 0
        pick = self.rng.random() if hostile else 0.3 + 0.7 * self.rng.random()
        if pick < 0.3:
            return self.rng.choice([-(2**31), 2**31 - 1, -1, 0, lo - 1, hi + 1, lo, hi])
        if pick < 0.6:
            return start
        # legal grids are drawn small (the largest is in the hostile set above)
        return self.rng.randint(lo, min(hi, max(lo, 4 * max(start, 1))))

    # ----------------------------------------------------------------- calls

    def call(self, what: str, fn: Callable[[], int]) -> int:
        """Journal, call, check that a rejection was explained."""
        self.journal.write(what + "\n")
        self.journal.flush()
        mark = len(self.runner.log.messages)
        status = int(fn())
        self.stats.calls += 1
        if status >= ERROR:
            self.stats.rejected += 1
            if not self.runner.log.errors_since(mark):
                self.stats.failures.append(f"{what}: status {status} without a logged message")
        return status

    def set_real(self, hostile: bool = True) -> None:
        inputs = [v for v in self.by_type["Real"] if v.causality == "input"]
        if hostile and inputs and self.rng.random() < 0.3:  # inputs matter while stepping
            v = self.rng.choice(inputs)
        else:
            v = self.rng.choice(self.by_type["Real"] if hostile else self.params_of("Real"))
        x = self.real_value(v, hostile)
        self.call(f"fmi2SetReal {v.name} = {x!r}", lambda: self.f["fmi2SetReal"](
            self.c, (VR_T * 1)(v.valueReference), 1, (ctypes.c_double * 1)(x)))

    def set_integer(self, hostile: bool = True) -> None:
        v = self.rng.choice(self.by_type["Integer"] if hostile else self.params_of("Integer"))
        x = self.int_value(v, hostile)
        self.call(f"fmi2SetInteger {v.name} = {x}", lambda: self.f["fmi2SetInteger"](
            self.c, (VR_T * 1)(v.valueReference), 1, (ctypes.c_int * 1)(x)))

    def params_of(self, vtype: str) -> list[ScalarVariable]:
        """The parameters and inputs of a type (Enumeration counted as Integer)."""
        return [v for v in self.by_type[vtype] if v.causality in ("parameter", "input")]

    def set_string(self, hostile: bool = True) -> None:
        strings = self.by_type.get("String", [])
        if not strings:
            return
        v = self.rng.choice(strings)
        s = self.rng.choice(self.survey_files if hostile or self.rng.random() < 0.3
                            else [b"", b"WellB.csv"])
        self.call(f"fmi2SetString {v.name} = {s[:80]!r}", lambda: self.f["fmi2SetString"](
            self.c, (VR_T * 1)(v.valueReference), 1, (ctypes.c_char_p * 1)(s)))

    def set_wrong(self) -> None:
        """Wrong type, unknown value reference, NULL arrays, a computed variable."""
        v = self.rng.choice(self.vars)
        kind = self.rng.randrange(4)
        if kind == 0:
            self.call(f"fmi2SetBoolean {v.name}", lambda: self.f["fmi2SetBoolean"](
                self.c, (VR_T * 1)(v.valueReference), 1, (ctypes.c_int * 1)(1)))
        elif kind == 1:
            vr = self.rng.choice([2**32 - 1, 99999, 0])
            self.call(f"fmi2GetReal vr {vr}", lambda: self.f["fmi2GetReal"](
                self.c, (VR_T * 1)(vr), 1, (ctypes.c_double * 1)()))
        elif kind == 2:
            self.call("fmi2SetReal NULL arrays", lambda: self.f["fmi2SetReal"](
                self.c, None, 3, None))
        else:
            self.call(f"fmi2SetInteger {v.name} (any type)", lambda: self.f["fmi2SetInteger"](
                self.c, (VR_T * 1)(v.valueReference), 1, (ctypes.c_int * 1)(7)))

    def life_cycle(self) -> None:
        op = self.rng.choice(["reset", "setup", "enter", "exit", "terminate", "status"])
        if op == "reset":
            if self.call("fmi2Reset", lambda: self.f["fmi2Reset"](self.c)) == OK:
                self.time, self.cost_per_second = 0.0, 0.0
        elif op == "setup":
            self.call("fmi2SetupExperiment", lambda: self.f["fmi2SetupExperiment"](
                self.c, 0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0, ctypes.c_double(0.0)))
        elif op == "enter":
            self.call("fmi2EnterInitializationMode",
                      lambda: self.f["fmi2EnterInitializationMode"](self.c))
        elif op == "exit":
            if self.call("fmi2ExitInitializationMode",
                         lambda: self.f["fmi2ExitInitializationMode"](self.c)) == OK:
                self.time = 0.0
                self.cost_per_second = self._cost()
        elif op == "terminate":
            self.call("fmi2Terminate", lambda: self.f["fmi2Terminate"](self.c))
        else:
            value = ctypes.c_double()
            self.call("fmi2GetRealStatus", lambda: self.f["fmi2GetRealStatus"](
                self.c, self.rng.randrange(5), ctypes.byref(value)))

    def _cost(self) -> float:
        """Node updates per simulated second of the initialised grid (nNodes/solverStep when
        the model reports them), for the work budget."""
        names = {v.name: v for v in self.vars}
        if "nNodes" not in names or "solverStep" not in names:
            return 1e6
        n = (ctypes.c_int * 1)()
        dt = (ctypes.c_double * 1)()
        self.f["fmi2GetInteger"](self.c, (VR_T * 1)(names["nNodes"].valueReference), 1, n)
        self.f["fmi2GetReal"](self.c, (VR_T * 1)(names["solverStep"].valueReference), 1, dt)
        return 4.0 * n[0] / dt[0] if dt[0] > 0 else 1e12

    def do_step(self, legal: bool = False) -> None:
        pick = 0.6 * self.rng.random() if legal else self.rng.random()
        t = self.time
        if pick < 0.6:
            h = self.rng.choice([0.01, 0.0037, 0.05, 0.1, 1e-7, 0.25])
        elif pick < 0.8:
            h = self.rng.choice([0.0, -0.01, math.nan, math.inf, 1e7, -1e-300])
        else:
            h, t = 0.01, self.rng.choice([t + 1.0, t - 0.01, math.nan, -1.0])
        if h > 0 and math.isfinite(h) and self.cost_per_second * (self.work + h) > MAX_WORK:
            return  # a legal step too long for the budget of this grid
        status = self.call(f"fmi2DoStep t={t!r} h={h!r}", lambda: self.f["fmi2DoStep"](
            self.c, ctypes.c_double(t), ctypes.c_double(h), 1))
        if status == OK:
            self.time += h
            self.work += h
            self.stats.steps += 1
        self.read_outputs()

    def read_outputs(self) -> None:
        n = len(self.outputs)
        values = (ctypes.c_double * n)()
        if self.f["fmi2GetReal"](self.c, (VR_T * n)(*self.outputs), n, values) != OK:
            return
        self.stats.outputs_read += n
        bad = [(vr, x) for vr, x in zip(self.outputs, values) if not math.isfinite(x)]
        if bad:
            self.stats.failures.append(f"non-finite outputs {bad} at t = {self.time}")

    def fmu_state(self) -> None:
        op = self.rng.randrange(6)
        if op == 0 or not self.states:
            state = STATE_T()
            if self.call("fmi2GetFMUstate", lambda: self.f["fmi2GetFMUstate"](
                    self.c, ctypes.byref(state))) == OK:
                self.states.append(state.value)
                size = ctypes.c_size_t()
                self.f["fmi2SerializedFMUstateSize"](self.c, STATE_T(state.value), ctypes.byref(size))
                buf = (ctypes.c_char * size.value)()
                if self.f["fmi2SerializeFMUstate"](self.c, STATE_T(state.value), buf, size) == OK:
                    self.blobs.append(bytes(buf))
        elif op == 1:
            s = self.rng.choice(self.states)
            if self.call("fmi2SetFMUstate", lambda: self.f["fmi2SetFMUstate"](
                    self.c, STATE_T(s))) == OK:
                t = ctypes.c_double()
                self.f["fmi2GetRealStatus"](self.c, 2, ctypes.byref(t))  # fmi2LastSuccessfulTime
                self.time = t.value
                self.read_outputs()
        elif op == 2:
            s = self.states.pop(self.rng.randrange(len(self.states)))
            self.call("fmi2FreeFMUstate", lambda: self.f["fmi2FreeFMUstate"](
                self.c, ctypes.byref(STATE_T(s))))
        elif op in (3, 4) and self.blobs:
            blob = bytearray(self.rng.choice(self.blobs))
            how = self.rng.randrange(4)
            if how == 0:
                blob = blob[: self.rng.randrange(len(blob))]
            elif how == 1:
                blob[self.rng.randrange(len(blob))] ^= 1 << self.rng.randrange(8)
            elif how == 2:
                blob = bytearray(self.rng.randbytes(len(blob)))
            self._deserialize(bytes(blob), how)
        else:
            self.call("fmi2GetFMUstate NULL", lambda: self.f["fmi2GetFMUstate"](self.c, None))

    def _deserialize(self, blob: bytes, how: int) -> None:
        state = STATE_T()
        buf = (ctypes.c_char * max(len(blob), 1)).from_buffer_copy(blob or b"\0")
        status = self.call(f"fmi2DeSerializeFMUstate ({len(blob)} bytes, mutation {how})",
                           lambda: self.f["fmi2DeSerializeFMUstate"](
                               self.c, buf, len(blob), ctypes.byref(state)))
        if how != 3 and status == OK:
            self.stats.failures.append(f"a mutated state (mutation {how}) was accepted")
        if status == OK:
            self.states.append(state.value)

    # ----------------------------------------------------------------- sequences

    def sequence(self) -> None:
        """A legal start (often) followed by random calls."""
        self.work = 0.0
        if self.rng.random() < 0.7:
            self.call("fmi2Reset", lambda: self.f["fmi2Reset"](self.c))
            self.time, self.cost_per_second = 0.0, 0.0
            for _ in range(self.rng.randrange(4)):
                self.rng.choice([self.set_real, self.set_integer, self.set_string])(
                    hostile=self.rng.random() < 0.3)
            self.call("fmi2EnterInitializationMode",
                      lambda: self.f["fmi2EnterInitializationMode"](self.c))
            if self.call("fmi2ExitInitializationMode",
                         lambda: self.f["fmi2ExitInitializationMode"](self.c)) == OK:
                self.cost_per_second = self._cost()
                self.stats.initialised += 1
            self.read_outputs()
        ops = [self.set_real] * 4 + [self.set_integer, self.set_string, self.set_wrong,
                                     self.life_cycle, self.fmu_state] + [self.do_step] * 4
        for _ in range(self.rng.randrange(5, 30)):
            self.rng.choice(ops)()
        for _ in range(self.rng.randrange(6)):  # and, often, on with legal steps
            self.do_step(legal=True)
        self.stats.sequences += 1

    def close(self) -> None:
        for s in self.states:
            self.f["fmi2FreeFMUstate"](self.c, ctypes.byref(STATE_T(s)))
        self.runner.close()


def main(argv: list[str]) -> int:
    model, fmu, seed, n, journal_path = argv
    with open(journal_path, "w") as journal, tempfile.TemporaryDirectory() as tmp:
        fuzzer = Fuzzer(fmu, int(seed), journal, Path(tmp))
        try:
            for k in range(int(n)):
                journal.write(f"# sequence {k}\n")
                fuzzer.sequence()
        finally:
            fuzzer.close()
    s = fuzzer.stats
    print(json.dumps({"model": model, "seed": int(seed), "sequences": s.sequences,
                      "calls": s.calls, "rejected": s.rejected, "initialised": s.initialised, "steps": s.steps,
                      "outputs_read": s.outputs_read, "failures": s.failures[:20],
                      "n_failures": len(s.failures)}))
    return 1 if s.failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
