"""The survey CSV file: its format and limits, once, for DrillString.fmu and the harness.

A survey file lists stations ``MD [m], inclination [deg], azimuth [deg]``, one per line. The
FMU reads it in C (``fmu_src/core/survey.c``), the harness here; both apply these rules, and
``fmu_src/gen_survey.py`` writes the limits below into the C header the FMU is built with
(``survey_limits.h``), so the two readers cannot drift apart (``tests/test_survey.py`` feeds
the same hostile files to both):

- a leading UTF-8 byte-order mark is skipped; lines end in LF or CRLF; blank lines and lines
  whose first character is ``#`` are comments;
- one header line may come before the first station; it starts with a letter or a quote.
  The units it gives in brackets or parentheses, in order, must be m, then deg, deg
  (``MD [ft]`` is refused, not read as metres), and it may not name a unit of another kind
  anywhere (``md_ft``, ``azimuth rad``);
- a station is exactly 3 decimal numbers (``1120``, ``-0.5``, ``1.12e3``; no ``1_120``, no
  hexadecimal, no ``inf``/``nan``) separated by commas, semicolons, blanks or tabs;
- MD >= :data:`MD_MIN`, strictly increasing; inclination within [:data:`INC_MIN`,
  :data:`INC_MAX`]; every value finite;
- a line has at most :data:`MAX_LINE` characters; 2 to :data:`MAX_STATIONS` stations.

This module uses the standard library only: the build imports it by its path.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

#: Smallest measured depth of a station [m].
MD_MIN = 0.0
#: Range of the inclination [deg] (0 = vertical down, 180 = vertical up).
INC_MIN, INC_MAX = 0.0, 180.0
#: Most characters on one line (the C reader's buffer holds this many and a newline).
MAX_LINE = 510
#: Most stations of one survey.
MAX_STATIONS = 1_000_000
#: The units a header may give: MD's, then the two angles'.
MD_UNITS = ("m", "meter", "meters", "metre", "metres")
ANGLE_UNITS = ("deg", "degree", "degrees", "\u00b0")
#: Words of a header that name a unit the reader does not take (length in feet, angles in
#: radians or gon); any one of them refuses the file.
FOREIGN_UNITS = ("ft", "feet", "foot", "usft", "rad", "radian", "radians", "grad", "gon")
#: Characters between the fields of a station.
SEPARATORS = " \t,;\r"

_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_BRACKETED = re.compile(r"[\[(]([^\])]*)[\])]")
_WORD = re.compile(r"[A-Za-z]+")
COLUMNS = "MD m, inclination deg, azimuth deg"


class SurveyFileError(ValueError):
    """A survey file that breaks a rule of the module docstring: one line naming the file, the
    line and the rule."""


def header_problem(line: str) -> str | None:
    """What is wrong with a header line's units (None: nothing)."""
    units = [u.strip(" \t").rstrip(".").lower() for u in _BRACKETED.findall(line)]
    for k, unit in enumerate(units[:3]):
        allowed = MD_UNITS if k == 0 else ANGLE_UNITS
        if unit not in allowed:
            what = ("MD", "inclination", "azimuth")[k]
            return (f"the header gives {what} in '{unit}'; the survey is read as {COLUMNS}: "
                    f"convert the file")
    for word in _WORD.findall(line):
        if word.lower() in FOREIGN_UNITS:
            return (f"the header names the unit '{word}'; the survey is read as {COLUMNS}: "
                    "convert the file")
    return None


def _is_header(line: str) -> bool:
    """A header starts with a letter or a quote (a station with a typo is no header)."""
    return line[:1].isascii() and (line[:1].isalpha() or line[:1] in "\"'")


def _fields(line: str) -> list[str]:
    return [f for f in re.split(f"[{re.escape(SEPARATORS)}]+", line) if f]


def _station(fields: list[str], where: str) -> tuple[float, float, float]:
    bad = [f for f in fields if not _NUMBER.fullmatch(f)]
    if bad:
        raise SurveyFileError(f"{where}: '{bad[0][:40]}' is not a decimal number ({COLUMNS}; "
                              "e.g. 1120 or 1.12e3)")
    if len(fields) != 3:
        raise SurveyFileError(f"{where}: expected 3 numbers ({COLUMNS}), got {len(fields)}")
    values = tuple(float(f) for f in fields)
    for f, v in zip(fields, values):
        if not math.isfinite(v):
            raise SurveyFileError(f"{where}: value {f} is not finite")
    md, inc, _ = values
    if md < MD_MIN:
        raise SurveyFileError(f"{where}: MD {md:g} m is below the minimum {MD_MIN:g}")
    if not INC_MIN <= inc <= INC_MAX:
        raise SurveyFileError(f"{where}: inclination {inc:g} deg is outside "
                              f"[{INC_MIN:g}, {INC_MAX:g}]")
    return values  # type: ignore[return-value]


