"""A sweep of hostile inputs through the command line (issue 28): each one ends in exit status 2
with one line naming the real cause, or, for a legitimate variant, in the same result as the
plain input; never a silent number, an "unexpected" error or a hang.

Kinds (counted by ``test_the_sweep_covers_every_kind``):

- ``survey``: the survey files of tests/hostile.py through ``well show``, ``simulate --set
  surveyFile=``, a campaign spec's well and ``estimate`` of rig data with that well;
- ``well``: wrong values in a well file through ``well show`` and ``simulate --well``;
- ``record``: records that cannot be friction (a torque that does not move, in another unit,
  negated, swapped channels, a flat RPM, 0.05 Hz) through ``estimate`` with every method and
  through ``rdf``;
- ``output``: every output option given an empty name, a file for a folder, a path under a
  file, an unwritable place, another command's folder, a folder for a figure, a wrong suffix;
- ``size``: campaign specs and options whose size no machine holds, refused before the work;
- ``spec``: campaign-spec values of the wrong type;
- ``fmu``: the FMI 3.0 FMU, another model's FMU or a file that is no FMU, given for the plant;
- ``options``: comparisons whose records are shorter than a method needs.

Each case runs ``workflows.cli.main`` in this process under a 60 s alarm (a hang fails it);
a refusal must leave the output paths it names unwritten.
"""

from __future__ import annotations

import json
import signal
from collections import Counter
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest

import harness
from estimators.methods import NAMES
from hostile import PLAIN, SURVEYS
from workflows.cases import case as paper_case
from workflows.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
#: Seconds one case may take before it counts as a hang.
HANG = 60


@dataclass(frozen=True)
class Case:
    """One hostile input: its kind, the command line and what the refusal must say (None: a
    legitimate variant, exit 0); ``unwritten``: paths that must not exist afterwards."""

    kind: str
    name: str
    argv: list[str]
    fragment: str | None
    unwritten: tuple[Path, ...] = ()


@contextmanager
def _alarm(seconds: int) -> Iterator[None]:
    def hang(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, hang)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _run(case: Case, capsys) -> str | None:
    """What is wrong with how ``case`` ended (None: nothing)."""
    try:
        with _alarm(HANG):
            status = main(case.argv)
    except TimeoutError as exc:
        return f"hang: {exc}"
    got = capsys.readouterr()
    lines = got.err.strip().splitlines()
    if case.fragment is None:
        return None if status == 0 else f"status {status}: {got.err[-600:]!r}"
    problems = []
    if status != 2:
        problems.append(f"status {status}")
    if len(lines) != 1 or not lines[0].startswith("error: "):
        problems.append(f"stderr {got.err[-600:]!r}")
    elif case.fragment not in lines[0]:
        problems.append(f"{lines[0]!r} does not say {case.fragment!r}")
    if "unexpected" in got.err or "Traceback" in got.err:
        problems.append("unexpected error")
    problems += [f"{p} was written" for p in case.unwritten if p.exists()]
    return "; ".join(problems) or None


def _sweep(cases: list[Case], capsys) -> None:
    bad = [f"[{c.kind}] {c.name}: {why}" for c in cases if (why := _run(c, capsys))]
    assert bad == [], "\n".join(bad)


# ---- the inputs ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def place(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("hostile")
    (d / "a-file").write_text("not a folder")
    (d / "foreign").mkdir()
    (d / "foreign" / "notes.txt").write_text("someone's files")
    kinds = {"campaign": "spec.json", "compare": "experiment.json", "ml-study": "metrics.json",
             "simulate": "simulation.csv", "well show": "well_path.png",
             "well sample": "index.json"}
    for kind, marker in kinds.items():
        (d / f"a {kind} folder").mkdir()
        (d / f"a {kind} folder" / marker).write_text("{}")
    return d


