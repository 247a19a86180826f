"""Drop-in checks of the binaries: the source FMU rebuilt by fmpy (an importer's own build),
the exported symbols on linux64 and win64, and the Windows DLL's dependencies."""

from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

import pytest

import dropin
from harness.fmu import FAST_PATH_SYMBOL

# A DLL may import only what every Windows has: the kernel and the C runtime Windows ships.
WINDOWS_SYSTEM_DLLS = {"kernel32.dll", "msvcrt.dll"}


@pytest.fixture(scope="module")
def plant_record():
    return dropin.plant_record(stop_time=20.0)


@pytest.mark.parametrize("model", dropin.MODELS)
def test_source_fmu_compiles_with_fmpy_and_gives_identical_results(model, tmp_path, plant_record):
    """`fmpy compile` (fmpy.build: CMake over the XML's <SourceFiles>, all warnings as errors)
    builds binaries/linux64 from sources/ alone; the rebuilt binary's outputs equal ours bit
    for bit."""
    dropin.which("cmake")
    src_only = tmp_path / f"{model}.fmu"
    dropin.strip_binaries(dropin.fmu_path(model), src_only)
    proc = subprocess.run(
        [dropin.which("fmpy"), "compile", "--all-warnings", "--warning-as-error", str(src_only)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stdout
    names = zipfile.ZipFile(src_only).namelist()
    assert f"binaries/linux64/{model}.so" in names, names
    ours = dropin.reference_run(model, dropin.fmu_path(model), 20.0, plant_record)
    rebuilt = dropin.reference_run(model, src_only, 20.0, plant_record)
    dropin.assert_runs_identical(ours, rebuilt)


def _linux_exports(so: bytes, tmp_path: Path) -> list[str]:
    path = tmp_path / "lib.so"
    path.write_bytes(so)
    out = subprocess.run(["nm", "-D", "--defined-only", str(path)], check=True,
                         stdout=subprocess.PIPE, text=True).stdout
    return [line.split()[-1] for line in out.splitlines() if line.strip()]


@pytest.mark.parametrize("model", dropin.MODELS)
def test_linux64_exports_only_fmi2_functions(model, tmp_path):
    so = zipfile.ZipFile(dropin.fmu_path(model)).read(f"binaries/linux64/{model}.so")
    exports = _linux_exports(so, tmp_path)
    assert "fmi2DoStep" in exports and "fmi2GetFMUstate" in exports
    # beside the FMI functions exactly one symbol: the documented, non-standard many-steps
    # extension (fmu_src/fmi/fmu_steps.h)
    extra = [s for s in exports if not s.startswith("fmi2") and not s.startswith("_")]
    assert extra == [FAST_PATH_SYMBOL]


def _pe_tables(dll: Path) -> tuple[str, list[str], list[str]]:
    """(file format, exported names, imported DLLs) as mingw-w64's objdump reads them."""
    objdump = dropin.which("x86_64-w64-mingw32-objdump")
    text = subprocess.run([objdump, "-p", str(dll)], check=True, stdout=subprocess.PIPE,
                          text=True).stdout
    fmt = re.search(r"file format (\S+)", text)
    table = text.split("[Ordinal/Name Pointer] Table", 1)
    exports = re.findall(r"^\s*\[\s*\d+\]\s+(\S+)$", table[1].split("\n\n", 1)[0], re.M) \
        if len(table) == 2 else []
    imports = re.findall(r"DLL Name:\s*(\S+)", text)
    return (fmt.group(1) if fmt else "?"), exports, imports


@pytest.mark.parametrize("model", dropin.MODELS)
def test_win64_dll_exports_only_fmi2_and_needs_only_windows_system_libraries(model, tmp_path):
    names = zipfile.ZipFile(dropin.fmu_path(model)).namelist()
    member = f"binaries/win64/{model}.dll"
    if member not in names:
        dropin.missing_tool("mingw-w64 (dist FMU built without binaries/win64)")
    dll = tmp_path / f"{model}.dll"
    dll.write_bytes(zipfile.ZipFile(dropin.fmu_path(model)).read(member))
    fmt, exports, imports = _pe_tables(dll)
    assert fmt == "pei-x86-64"
    linux = set(_linux_exports(zipfile.ZipFile(dropin.fmu_path(model)).read(
        f"binaries/linux64/{model}.so"), tmp_path))
    assert set(exports) == {s for s in linux if s.startswith("fmi2")} | {FAST_PATH_SYMBOL}
    assert imports and {d.lower() for d in imports} <= WINDOWS_SYSTEM_DLLS, imports
