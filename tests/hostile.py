"""Hostile inputs shared by the tests of issue 28: survey files, each with what must be said.

``SURVEYS``: name -> (the file's bytes, a fragment of the refusal, or None for a file that
is legitimate and must read as :data:`PLAIN` does). Used by tests/test_survey.py (both readers,
the FMU's and the harness's, give the same verdict word for word) and by
tests/test_hostile_inputs.py (each one through the command line).
"""

from __future__ import annotations

HEADER = "MD [m],inclination [deg],azimuth [deg]\n"
#: The stations every variant is made from (a build to 60 deg, to 3000 m).
STATIONS = ["0,0,0", "400,0,40", "1120,60,40", "1700,40,55", "3000,40,55"]
PLAIN = (HEADER + "\n".join(STATIONS) + "\n").encode()


def _rows(*rows: str, header: str = HEADER) -> bytes:
    return (header + "\n".join(rows) + "\n").encode()


def _replace(row: int, text: str) -> bytes:
    rows = list(STATIONS)
    rows[row] = text
    return _rows(*rows)


#: name -> (bytes, fragment of the refusal or None: legitimate, reads as PLAIN).
SURVEYS: dict[str, tuple[bytes, str | None]] = {
    # legitimate variants
    "bom": (b"\xef\xbb\xbf" + PLAIN, None),
    "crlf": (PLAIN.replace(b"\n", b"\r\n"), None),
    "semicolons": (PLAIN.replace(b",", b";"), None),
    "tabs": (PLAIN.replace(b",", b"\t"), None),
    "blanks": (PLAIN.replace(b",", b"  "), None),
    "no header": ("\n".join(STATIONS).encode() + b"\n", None),
    "comments": (b"# survey of the example well\n# MD in m\n" + PLAIN, None),
    "degree sign": (PLAIN.replace(b"[deg]", "[\u00b0]".encode()), None),
    "parentheses": (PLAIN.replace(b"[", b"(").replace(b"]", b")"), None),
    "metres": (PLAIN.replace(b"[m]", b"[metres]"), None),
    "exponents": (_replace(4, "3.0e3,4.0E1,5.5e+01"), None),
    "no final newline": (PLAIN[:-1], None),
    "bom crlf": (b"\xef\xbb\xbf" + PLAIN.replace(b"\n", b"\r\n"), None),
    # units the reader does not take
    "MD [ft]": (PLAIN.replace(b"MD [m]", b"MD [ft]"), "the header gives MD in 'ft'"),
    "MD (ft)": (PLAIN.replace(b"MD [m]", b"MD (ft)"), "the header gives MD in 'ft'"),
    "MD [feet]": (PLAIN.replace(b"MD [m]", b"MD [feet]"), "the header gives MD in 'feet'"),
    "md_ft": (_rows(*STATIONS, header="md_ft,inc_deg,azi_deg\n"), "names the unit 'ft'"),
    "MD ft": (_rows(*STATIONS, header="MD ft, Inc, Azi\n"), "names the unit 'ft'"),
    "inc [rad]": (PLAIN.replace(b"inclination [deg]", b"inclination [rad]"),
                  "the header gives inclination in 'rad'"),
    "azi [grad]": (PLAIN.replace(b"azimuth [deg]", b"azimuth [grad]"),
                   "the header gives azimuth in 'grad'"),
    "MD [km]": (PLAIN.replace(b"MD [m]", b"MD [km]"), "the header gives MD in 'km'"),
    "azimuth radians": (_rows(*STATIONS, header="MD,inclination,azimuth radians\n"),
                        "names the unit 'radians'"),
    # numbers that are not decimal numbers
    "1_120": (_replace(2, "1_120,60,40"), "'1_120' is not a decimal number"),
    "hex": (_replace(2, "0x460,60,40"), "'0x460' is not a decimal number"),
    "inf": (_replace(2, "1120,inf,40"), "'inf' is not a decimal number"),
    "nan": (_replace(2, "1120,nan,40"), "'nan' is not a decimal number"),
    "1e999": (_replace(2, "1e999,60,40"), "value 1e999 is not finite"),
    "trailing text": (_replace(2, "1120,60,40deg"), "'40deg' is not a decimal number"),
    "decimal comma": (_replace(2, "1120;60,5;40"), "expected 3 numbers"),
    "quoted": (_replace(2, '"1120","60","40"'), "is not a decimal number"),
    "typo in first row": ("\n".join(["0,0,0x", *STATIONS[1:]]).encode() + b"\n",
                          "'0x' is not a decimal number"),
    # rows of the wrong size
    "two numbers": (_replace(2, "1120,60"), "expected 3 numbers"),
    "four numbers": (_replace(2, "1120,60,40,7"), "expected 3 numbers"),
    "two headers": (_rows(*STATIONS, header=HEADER + HEADER), "is not a decimal number"),
    # ranges: the FMU's limits
    "inc 200": (_replace(2, "1120,200,40"), "inclination 200 deg is outside [0, 180]"),
    "inc -20": (_replace(2, "1120,-20,40"), "inclination -20 deg is outside [0, 180]"),
    "MD < 0": (_replace(0, "-10,0,0"), "MD -10 m is below the minimum 0"),
    "MD repeats": (_replace(2, "400,60,40"), "MD 400 m does not increase"),
    "MD goes back": (_replace(2, "300,60,40"), "MD 300 m does not increase"),
    "one station": (_rows("0,0,0"), "has 1 stations; at least 2 are needed"),
    "empty": (b"", "has 0 stations"),
    "header only": (HEADER.encode(), "has 0 stations"),
    "line too long": (_replace(2, "1120,60," + "4" * 600), "is longer than 510 characters"),
    "random bytes": (bytes(range(256)) * 3, "surveyFile:"),
}
#: Binary files: both readers refuse them, in words of their own (the C reader stops a line at
#: a NUL byte).
BINARY = {"random bytes"}