def _well_with(folder: Path, name: str, survey: bytes | None = None,
               edit: tuple[str, str] | None = None) -> Path:
    """The example well file with its own survey (or the example's) and one edit."""
    text = (EXAMPLES / "example_well.toml").read_text()
    survey_path = folder / f"{name}.csv"
    survey_path.write_bytes(survey if survey is not None
                            else (EXAMPLES / "example_survey.csv").read_bytes())
    text = text.replace('"example_survey.csv"', json.dumps(survey_path.name))
    if edit is not None:
        assert edit[0] in text, edit
        text = text.replace(edit[0], edit[1], 1)
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


RIG = ["--column", "omega_td=RPM", "--column", "tau_m=TORQUE", "--column", "tau_surface=STRQ"]


def survey_cases(place: Path) -> list[Case]:
    d = place / "surveys"
    d.mkdir(exist_ok=True)
    out: list[Case] = []
    for k, (name, (data, fragment)) in enumerate(sorted(SURVEYS.items())):
        well = _well_with(d, f"s{k}", data)
        survey = d / f"s{k}.csv"
        figs, sim = place / "figs" / f"s{k}", place / "sims" / f"s{k}"
        out.append(Case("survey", f"well show: {name}",
                        ["well", "show", str(well), "--out", str(figs)], fragment,
                        () if fragment is None else (figs,)))
        out.append(Case("survey", f"simulate surveyFile: {name}",
                        ["simulate", "--set", f"surveyFile={survey}", "--set", "nCells=200",
                         "--stop-time", "0.5", "--out", str(sim)], fragment,
                        () if fragment is None else (sim,)))
        if fragment is None:
            continue
        spec = d / f"s{k}.json"
        spec.write_text(json.dumps({"name": f"s{k}", "well": well.name, "stop_time": 1.0}))
        camp = place / "camps" / f"s{k}"
        out.append(Case("survey", f"campaign well: {name}",
                        ["campaign", str(spec), "--out", str(camp), "--workers", "0"], fragment,
                        (camp,)))
        out.append(Case("survey", f"estimate rig data: {name}",
                        ["estimate", str(EXAMPLES / "rig_data.csv"), "--well", str(well),
                         "--method", "baseline", *RIG], fragment))
    return out


#: (name, (old, new) in the example well file, what the refusal names).
WELL_EDITS = [
    ("G 1e-3 Pa", ("G = 61e9\nrho", "G = 1e-3\nrho"), "no drill-string material has a G"),
    ("G 1e-3 Pa in the BHA", ("G = 67e9", "G = 1e-3"), "section[1].G = 0.001"),
    ("G negative", ("G = 67e9", "G = -67e9"), "section[1].G = -67000000000.0: must be > 0"),
    ("G as a length", ("G = 67e9", 'G = "67 m"'), "not a"),
    ("G in GPa as a number", ("G = 67e9", "G = 67"), "a bare number is Pa"),
    ("G in MPa", ("G = 67e9", 'G = "67 MPa"'), "(6.7e+07 Pa): no drill-string material"),
    ("rho in g/cm3 as a number", ("rho = 7850.0", "rho = 7.85"), "no drill-string material has a rho"),
    ("bit depth below the model's minimum", ("bit_depth = 2300.0", "bit_depth = 0.5"),
     "must be >= 1 m (the model's limit for bitDepth)"),
    ("bit depth beyond the survey", ("bit_depth = 2300.0", "bit_depth = 3500.0"),
     "above the bit"),
    ("bit depth above the model's maximum", ("bit_depth = 2300.0", "bit_depth = 3e4"),
     "must be <= 20000 m"),
    ("od 5 km", ('od = "8 in"', 'od = "5 km"'), "must be <= 2 m"),
    ("id above od", ('id = "2.8125 in"', 'id = "9 in"'), "must be below section[1].od"),
    ("negative length", ("length = 180.0", "length = -180.0"), "must be > 0"),
    ("sections longer than the bit depth", ("length = 180.0", "length = 2280.0"),
     "not less than bit_depth"),
    ("k_t negative", ("k_t = 0.1 ", "k_t = -0.1 "), "friction.k_t = -0.1: must be >= 0"),
    ("k_t above the model's maximum", ("k_t = 0.1 ", "k_t = 5000.0 "), "must be <= 1000"),
    ("mu_k above mu_s", ("mu_k = 0.17", "mu_k = 0.5"), "must not exceed friction.mu_s"),
    ("mu_s above 1", ("mu_s = 0.30", "mu_s = 3.0"), "must be <= 1"),
    ("omega_c zero", ('omega_c = "14 rpm"', "omega_c = 0.0"), "must be > 0"),
    ("omega_c as a torque", ('omega_c = "14 rpm"', 'omega_c = "14 N*m"'), "not a"),
    ("mud denser than steel", ("mud_density = 1250.0", "mud_density = 9000.0"),
     "must be below the density of section"),
    ("unknown normal-force model", ('model = "softString"', 'model = "soft"'),
     "did you mean 'softString'?"),
    ("unknown key", ("k_t = 0.1 ", "kt = 0.1 "), "unknown key 'friction.kt'"),
    ("J negative", ("J = 2900.0", "J = -2900.0"), "top_drive.J = -2900.0: must be > 0"),
    ("a unit that is no unit", ('od = "8 in"', 'od = "8 zorks"'), "unknown unit 'zorks'"),
    ("no survey file", ('survey = ', 'survey = "nowhere.csv"\n# '), "no such file"),
    ("not TOML", ('name = "Example well"', "name = Example well"), "not valid TOML"),
]


