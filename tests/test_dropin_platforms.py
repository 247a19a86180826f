"""The binaries of every platform: what is run and what is only checked.

- Run: binaries/aarch64-linux (FMI 3), built by Debian's gcc-aarch64-linux-gnu, under
  qemu-user with tests/c/fmu_driver3.c cross-compiled beside it, on each model's reference run
  (tests/c/fmu_args.py): every call fmi3OK, the state round trip bit for bit, and the outputs
  equal to binaries/x86_64-linux's to 1e-9 of each output's largest magnitude (another
  architecture and libm: not bit for bit). (binaries/win64 runs under Wine:
  test_dropin_windows.py.)
- Checked only (no macOS here): each darwin binary (darwin64 in FMI 2, x86_64-darwin and
  aarch64-darwin in FMI 3, built by zig cc from PyPI's ziglang) is a Mach-O dynamic library of
  the right CPU type, read with PyPI's lief, exporting exactly the FMI functions of its
  version that the Linux binary exports, and the one documented non-standard extension
  (drillstringDoSteps, fmu_src/fmi/fmu_steps.h); the Windows DLLs of FMI 3 likewise export exactly
  them (their FMI 2 twins: test_dropin_builds.py).
- Every FMU carries its version's platforms.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import dropin
from harness.fmu import FAST_PATH_SYMBOL

sys.path.insert(0, str(dropin.ROOT / "tests" / "c"))
from fmu_args import driver_args  # noqa: E402

#: Largest platform difference allowed, relative to each output's largest magnitude.
RELATIVE_TOLERANCE = 1e-9
PLATFORMS = {
    2: {"linux64": "so", "win64": "dll", "darwin64": "dylib"},
    3: {"x86_64-linux": "so", "x86_64-windows": "dll", "aarch64-linux": "so",
        "x86_64-darwin": "dylib", "aarch64-darwin": "dylib"},
}
DARWIN_CPU = {"darwin64": "X86_64", "x86_64-darwin": "X86_64", "aarch64-darwin": "ARM64"}
AARCH64_SYSROOT = Path("/usr/aarch64-linux-gnu")


def _binary(model: str, version: int, platform: str, tmp_path: Path) -> Path:
    member = f"binaries/{platform}/{model}.{PLATFORMS[version][platform]}"
    with zipfile.ZipFile(dropin.fmu_of(model, version)) as z:
        if member not in z.namelist():
            dropin.missing_tool(f"the cross compiler of {platform} (dist FMU built without it)")
        out = tmp_path / f"{version}-{platform}-{Path(member).name}"
        out.write_bytes(z.read(member))
    return out


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("model", dropin.MODELS)
def test_each_fmu_carries_its_platforms(model, version):
    names = set(zipfile.ZipFile(dropin.fmu_of(model, version)).namelist())
    expected = {f"binaries/{p}/{model}.{ext}" for p, ext in PLATFORMS[version].items()}
    missing = expected - names
    if missing and not dropin.in_ci():
        pytest.skip(f"built without the cross compilers of {sorted(missing)} "
                    f"({dropin.INSTALL_HINT})")
    assert not missing, sorted(missing)
    assert {n for n in names if n.startswith("binaries/") and not n.endswith("/")} == expected


def _linux_fmi_exports(model: str, version: int, tmp_path: Path) -> set[str]:
    so = _binary(model, version, "linux64" if version == 2 else "x86_64-linux", tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], check=True,
                         stdout=subprocess.PIPE, text=True).stdout
    names = {line.split()[-1] for line in out.splitlines() if line.strip()}
    ours = {n for n in names if not n.startswith("_")}
    assert "fmi%dDoStep" % version in ours and len(ours) > 20
    # the FMI functions and exactly one more: the documented, non-standard many-steps
    # extension (fmu_src/fmi/fmu_steps.h)
    assert FAST_PATH_SYMBOL in ours
    assert all(n.startswith(f"fmi{version}") for n in ours - {FAST_PATH_SYMBOL}), sorted(ours)
    return ours


@pytest.mark.parametrize("platform,version", [("darwin64", 2), ("x86_64-darwin", 3),
                                              ("aarch64-darwin", 3)])
@pytest.mark.parametrize("model", dropin.MODELS)
def test_darwin_binary_is_a_mach_o_of_its_cpu_exporting_exactly_the_fmi_functions(
        model, platform, version, tmp_path):
    lief = pytest.importorskip("lief") if not dropin.in_ci() else __import__("lief")
    binary = lief.parse(str(_binary(model, version, platform, tmp_path)))
    assert isinstance(binary, lief.MachO.Binary), type(binary)
    assert binary.header.file_type == lief.MachO.Header.FILE_TYPE.DYLIB
    assert binary.header.cpu_type == getattr(lief.MachO.Header.CPU_TYPE, DARWIN_CPU[platform])
    # Mach-O symbols carry a leading underscore; names reserved to the implementation (a
    # further "_": the linker's __dso_handle, _mh_dylib_header) are not ours, as on Linux
    names = {s.name[1:] for s in binary.exported_symbols if s.name.startswith("_")}
    exported = {n for n in names if not n.startswith("_")}
    assert exported == _linux_fmi_exports(model, version, tmp_path)
    assert {s.name for s in binary.exported_symbols if not s.name.startswith("_")} == set()


@pytest.mark.parametrize("model", dropin.MODELS)
def test_fmi3_windows_dll_exports_exactly_the_fmi3_functions(model, tmp_path):
    lief = pytest.importorskip("lief") if not dropin.in_ci() else __import__("lief")
    binary = lief.parse(str(_binary(model, 3, "x86_64-windows", tmp_path)))
    assert isinstance(binary, lief.PE.Binary)
    assert binary.header.machine == lief.PE.Header.MACHINE_TYPES.AMD64
    exported = {e.name for e in binary.get_export().entries}
    assert exported == _linux_fmi_exports(model, 3, tmp_path)
    imports = {lib.name.lower() for lib in binary.imports}
    assert imports and imports <= {"kernel32.dll", "msvcrt.dll"}, imports


@pytest.fixture(scope="module")
def aarch64_driver(tmp_path_factory) -> Path:
    cc = dropin.which("aarch64-linux-gnu-gcc")
    if not (AARCH64_SYSROOT / "lib").exists():
        dropin.missing_tool("libc6-dev-arm64-cross")
    out = tmp_path_factory.mktemp("aarch64") / "fmu_driver3"
    return dropin.compile_c(cc, out, [str(dropin.ROOT / "tests" / "c" / "fmu_driver3.c")])


@pytest.fixture(scope="module")
def native_driver(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("native") / "fmu_driver3"
    return dropin.compile_c(os.environ.get("CC", "cc"), out,
                            [str(dropin.ROOT / "tests" / "c" / "fmu_driver3.c")])


@pytest.mark.parametrize("model", dropin.MODELS)
def test_aarch64_binary_runs_under_qemu_like_x86_64(model, aarch64_driver, native_driver,
                                                     tmp_path):
    qemu = shutil.which("qemu-aarch64") or dropin.which("qemu-aarch64")
    fmu = dropin.unpack_with_binary(dropin.fmi3_path(model), f"binaries/aarch64-linux/{model}.so",
                                    tmp_path / "fmu", "gcc-aarch64-linux-gnu")
    token, *rest = driver_args(model)
    resources = str(fmu / "resources") + os.sep
    x86, arm = tmp_path / "x86_64.csv", tmp_path / "aarch64.csv"
    dropin.run_master([str(native_driver), "--csv", str(x86),
                       str(fmu / "binaries" / "x86_64-linux" / f"{model}.so"), token, resources,
                       *rest])
    dropin.run_master([qemu, "-L", str(AARCH64_SYSROOT), str(aarch64_driver), "--csv", str(arm),
                       str(fmu / "binaries" / "aarch64-linux" / f"{model}.so"), token, resources,
                       *rest])
    a = np.loadtxt(x86, delimiter=",", ndmin=2)
    b = np.loadtxt(arm, delimiter=",", ndmin=2)
    stop, step = float(rest[0]), float(rest[1])
    assert a.shape[0] == round(stop / step) and np.isfinite(b).all()
    assert np.ptp(a[:, 1:], axis=0).max() > 0.0  # a real run: the outputs move
    rel = dropin.relative_difference(a, b)
    print(f"{model}: aarch64 (qemu) vs x86_64, largest difference {rel:.3g} of the range")
    assert rel <= RELATIVE_TOLERANCE, rel
