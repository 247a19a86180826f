"""What the rig-data reader did (:mod:`harness.rig_data`), as typed results and sentences.

Each step of the import returns one of these; :class:`RigDataReport` collects them, says
them as sentences (:meth:`RigDataReport.sentences`) and as JSON (:meth:`RigDataReport.to_dict`,
what ``record.meta["rig_data"]`` and ``estimate --json`` hold).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

#: Where a channel's unit came from: the ``units`` argument, the file (header, LAS curve,
#: Parquet metadata), or neither (the channel's SI unit).
UNIT_GIVEN, UNIT_FROM_FILE, UNIT_DEFAULT = "given", "file", "SI (default)"
#: A unitless time read as epoch milliseconds for its size (:data:`harness.rig_data.EPOCH_MS_FROM`).
UNIT_BY_MAGNITUDE = "magnitude (epoch ms)"
#: More holes (or pieces) than this are summed up in the sentences, not listed one by one.
LISTED = 10


@dataclass(frozen=True)
class ChannelColumn:
    """The column a channel is read from and the unit it is read in.

    Attributes
    ----------
    channel : str
        ``omega_td``, ``tau_m`` ...
    header : str
        The column's header as the file has it.
    unit : str
        The unit the values are in (pint spelling).
    unit_source : str
        :data:`UNIT_GIVEN`, :data:`UNIT_FROM_FILE` or :data:`UNIT_DEFAULT`.
    """

    channel: str
    header: str
    unit: str
    unit_source: str


@dataclass(frozen=True)
class TimeAxis:
    """How the time column was read and where the records' time 0 lies in it.

    Attributes
    ----------
    header : str
        The time column's header.
    kind : str
        ``"numbers"`` (a time in some unit) or ``"timestamps"`` (ISO 8601, Parquet timestamps).
    origin_s : float or None
        Numbers: the first valid time, in seconds of the file's own scale.
    unit, unit_source : str or None
        Numbers: the unit and where it came from (as :attr:`ChannelColumn.unit_source`).
    origin : str or None
        Timestamps: the first valid timestamp, ISO 8601 (``Z`` when the file has a zone);
        numbers that are epoch time (seconds after 1970 of at least
        :data:`harness.rig_data.EPOCH_S_FROM`): the first as a UTC timestamp.
    time_zone : str or None
        Timestamps: ``"UTC"`` when the file's timestamps carry a zone, else None.
    resolution_s : float
        How finely the file's times can tell instants apart [s]: the float spacing at its
        largest number time (epoch seconds: about 2e-7 s), 1 ns for timestamps. Not reported;
        the grid's rate is read to no more digits than it allows.
    """

    header: str
    kind: str
    origin_s: float | None = None
    unit: str | None = None
    unit_source: str | None = None
    origin: str | None = None
    time_zone: str | None = None
    resolution_s: float = 1e-9

    def to_dict(self) -> dict[str, Any]:
        if self.kind == "timestamps":
            return {"kind": self.kind, "origin": self.origin, "time_zone": self.time_zone}
        d = {"kind": self.kind, "origin_s": self.origin_s, "unit": self.unit,
             "unit_source": self.unit_source}
        if self.origin is not None:
            d["origin"] = self.origin
        return d


@dataclass(frozen=True)
class MissingValues:
    """Samples of one channel without a value (NaN, an empty cell): how many, the first [s]."""

    count: int
    first_at_s: float

    def to_dict(self) -> dict[str, Any]:
        return {"count": self.count, "first_at_s": self.first_at_s}


@dataclass(frozen=True)
class NullValues:
    """Cells of one channel holding a null value (a LAS file's ``NULL``, the -999.25 and
    -9999 of exports), read as missing: how many, the first [s], the values seen."""

    count: int
    first_at_s: float
    values: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"count": self.count, "first_at_s": self.first_at_s, "values": list(self.values)}

    def sentence(self, channel: str) -> str:
        said = " or ".join(f"{v:g}" for v in self.values)
        return (f"{channel}: {self.count} null value(s) ({said}) read as missing, the first at "
                f"{self.first_at_s:.3f} s")


@dataclass(frozen=True)
class FrozenRun:
    """A channel that repeated one value while the others moved (a logger holding its last
    reading): its samples after the first are read as missing.

    Attributes
    ----------
    channel : str
    start_s, end_s : float
        First and last sample of the run [s after the file's first sample].
    value : float
        The repeated value (SI, ``unit``).
    unit : str
    samples : int
        Samples read as missing (the run's less its first).
    """

    channel: str
    start_s: float
    end_s: float
    value: float
    unit: str
    samples: int

    def to_dict(self) -> dict[str, Any]:
        return {"channel": self.channel, "start_s": self.start_s, "end_s": self.end_s,
                "value": self.value, "unit": self.unit, "samples": self.samples}

    def sentence(self) -> str:
        return (f"{self.channel} frozen at {self.value:.6g} {self.unit} from {self.start_s:.3f} "
                f"to {self.end_s:.3f} s ({self.end_s - self.start_s:.3g} s) while the other "
                f"channels moved: read as missing after its first sample")


@dataclass(frozen=True)
class Sampling:
    """The data's own sampling and the grid the records are on.

    Attributes
    ----------
    step_s : float
        The data's step [s]: the mean of the steps that are no holes.
    rate_in_hz : float
        1/step_s, rounded to 9 significant digits [Hz].
    jitter : float
        The largest deviation of a regular step from step_s, relative to step_s.
    uniform : bool
        Whether every regular step is within the jitter tolerance.
    sample_rate : float
        The records' sample rate [Hz].
    resampled : str or None
        How the data were resampled (a sentence), None when their samples were kept.
    snapped_by_at_most_s : float or None
        Kept samples: the largest shift onto the grid [s].
    """

    step_s: float
    rate_in_hz: float
    jitter: float
    uniform: bool
    sample_rate: float
    resampled: str | None
    snapped_by_at_most_s: float | None = None

    def to_dict(self) -> dict[str, Any]:
        d = {"step_s": self.step_s, "rate_in_hz": self.rate_in_hz, "jitter": self.jitter,
             "uniform": self.uniform, "sample_rate": self.sample_rate,
             "resampled": self.resampled}
        if self.snapped_by_at_most_s is not None:
            d["snapped_by_at_most_s"] = self.snapped_by_at_most_s
        return d

    def sentence(self) -> str:
        return self.resampled or f"sampled uniformly at {self.sample_rate:g} Hz (kept as is)"


#: What was done at a hole, in words.
HOLE_ACTIONS = {"bridged": "bridged by linear interpolation", "split": "the data are split there",
                "trimmed": "cut off (no data on one side)"}


@dataclass(frozen=True)
class Hole:
    """A stretch without data: times [s] after the file's first sample, its cause and what
    was done (``bridged``, ``split`` or ``trimmed``; :data:`HOLE_ACTIONS`)."""

    start_s: float
    end_s: float
    missing_s: float
    cause: str
    action: str

    def to_dict(self) -> dict[str, Any]:
        return {"start_s": self.start_s, "end_s": self.end_s, "missing_s": self.missing_s,
                "cause": self.cause, "action": self.action}

    def sentence(self) -> str:
        return (f"{self.cause} of {self.missing_s:.3g} s at {self.start_s:.3f} s: "
                + HOLE_ACTIONS[self.action])


@dataclass(frozen=True)
class Segment:
    """A continuous piece: its index, first and last sample [s after the file's first sample]
    and its number of samples."""

    index: int
    start_s: float
    end_s: float
    samples: int

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    def to_dict(self) -> dict[str, Any]:
        return {"index": self.index, "start_s": self.start_s, "end_s": self.end_s,
                "duration_s": self.duration_s, "samples": self.samples}


@dataclass
class RigDataReport:
    """Everything the reader did to a file, from the results of its steps.

    Attributes
    ----------
    file, format : str
        The file and its format (``csv``, ``las``, ``parquet``).
    rows : int
        Data rows in the file.
    time : TimeAxis
        The time column.
    channels : dict
        Channel -> :class:`ChannelColumn`, the measured channels found.
    delimiter, index_curve : str or None
        CSV: the delimiter; LAS: the index curve's mnemonic.
    dropped_no_time : int
        Rows dropped for want of a time.
    missing : dict
        Channel -> :class:`MissingValues`, for the channels with missing samples.
    sampling : Sampling
    max_bridge_s : float
        The longest hole bridged [s].
    decimal_point : str or None
        CSV: the decimal mark (``.`` or ``,``).
    compression : str or None
        CSV: ``gzip`` when the file was gzip-compressed.
    null_values : dict
        Channel -> :class:`NullValues`, for channels with null-value cells.
    frozen : list of FrozenRun
        Runs of a repeated value read as missing.
    max_frozen_s : float or None
        The longest run of one value taken as data [s] (None: no check).
    holes : list of Hole
    segments : list of Segment
    """

    file: str
    format: str
    rows: int
    time: TimeAxis
    channels: dict[str, ChannelColumn]
    sampling: Sampling
    max_bridge_s: float
    delimiter: str | None = None
    index_curve: str | None = None
    decimal_point: str | None = None
    compression: str | None = None
    dropped_no_time: int = 0
    missing: dict[str, MissingValues] = field(default_factory=dict)
    null_values: dict[str, NullValues] = field(default_factory=dict)
    frozen: list[FrozenRun] = field(default_factory=list)
    max_frozen_s: float | None = None
    holes: list[Hole] = field(default_factory=list)
    segments: list[Segment] = field(default_factory=list)

    @property
    def columns(self) -> dict[str, str]:
        """Channel -> header, time first."""
        return {"time": self.time.header, **{c: k.header for c, k in self.channels.items()}}

    @property
    def units(self) -> dict[str, str]:
        """Channel -> the unit it was read in (``timestamps`` for a time of timestamps)."""
        return {**{c: k.unit for c, k in self.channels.items()},
                "time": self.time.unit or "timestamps"}

    def sentences(self) -> list[str]:
        """What was done, in order, one short sentence each (the text under an estimate)."""
        out = []
        if self.compression:
            out.append(f"read through {self.compression}")
        if self.decimal_point == ",":
            out.append("decimal commas (1,5 is 1.5)")
        if self.dropped_no_time:
            out.append(f"dropped {self.dropped_no_time} row(s) without a time")
        for ch, m in self.missing.items():
            out.append(f"{ch}: {m.count} NaN sample(s), the first at {m.first_at_s:.3f} s")
        out += [n.sentence(ch) for ch, n in self.null_values.items()]
        out += _listed([f.sentence() for f in self.frozen], "frozen runs")
        out.append(self.sampling.sentence())
        out += (_hole_sentences(self.holes) if len(self.holes) > LISTED
                else [h.sentence() for h in self.holes])
        if len(self.segments) > 1:
            shown = self.segments if len(self.segments) <= LISTED else sorted(
                self.segments, key=lambda s: -s.samples)[:3]
            out.append(f"{len(self.segments)} continuous pieces" + (
                ": " if len(self.segments) <= LISTED else ", the longest ") + ", ".join(
                f"{s.start_s:.2f}-{s.end_s:.2f} s" for s in shown))
        if "tau_surface" not in self.channels:
            out.append("no tau_surface column (no torque sub)")
        return out

    def to_dict(self) -> dict[str, Any]:
        """The report as JSON-able data (``record.meta["rig_data"]``)."""
        d: dict[str, Any] = {"file": self.file, "format": self.format}
        if self.format == "csv":
            d["delimiter"] = self.delimiter
            d["decimal_point"] = self.decimal_point
            d["compression"] = self.compression
        elif self.format == "las":
            d["index_curve"] = self.index_curve
        d.update(rows=self.rows, columns=self.columns, units=self.units,
                 unit_source={c: k.unit_source for c, k in self.channels.items()},
                 time=self.time.to_dict())
        if self.dropped_no_time:
            d["dropped_rows"] = {"no_time": self.dropped_no_time}
        d.update(nan={c: m.to_dict() for c, m in self.missing.items()},
                 null_values={c: n.to_dict() for c, n in self.null_values.items()},
                 frozen=[f.to_dict() for f in self.frozen], max_frozen_s=self.max_frozen_s,
                 sampling=self.sampling.to_dict(), max_bridge_s=self.max_bridge_s,
                 holes=[h.to_dict() for h in self.holes],
                 segments=[s.to_dict() for s in self.segments], actions=self.sentences())
        return d


def _listed(sentences: list[str], what: str) -> list[str]:
    """The sentences, or the first LISTED of them and how many more."""
    if len(sentences) <= LISTED:
        return sentences
    return sentences[:LISTED] + [f"... and {len(sentences) - LISTED} more {what}"]


def _hole_sentences(holes: list[Hole]) -> list[str]:
    """Many holes summed up per action: how many, their missing time, the longest."""
    out = []
    for action, said in HOLE_ACTIONS.items():
        these = [h for h in holes if h.action == action]
        if these:
            top = max(these, key=lambda h: h.missing_s)
            out.append(f"{len(these)} holes, {sum(h.missing_s for h in these):.3g} s in all "
                       f"(the longest: {top.cause} of {top.missing_s:.3g} s at "
                       f"{top.start_s:.3f} s): {said}")
    return out


__all__ = ["ChannelColumn", "FrozenRun", "HOLE_ACTIONS", "Hole", "LISTED", "MissingValues",
           "NullValues", "RigDataReport", "Sampling", "Segment", "TimeAxis", "UNIT_BY_MAGNITUDE",
           "UNIT_DEFAULT", "UNIT_FROM_FILE", "UNIT_GIVEN"]