def well_cases(place: Path) -> list[Case]:
    d = place / "wells"
    d.mkdir(exist_ok=True)
    out = []
    for k, (name, edit, fragment) in enumerate(WELL_EDITS):
        well = _well_with(d, f"w{k}", edit=edit)
        figs, sim = place / "figs" / f"w{k}", place / "sims" / f"w{k}"
        out.append(Case("well", f"well show: {name}", ["well", "show", str(well), "--out",
                                                        str(figs)], fragment, (figs,)))
        out.append(Case("well", f"simulate --well: {name}",
                        ["simulate", "--well", str(well), "--out", str(sim)], fragment, (sim,)))
    bom = _well_with(d, "bom")
    bom.write_bytes(b"\xef\xbb\xbf" + bom.read_bytes())
    out.append(Case("well", "well show: a well file with a BOM", ["well", "show", str(bom),
                                                                   "--out", str(d / "bom")],
                    None))
    return out


def _impossible(rec: harness.Record) -> dict[str, tuple[harness.Record, str]]:
    both = lambda f: {"tau_m": f(rec.tau_m), "tau_surface": f(rec.tau_surface)}  # noqa: E731
    return {
        "all-zero torque": (replace(rec, **both(np.zeros_like)), "does not move"),
        "torque 738x too small": (replace(rec, **both(lambda x: x / 737.56)),
                                  "of this string's own damping torque"),
        "torque 1000x too large": (replace(rec, **both(lambda x: x * 1e3)),
                                   "times what a friction factor of 1 gives"),
        "flat RPM": (replace(rec, omega_td=np.full_like(rec.omega_td, 2 * np.pi)),
                     "omega_td does not move"),
        "negated torque": (replace(rec, **both(np.negative)), "while the string turns forwards"),
        "negated speed": (replace(rec, omega_td=-rec.omega_td), "does not turn forwards"),
        "swapped channels": (replace(rec, omega_td=rec.tau_m.copy(), tau_m=rec.omega_td.copy(),
                                     tau_surface=rec.omega_td.copy()),
                             "not a top-drive speed in rad/s"),
        "0.05 Hz": (replace(rec, time=rec.time * 2000.0, sample_rate=rec.sample_rate / 2000.0),
                    "lowest torsional mode"),
    }