def parse_survey(data: bytes | str, name: str = "survey") -> list[tuple[float, float, float]]:
    """The stations ``(MD [m], inclination [deg], azimuth [deg])`` of a survey file's bytes
    (lines and their lengths in bytes, as the C reader counts them; text that is not UTF-8 is
    replaced, and a unit written that way is refused as unknown).

    Raises
    ------
    SurveyFileError
        At the first rule broken (module docstring), naming ``name``, the line and the rule.
    """
    raw_lines = (data.encode("utf-8") if isinstance(data, str) else data).split(b"\n")
    rows: list[tuple[float, float, float]] = []
    header_seen = False
    for lineno, raw in enumerate(raw_lines, start=1):
        where = f"surveyFile: '{name}' line {lineno}"
        if len(raw) > MAX_LINE:
            raise SurveyFileError(f"{where} is longer than {MAX_LINE} characters")
        if lineno == 1 and raw.startswith(b"\xef\xbb\xbf"):
            raw = raw[3:]  # a UTF-8 byte-order mark
        line = raw.decode("utf-8", errors="replace").lstrip(" \t\r\v\f")
        if not line or line.startswith("#"):
            continue
        if not rows and not header_seen and _is_header(line):
            header_seen = True
            problem = header_problem(line)
            if problem:
                raise SurveyFileError(f"{where}: {problem}")
            continue
        md, inc, azi = _station(_fields(line), where)
        if rows and not md > rows[-1][0]:
            raise SurveyFileError(f"{where}: MD {md:g} m does not increase (previous "
                                  f"{rows[-1][0]:g} m)")
        if len(rows) == MAX_STATIONS:
            raise SurveyFileError(f"surveyFile: '{name}' has more than {MAX_STATIONS} stations")
        rows.append((md, inc, azi))
    if len(rows) < 2:
        raise SurveyFileError(f"surveyFile: '{name}' has {len(rows)} stations; at least 2 are "
                              "needed")
    return rows


def read_survey(path: str | Path) -> list[tuple[float, float, float]]:
    """:func:`parse_survey` of a file."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise SurveyFileError(f"surveyFile: cannot open '{path}' ({exc.strerror})") from None
    return parse_survey(data, str(path))


def _c_string(text: str) -> str:
    """``text`` as a C string literal of its UTF-8 bytes (octal escapes beyond ASCII)."""
    return '"' + "".join(chr(b) if 32 <= b < 127 and b not in (34, 92) else f"\\{b:03o}"
                         for b in text.encode("utf-8")) + '"'


def c_header() -> str:
    """The limits as C macros (``survey_limits.h``, written by ``fmu_src/gen_survey.py``)."""
    def words(units: tuple[str, ...]) -> str:
        return "{" + ", ".join(_c_string(u) for u in units) + ", NULL}"

    return ("/* Generated by fmu_src/gen_survey.py from harness/survey_file.py; do not edit. */\n"
            "#ifndef SURVEY_LIMITS_H\n#define SURVEY_LIMITS_H\n\n"
            f"#define DS_SURVEY_MD_MIN {MD_MIN!r}\n"
            f"#define DS_SURVEY_INC_MIN {INC_MIN!r}\n"
            f"#define DS_SURVEY_INC_MAX {INC_MAX!r}\n"
            f"#define DS_SURVEY_MAX_LINE {MAX_LINE}\n"
            f"#define DS_SURVEY_MAX_STATIONS {MAX_STATIONS}\n"
            f"#define DS_SURVEY_MD_UNITS {words(MD_UNITS)}\n"
            f"#define DS_SURVEY_ANGLE_UNITS {words(ANGLE_UNITS)}\n"
            f"#define DS_SURVEY_FOREIGN_UNITS {words(FOREIGN_UNITS)}\n"
            f"#define DS_SURVEY_SEPARATORS {_c_string(SEPARATORS)}\n"
            f"#define DS_SURVEY_COLUMNS {_c_string(COLUMNS)}\n"
            "\n#endif\n")


__all__ = ["ANGLE_UNITS", "FOREIGN_UNITS", "INC_MAX", "INC_MIN", "MAX_LINE", "MAX_STATIONS",
           "MD_MIN", "MD_UNITS", "SurveyFileError", "c_header", "header_problem", "parse_survey",
           "read_survey"]
