"""Measurement records: what an estimator sees, and the ground truth kept apart from it.

A :class:`Record` is a measured time series at a fixed sample rate (top-drive motor torque,
top-drive speed, optionally the surface torque of a torque sub) with the metadata needed to
trace it (start values, the FMU's effective parameters, noise settings and seed, the FMU's GUID
and the project version) and, for simulated data, the true friction parameters.
A :class:`GroundTruth` holds what only a simulation knows (bit speed, the minimum speed along
the string, the stuck share of the string, and the noise-free measured channels).

File format ("drillstring-record", version 1)
---------------------------------------------
One numpy ``.npz`` archive (uncompressed, readable with ``numpy.load(path,
allow_pickle=False)``) holding:

===========================  =====================================================================
key                          content
===========================  =====================================================================
``format``                   0-d string ``"drillstring-record/1"``
``meta``                     0-d string: JSON object with ``sample_rate`` [Hz], ``start_values``,
                             ``parameters``, ``calculated``, ``true_friction``, ``noise``,
                             ``fmu_guid``, ``version``, ``meta`` (see :class:`Record`)
``record.time``              float64 [s]
``record.tau_m``             float64 motor torque [N*m]
``record.omega_td``          float64 top-drive speed [rad/s]
``record.tau_surface``       float64 surface torque [N*m] (only when the record has it)
``record.bit_depth``         float64 bit depth (measured depth) [m] (only when the record has it)
``record.hole_depth``        float64 hole depth (measured depth) [m] (only when the record has it)
``truth.time``               float64 [s] (only when a ground truth was saved; same for all below)
``truth.omega_bit``          float64 bit speed [rad/s]
``truth.min_omega``          float64 signed minimum over the string of omega [rad/s]
``truth.stuck_fraction``     float64 share of string length with abs(omega) < omega_c [-]
``truth.clean.<channel>``    float64 noise-free measured channel (when the record carries noise)
===========================  =====================================================================

Files without ``record.bit_depth`` / ``record.hole_depth`` (all files written before they
existed) load with None there; readers that ignore unknown keys read the new files too.
Arrays are stored bit for bit and the JSON floats with ``repr`` precision, so a save/load round
trip is exact. Files are written to a temporary name and renamed, so a reader never sees a
half-written file.
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .fmu import StartValue

FORMAT = "drillstring-record/1"
MEASURED_CHANNELS = ("tau_m", "omega_td", "tau_surface")
#: Optional depth channels a rig log may carry (drilling logs: where the bit is) [m].
DEPTH_CHANNELS = ("bit_depth", "hole_depth")
#: Every time series a record may hold besides time.
SERIES = MEASURED_CHANNELS + DEPTH_CHANNELS
TRUTH_CHANNELS = ("omega_bit", "min_omega", "stuck_fraction")
#: Parameters an estimator must estimate: :meth:`Record.parameter` refuses them.
UNKNOWNS = ("mu_s", "mu_k")


def _version() -> str | None:
    try:
        from importlib.metadata import version

        return version("drillstring-friction")
    except Exception:  # not installed (e.g. a copied source tree)
        return None


PROJECT_VERSION = _version()


@dataclass(eq=False)
class Record:
    """A measured time series and its metadata; what an estimator is given.

    Attributes
    ----------
    time : ndarray
        Sample times [s], ``time[k] = k / sample_rate`` for simulated records.
    tau_m : ndarray
        Top-drive motor torque [N*m].
    omega_td : ndarray
        Top-drive speed [rad/s].
    sample_rate : float
        Samples per second [Hz].
    tau_surface : ndarray or None
        Torque at the top of the string (torque sub) [N*m], None when not measured.
    start_values : dict
        The start values the simulation was given (name -> value, SI units).
    parameters : dict
        Effective values of the FMU's parameters in this run (defaults and start values; SI
        units), except the unknowns ``mu_s`` and ``mu_k``. This is the well/string metadata an
        estimator may use: read it with :meth:`parameter`.
    calculated : dict
        The FMU's calculated parameters (``nNodes``, ``solverStep`` [s], ``stringLengthModel``
        [m], ``travelTime`` [s] ...).
    true_friction : dict or None
        ``{"mu_s": .., "mu_k": .., "omega_c": .. [rad/s]}`` when known (simulated data); None for
        field data. Estimators must not read it; it is there to score them.
    noise : dict or None
        How noise was added (see :func:`harness.noise.add_noise`): ``snr_db`` and ``sigma``
        per channel, ``seed``, ``convention``. None for a noise-free record.
    fmu_guid, version : str or None
        The GUID of the FMU that made the record and the project version.
    meta : dict
        Free-form JSON-able extras (campaign name, run id, sampled point ...). A simulated
        record under a constant set-point holds it as ``omega_sp`` [rad/s] (what a replay of
        the record needs; absent when a schedule drove the set-point); one made under an
        input schedule holds its function's name as ``inputs`` and the inputs it set as
        ``input_names``.
    bit_depth, hole_depth : ndarray or None
        Measured depth of the bit and of the hole [m] (rig logs that carry them; None
        otherwise). Not read by the estimators: a drilling log uses them to find where the bit
        is off bottom.
    """

    time: np.ndarray
    tau_m: np.ndarray
    omega_td: np.ndarray
    sample_rate: float
    tau_surface: np.ndarray | None = None
    start_values: dict[str, StartValue] = field(default_factory=dict)
    parameters: dict[str, StartValue] = field(default_factory=dict)
    calculated: dict[str, float] = field(default_factory=dict)
    true_friction: dict[str, float] | None = None
    noise: dict[str, Any] | None = None
    fmu_guid: str | None = None
    version: str | None = PROJECT_VERSION
    meta: dict[str, Any] = field(default_factory=dict)
    bit_depth: np.ndarray | None = None
    hole_depth: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = np.shape(self.time)[0]
        for name in SERIES:
            x = getattr(self, name)
            if x is None:
                continue
            if np.ndim(x) != 1 or np.shape(x)[0] != n:
                raise ValueError(f"Record.{name} has shape {np.shape(x)}; expected ({n},) like time")
        if not self.sample_rate > 0:
            raise ValueError(f"Record.sample_rate must be positive, got {self.sample_rate}")

    @property
    def channels(self) -> tuple[str, ...]:
        """The measured channels this record has, e.g. ``("tau_m", "omega_td", "tau_surface")``."""
        return tuple(c for c in MEASURED_CHANNELS if getattr(self, c) is not None)

    def channel(self, name: str) -> np.ndarray:
        """A measured channel by name."""
        if name not in MEASURED_CHANNELS:
            raise KeyError(f"'{name}' is not a measured channel; choose from {MEASURED_CHANNELS}")
        x = getattr(self, name)
        if x is None:
            raise KeyError(f"this record has no '{name}'")
        return x

    @property
    def duration(self) -> float:
        """Time span of the record [s]."""
        return float(self.time[-1] - self.time[0]) if len(self.time) else 0.0

    def head(self, duration: float, measured: bool = False) -> "Record":
        """The first ``duration`` seconds of a noise-free record (samples with
        t <= t0 + duration), metadata unchanged.

        A simulated record's head is the record a shorter simulation from the same start would
        give (the plant is causal and deterministic). Noisy records are refused: their noise
        level was set from the power of the whole record; cut first, then add noise. With
        ``measured=True`` a noisy record is cut as it is (an estimator reading the first part
        of a measurement, e.g. the hybrid's RDF); the noise metadata is kept.
        """
        if self.noise is not None and not measured:
            raise ValueError("cut a noise-free record, then add noise (the SNR is measured over "
                             "the record)")
        if not 0.0 < duration <= self.duration + 0.5 / self.sample_rate:
            raise ValueError(f"duration {duration} s is not within the record's "
                             f"{self.duration:g} s")
        n = int(round(duration * self.sample_rate)) + 1
        cut = {c: getattr(self, c)[:n].copy() for c in ("time",) + SERIES
               if getattr(self, c) is not None}
        return replace(self, **cut)

    def parameter(self, name: str) -> StartValue:
        """A well/string parameter the estimator may use (bitDepth [m], omega_c [rad/s], J_TD, k_t ...).

        Raises KeyError for the unknowns mu_s and mu_k and for names the record does not hold.
        """
        if name in UNKNOWNS:
            raise KeyError(f"'{name}' is what an estimator estimates; it is not record metadata")
        if name in self.parameters:
            return self.parameters[name]
        if name in self.start_values:
            return self.start_values[name]
        raise KeyError(f"the record holds no parameter '{name}'")

    def metadata(self) -> dict[str, Any]:
        """All metadata as one JSON-able dict (what the ``meta`` entry of the file holds)."""
        return {
            "sample_rate": self.sample_rate,
            "start_values": self.start_values,
            "parameters": self.parameters,
            "calculated": self.calculated,
            "true_friction": self.true_friction,
            "noise": self.noise,
            "fmu_guid": self.fmu_guid,
            "version": self.version,
            "meta": self.meta,
        }

    def same_as(self, other: "Record") -> bool:
        """Exact equality: every array bit for bit (and dtype), every metadata item."""
        if not isinstance(other, Record):
            return False
        for name in ("time",) + SERIES:
            if not _arrays_identical(getattr(self, name), getattr(other, name)):
                return False
        return _json_roundtrip(self.metadata()) == _json_roundtrip(other.metadata())

    def save(self, path: str | os.PathLike, truth: "GroundTruth | None" = None) -> Path:
        """Write this record (and optionally its ground truth) to ``path``; see :func:`save_record`."""
        return save_record(path, self, truth)


@dataclass(eq=False)
class GroundTruth:
    """What only the simulation knows; kept apart from the :class:`Record` an estimator sees.

    Attributes
    ----------
    time : ndarray
        Sample times [s] (the record's).
    omega_bit : ndarray
        Bit speed [rad/s].
    min_omega : ndarray
        Signed minimum over the string of omega [rad/s] (kinematic mode everywhere means
        ``min_omega > omega_c``).
    stuck_fraction : ndarray
        Share of string length with abs(omega) < omega_c [-].
    clean : dict
        Noise-free measured channels (channel name -> array) of a record that carries noise.
    """

    time: np.ndarray
    omega_bit: np.ndarray
    min_omega: np.ndarray
    stuck_fraction: np.ndarray
    clean: dict[str, np.ndarray] = field(default_factory=dict)

    def same_as(self, other: "GroundTruth") -> bool:
        """Exact equality of every array."""
        if not isinstance(other, GroundTruth):
            return False
        for name in ("time",) + TRUTH_CHANNELS:
            if not _arrays_identical(getattr(self, name), getattr(other, name)):
                return False
        if set(self.clean) != set(other.clean):
            return False
        return all(_arrays_identical(self.clean[k], other.clean[k]) for k in self.clean)


def _arrays_identical(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    if a is None or b is None:
        return a is None and b is None
    a = np.asarray(a)
    b = np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and bool(
        np.array_equal(a.view(np.uint8), b.view(np.uint8))
    )


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, tuple):
        return list(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def to_json(obj: Any, **kwargs: Any) -> str:
    """JSON text of metadata (numpy scalars become Python numbers; floats keep full precision)."""
    return json.dumps(obj, default=_json_default, **kwargs)


def _json_roundtrip(obj: Any) -> Any:
    return json.loads(to_json(obj, sort_keys=True))


def atomic_write_bytes(path: Path, write: Any) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def save_record(path: str | os.PathLike, record: Record, truth: GroundTruth | None = None) -> Path:
    """Write ``record`` (and ``truth`` when given) to ``path`` in the drillstring-record format.

    The file is written under a temporary name and renamed, so it appears complete or not at all.
    ``path`` is used as given (no ``.npz`` is appended).
    """
    arrays: dict[str, np.ndarray] = {
        "format": np.array(FORMAT),
        "meta": np.array(to_json(record.metadata(), allow_nan=True)),
        "record.time": np.asarray(record.time),
        "record.tau_m": np.asarray(record.tau_m),
        "record.omega_td": np.asarray(record.omega_td),
    }
    for name in ("tau_surface",) + DEPTH_CHANNELS:
        if getattr(record, name) is not None:
            arrays[f"record.{name}"] = np.asarray(getattr(record, name))
    if truth is not None:
        arrays["truth.time"] = np.asarray(truth.time)
        for name in TRUTH_CHANNELS:
            arrays[f"truth.{name}"] = np.asarray(getattr(truth, name))
        for name, x in truth.clean.items():
            arrays[f"truth.clean.{name}"] = np.asarray(x)
    return atomic_write_bytes(Path(path), lambda f: np.savez(f, **arrays))


class RecordFileError(ValueError):
    """A file that is not a readable record of this format; the message says which and why."""


def _open(path: str | os.PathLike) -> dict[str, np.ndarray]:
    if not Path(path).is_file():
        raise RecordFileError(f"{path}: no such file" if not Path(path).exists()
                              else f"{path}: not a file")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, EOFError, ValueError, zipfile.BadZipFile) as exc:
        # not an .npz, a truncated one, or one holding pickled objects (another program's)
        raise RecordFileError(f"{path}: not a readable {FORMAT} file ({type(exc).__name__}: "
                              f"{exc})") from None
    fmt = str(data.get("format", ""))
    if fmt != FORMAT:
        raise RecordFileError(f"{path}: not a {FORMAT} file (its format entry is {fmt!r}); "
                              "records come from `python -m harness simulate --record`, "
                              "campaigns, or harness.read_rig_data")
    missing = [k for k in ("meta", "record.time", "record.tau_m", "record.omega_td")
               if k not in data]
    if missing:
        raise RecordFileError(f"{path}: a {FORMAT} file without {', '.join(missing)}")
    return data


def _record_from(data: Mapping[str, np.ndarray]) -> Record:
    meta = json.loads(str(data["meta"]))
    return Record(
        time=data["record.time"],
        tau_m=data["record.tau_m"],
        omega_td=data["record.omega_td"],
        tau_surface=data.get("record.tau_surface"),
        sample_rate=meta["sample_rate"],
        start_values=meta["start_values"],
        parameters=meta["parameters"],
        calculated=meta["calculated"],
        true_friction=meta["true_friction"],
        noise=meta["noise"],
        fmu_guid=meta["fmu_guid"],
        version=meta["version"],
        meta=meta["meta"],
        bit_depth=data.get("record.bit_depth"),
        hole_depth=data.get("record.hole_depth"),
    )


def _truth_from(data: Mapping[str, np.ndarray]) -> GroundTruth | None:
    if "truth.time" not in data:
        return None
    prefix = "truth.clean."
    return GroundTruth(
        time=data["truth.time"],
        omega_bit=data["truth.omega_bit"],
        min_omega=data["truth.min_omega"],
        stuck_fraction=data["truth.stuck_fraction"],
        clean={k[len(prefix):]: v for k, v in data.items() if k.startswith(prefix)},
    )


def load_record(path: str | os.PathLike) -> Record:
    """The :class:`Record` of a file (never its ground truth): what to hand an estimator."""
    return _record_from(_open(path))


def load_truth(path: str | os.PathLike) -> GroundTruth | None:
    """The :class:`GroundTruth` of a file, or None when it has none."""
    return _truth_from(_open(path))


def load_run(path: str | os.PathLike) -> tuple[Record, GroundTruth | None]:
    """Both parts of a file: ``(record, truth)``; truth is None when the file has none."""
    data = _open(path)
    return _record_from(data), _truth_from(data)