def record_cases(place: Path) -> list[Case]:
    d = place / "records"
    d.mkdir(exist_ok=True)
    rec = harness.add_noise(harness.simulate(paper_case("1").start_values, stop_time=120.0),
                            10.0, 0)
    out = []
    for k, (name, (bad, fragment)) in enumerate(_impossible(rec).items()):
        path = bad.save(d / f"r{k}.npz")
        for method in NAMES:
            out.append(Case("record", f"estimate --method {method}: {name}",
                            ["estimate", str(path), "--method", method], fragment))
        out.append(Case("record", f"rdf: {name}", ["rdf", str(path)], fragment))
    return out


def output_cases(place: Path, record: Path, spec: Path) -> list[Case]:
    """Every output option and what it must not be given."""
    file, d = place / "a-file", place
    well = str(EXAMPLES / "example_well.toml")
    folders = {  # command -> argv before its --out
        "simulate": ["simulate", "--stop-time", "0.5"],
        "campaign": ["campaign", str(spec)],
        "compare": ["compare", "--runs", "1"],
        "ml-study": ["ml-study"],
        "well show": ["well", "show", well],
        "well sample": ["well", "sample", "2"],
    }
    bad_dirs = [
        ("an empty name", "", "expected a folder, got ''"),
        ("a blank name", "  ", "expected a folder"),
        ("an existing file", str(file), "is a file, not a folder"),
        ("a path under a file", str(file / "x"), "is a file, so nothing can be written under"),
        ("/sys", "/sys/drillstring-out", "cannot write into /sys"),
        ("/proc", "/proc/drillstring/out", "cannot write into /proc"),
    ]
    out = []
    for cmd, head in folders.items():
        for name, value, fragment in bad_dirs:
            out.append(Case("output", f"{cmd} --out {name}", [*head, "--out", value], fragment))
        for other in folders:
            if other != cmd:
                out.append(Case("output", f"{cmd} --out a {other} folder",
                                [*head, "--out", str(d / f"a {other} folder")],
                                f"holds the output of {other}"))
        if cmd in ("campaign", "compare", "ml-study"):
            out.append(Case("output", f"{cmd} --out a folder of other files",
                            [*head, "--out", str(d / "foreign")], "holds other files"))
    files = {
        "simulate --record": (["simulate", "--stop-time", "0.5", "--out", str(d / "s"),
                               "--record"], ".npz"),
        "estimate --plot": (["estimate", str(record), "--method", "baseline", "--plot"],
                            ".png"),
        "rdf --plot": (["rdf", str(record), "--plot"], ".png"),
    }
    for opt, (head, suffix) in files.items():
        bad_files = [
            ("an empty name", "", "expected a file name, got ''"),
            ("a folder", str(d / "foreign"), "is a folder: give the name of the file to write"),
            ("a name ending in /", str(d / "new") + "/", "is a folder: give the name of the file"),
            ("no suffix", str(d / "result"), f"result{suffix}"),
            ("a .csv name", str(d / "result.csv"), "is written as"),
            ("a path under a file", str(file / f"x{suffix}"), "is a file, so nothing"),
            ("/sys", f"/sys/x{suffix}", "cannot write into /sys"),
        ]
        for name, value, fragment in bad_files:
            out.append(Case("output", f"{opt} {name}", [*head, value], fragment,
                            (d / "s",) if opt.startswith("simulate") else ()))
    return out


def _spec_file(folder: Path, name: str, content: dict) -> Path:
    path = folder / f"{name}.json"
    path.write_text(json.dumps({"name": name, **content}))
    return path


def size_cases(place: Path) -> list[Case]:
    d = place / "sizes"
    d.mkdir(exist_ok=True)
    specs = {
        "seeds 100000000": ({"seeds": 100000000, "noise": {"snr_db": 10}},
                            "seeds = 100000000: a campaign lists at most 1e+06 runs"),
        "random.n 1e8": ({"random": {"n": 100000000, "ranges": {"mu_s": [0.2, 0.5]}}},
                         "the spec makes 1e+08 runs"),
        "a grid of 1e8 points": ({"grid": {"mu_s": [0.3] * 10000, "omega_c": [1.4] * 10000}},
                                 "the spec makes 1e+08 runs"),
        "grid x random x seeds": ({"grid": {"mu_s": [0.3] * 100},
                                   "random": {"n": 1000, "ranges": {"omega_c": [1, 2]}},
                                   "seeds": 100, "noise": {"snr_db": 10}},
                                  "the spec makes 1e+07 runs (100 (grid.mu_s) x 1000"),
        "stop_time 1e7": ({"stop_time": 1e7}, "is 1e+09 samples; a record holds at most 2e+07"),
        "sample_rate 1e9": ({"sample_rate": 1e9}, "samples; a record holds at most"),
        "records beyond the disk": ({"stop_time": 2000.0, "seeds": 200000,
                                     "noise": {"snr_db": 10}}, "GB free"),
    }
    out = []
    for k, (name, (content, fragment)) in enumerate(specs.items()):
        path = d / f"z{k}.json"
        path.write_text(json.dumps({"name": f"z{k}", **content}))
        camp = place / "camps" / f"z{k}"
        out.append(Case("size", f"campaign: {name}",
                        ["campaign", str(path), "--out", str(camp), "--workers", "0"], fragment,
                        (camp,)))
    sim = place / "sims" / "sizes"
    out += [
        Case("size", "simulate --stop-time 1e9", ["simulate", "--stop-time", "1e9", "--out",
                                                  str(sim)], "samples; at most", (sim,)),
        Case("size", "simulate --step 1e-9", ["simulate", "--step", "1e-9", "--out", str(sim)],
             "samples; at most", (sim,)),
        Case("size", "well sample 1e8 wells", ["well", "sample", "100000000", "--out",
                                               str(place / "wells-1e8")],
             "N = 100000000: a campaign takes at most 1e+06 runs", (place / "wells-1e8",)),
        Case("size", "a campaign over 1e8 wells of the prior", [
            "campaign", str(_spec_file(d, "prior-1e8", {"wells": {"prior": {"n": 100000000,
                                                                            "seed": 1}}})),
            "--out", str(place / "camps" / "prior-1e8"), "--workers", "0"],
             "the spec makes 1e+08 runs (100000000 (wells))", (place / "camps" / "prior-1e8",)),
        Case("size", "compare --runs 1e8", ["compare", "--runs", "100000000", "--out",
                                           str(place / "cmp-runs")],
             "--runs 100000000: a campaign lists at most 1e+06", (place / "cmp-runs",)),
        Case("size", "ml-study --case-runs 1e8", ["ml-study", "--case-runs", "100000000",
                                                  "--out", str(place / "ml-runs")],
             "--case-runs 100000000: a campaign lists at most", (place / "ml-runs",)),
        Case("size", "ml-study --scale 1e6", ["ml-study", "--scale", "1e6", "--workers", "0",
                                              "--out", str(place / "ml-scale")],
             "--scale 1e+06 makes dataset ds1-x1e+06 of 1e+09 points", (place / "ml-scale",)),
        Case("size", "compare --observer-duration 1e6",
             ["compare", "--observer-duration", "1000000", "--out", str(place / "cmp-long")],
             "samples; at most", (place / "cmp-long",)),
    ]
    return out


def spec_cases(place: Path) -> list[Case]:
    d = place / "specs"
    d.mkdir(exist_ok=True)
    specs = {
        "seeds as text": ({"seeds": "ten"}, "seeds = 'ten': expected a count"),
        "seeds 1e8 as a float": ({"seeds": 1e8}, "seeds = 100000000.0: expected a count"),
        "seeds repeated": ({"seeds": [1, 1]}, "seeds must be distinct"),
        "a negative seed": ({"seeds": [-1]}, "seeds must be non-negative integers"),
        "grid value not a list": ({"grid": {"mu_s": 0.3}}, "grid.mu_s: expected a non-empty list"),
        "an unknown variable": ({"fixed": {"mu_z": 0.3}}, "has no variable 'mu_z'"),
        "stop_time zero": ({"stop_time": 0.0}, "stop_time must be positive"),
        "sample_rate negative": ({"sample_rate": -100.0}, "sample_rate must be positive"),
        "random without ranges": ({"random": {"n": 3}}, "random.ranges is empty"),
        "a name with a slash": ({"name": "a/b"}, "name must be non-empty and contain no slash"),
    }
    out = []
    for k, (name, (content, fragment)) in enumerate(specs.items()):
        path = d / f"t{k}.json"
        path.write_text(json.dumps({"name": f"t{k}", **content}))
        camp = place / "camps" / f"t{k}"
        out.append(Case("spec", f"campaign: {name}", ["campaign", str(path), "--out", str(camp),
                                                      "--workers", "0"], fragment, (camp,)))
    return out


def fmu_cases(place: Path) -> list[Case]:
    """The FMI 3.0 FMU, another model's FMU, a file that is no FMU, given for the plant."""
    fmu3 = ROOT / "dist" / "fmi3" / "DrillString.fmu"
    observer = ROOT / "dist" / "fmi2" / "FrictionObserver.fmu"
    broken = place / "broken.fmu"
    broken.write_bytes((ROOT / "dist" / "DrillString.fmu").read_bytes()[:50000])
    text = place / "text.fmu"
    text.write_text("not an FMU")
    fmi3 = "is an FMI 3.0 FMU; the harness runs FMI 2.0 FMUs only"
    plant = "(model FrictionObserver) has no tau_m, omega_td, tau_surface"
    unreadable = "not a readable FMU (BadZipFile"
    out = [
        Case("fmu", "simulate --fmu FMI 3", ["simulate", "--fmu", str(fmu3), "--out",
                                            str(place / "sim3")], fmi3, (place / "sim3",)),
        Case("fmu", "simulate --fmu FMI 3 --set", ["simulate", "--fmu", str(fmu3), "--set",
                                                   "mu_s=0.4", "--out", str(place / "sim3")],
             fmi3, (place / "sim3",)),
        Case("fmu", "simulate --fmu the observer", ["simulate", "--fmu", str(observer),
                                                    "--out", str(place / "simo")], plant,
             (place / "simo",)),
        Case("fmu", "simulate --fmu a truncated FMU", ["simulate", "--fmu", str(broken),
                                                       "--out", str(place / "simb")],
             unreadable, (place / "simb",)),
        Case("fmu", "simulate --fmu a text file", ["simulate", "--fmu", str(text), "--out",
                                                   str(place / "simb")], unreadable),
    ]
    for name, fmu, fragment in (("FMI 3", fmu3, fmi3), ("the observer", observer, plant),
                                ("a truncated FMU", broken, unreadable),
                                ("a text file", text, unreadable),
                                ("no such file", place / "nowhere.fmu", "does not exist")):
        spec = place / f"fmu-{len(out)}.json"
        spec.write_text(json.dumps({"name": "fmu", "fmu": str(fmu), "stop_time": 1.0}))
        camp = place / "camps" / spec.stem
        out.append(Case("fmu", f"a campaign spec's fmu: {name}",
                        ["campaign", str(spec), "--out", str(camp), "--workers", "0"], fragment,
                        (camp,)))
    return out


def option_cases(place: Path) -> list[Case]:
    def compare(*args: str) -> list[str]:
        return ["compare", "--out", str(place / "cmp-short"), *args]

    return [
        Case("options", "compare --duration 5 --observer-duration 30",
             compare("--duration", "5", "--observer-duration", "30"),
             "observer needs at least 60 s (--observer-duration 30); ml needs at least 60 s "
             "(--duration 5)", (place / "cmp-short",)),
        Case("options", "compare rdf --duration 2", compare("--method", "rdf", "--duration", "2"),
             "rdf needs at least 2.88 s (--duration 2)"),
        Case("options", "compare baseline --duration 9",
             compare("--method", "baseline", "--duration", "9"), "baseline needs at least 10.02 s"),
        Case("options", "compare ml --duration 30", compare("--method", "ml", "--duration", "30"),
             "ml needs at least 60 s (--duration 30)"),
        Case("options", "compare observer --observer-duration 50",
             compare("--method", "observer", "--observer-duration", "50", "--duration", "50"),
             "observer needs at least 60 s"),
        Case("options", "compare hybrid --observer-duration 2",
             compare("--method", "hybrid", "--observer-duration", "2", "--duration", "2"),
             "hybrid needs at least 2.88 s (--observer-duration 2)"),
    ]


@pytest.fixture(scope="module")
def files(place) -> dict[str, Path]:
    rec = harness.add_noise(harness.simulate({"nCells": 300}, stop_time=120.0), 10.0, 0)
    spec = place / "good.json"
    spec.write_text(json.dumps({"name": "good", "fixed": {"nCells": 200}, "stop_time": 1.0}))
    return {"record": rec.save(place / "good.npz"), "spec": spec}


def all_cases(place: Path, files: dict[str, Path]) -> list[Case]:
    return (survey_cases(place) + well_cases(place) + record_cases(place)
            + output_cases(place, files["record"], files["spec"]) + size_cases(place)
            + spec_cases(place) + fmu_cases(place) + option_cases(place))


# ---- the sweep ---------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["survey", "well", "record", "output", "size", "spec", "fmu",
                                  "options"])
def test_every_hostile_input_is_refused_naming_the_cause(place, files, capsys, kind):
    builders = {"survey": lambda: survey_cases(place), "well": lambda: well_cases(place),
                "record": lambda: record_cases(place),
                "output": lambda: output_cases(place, files["record"], files["spec"]),
                "size": lambda: size_cases(place), "spec": lambda: spec_cases(place),
                "fmu": lambda: fmu_cases(place), "options": lambda: option_cases(place)}
    _sweep(builders[kind](), capsys)


def test_the_sweep_covers_every_kind(place, files):
    """At least 300 inputs, each kind represented; the counts are what the report quotes."""
    counts = Counter(c.kind for c in all_cases(place, files))
    print(dict(counts), sum(counts.values()))
    assert sum(counts.values()) >= 300, counts
    assert min(counts.values()) >= 3, counts


def test_a_legitimate_survey_variant_gives_the_same_well(place, capsys):
    """The legitimate survey variants describe the same well as the plain file: well show
    prints the same lines (bit position, Coulomb integral, start values) for each."""
    d = place / "legit"
    d.mkdir(exist_ok=True)

    def shown(name: str, data: bytes) -> list[str]:
        well = _well_with(d, name, data)
        assert main(["well", "show", str(well), "--out", str(d / name)]) == 0
        text = capsys.readouterr().out
        return [line.replace(str(d / name), "X").replace(f"{name}.csv", "X.csv")
                for line in text.splitlines() if "wrote" not in line and "toml" not in line]

    plain = shown("plain", PLAIN)
    for k, (name, (data, fragment)) in enumerate(sorted(SURVEYS.items())):
        if fragment is None:
            assert shown(f"v{k}", data) == plain, name


def test_a_step_within_the_declared_limit_is_refused_at_once(runner):
    """fmi2DoStep with h = 1e6 s (DrillString's declared limit) took ~50 minutes in one call;
    now it is refused at once with fmi2Error, naming the step and the limit, and the instance
    steps on."""
    import time

    from harness.fmu import FmuError

    runner.start({})
    t0 = time.perf_counter()
    with pytest.raises(FmuError, match=r"communicationStepSize = 1e\+06 s needs 1\.2e\+09 solver "
                                       r"steps .* one call takes at most 1000000"):
        runner.do_step(1e6)
    assert time.perf_counter() - t0 < 1.0
    runner.time = 0.0
    runner.do_step(0.01)


def test_the_harness_refuses_an_fmi3_fmu_plainly():
    from harness.fmu import FmiVersionError, FmuRunner

    with pytest.raises(FmiVersionError, match="is an FMI 3.0 FMU; the harness runs FMI 2.0"):
        FmuRunner(ROOT / "dist" / "fmi3" / "DrillString.fmu")
