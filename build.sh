#!/usr/bin/env bash
# Build the FMUs into dist/ and set up the Python environment in .venv.
#
#   ./build.sh          set up .venv (first time) and build the FMUs into dist/
#   ./build.sh test     the same, then run the whole test suite (what CI runs)
#   ./build.sh demo     the same, then run the main job
#
# Writes dist/fmi2/*.fmu (FMI 2.0: linux64, win64, darwin64) and dist/fmi3/*.fmu (FMI 3.0:
# x86_64-linux, x86_64-windows, aarch64-linux, x86_64-darwin, aarch64-darwin), each platform
# whose compiler is installed; dist/*.fmu are copies of the FMI 2 ones;
# dist/fmi2/ and dist/fmi3/DrillStringWithObserver.ssp wire each version's two FMUs (SSP 1.0),
# dist/DrillStringWithObserver.ssp is a copy of the FMI 2 one.
#
# Environment: CC (default cc), EXTRA_CFLAGS (e.g. sanitizer flags, for a private build of
# the x86-64 Linux binaries), MINGW_CC, AARCH64_CC, ZIG (cross compilers, defaults below;
# empty: that platform is left out).
set -euo pipefail
cd "$(dirname "$0")"
ROOT=$PWD
VENV=$ROOT/.venv
PY=$VENV/bin/python
MODELS=(DrillString FrictionObserver)

# Disk needed to install .venv: torch pulls about 3 GB of CUDA wheels from PyPI even for the
# CPU; pip downloads them to $TMPDIR and installs them into .venv (measured on one disk: peak
# 9.3 GB, the .venv then 6.1 GB). FREE_SPACE_EXTRA_GB adds what runs beside it in $TMPDIR
# (.ci/run: fmi-sim's cargo build).
VENV_FREE_GB=7      # on the checkout's disk
PIP_TEMP_FREE_GB=4  # in $TMPDIR

# Fail before pip starts, naming the figures, rather than with its ENOSPC half-way through.
check_free() {
    local dir=$1 need_gb=$2 free_kb
    free_kb=$(df -Pk "$dir" | awk 'NR == 2 {print $4}')
    if [ "$free_kb" -lt $((need_gb * 1024 * 1024)) ]; then
        echo "build.sh: installing .venv needs ${need_gb} GB free in $dir;" \
            "$((free_kb / 1024)) MB are free (df -h $dir). Free some space and re-run." >&2
        exit 1
    fi
}

require_free_space() {
    local tmp=${TMPDIR:-/tmp} temp_gb=$((PIP_TEMP_FREE_GB + ${FREE_SPACE_EXTRA_GB:-0}))
    if [ "$(df -P "$ROOT" | awk 'NR == 2 {print $1}')" = "$(df -P "$tmp" | awk 'NR == 2 {print $1}')" ]; then
        check_free "$ROOT" $((VENV_FREE_GB + temp_gb))
    else
        check_free "$ROOT" "$VENV_FREE_GB"
        check_free "$tmp" "$temp_gb"
    fi
}

setup_venv() {
    if [ ! -x "$PY" ]; then
        require_free_space
        echo "== creating .venv"
        python3 -m venv "$VENV"
    fi
    local stamp
    stamp="$VENV/.installed-$(sha256sum pyproject.toml | cut -c1-16)"
    if [ ! -f "$stamp" ]; then
        echo "== installing the project and its pinned dependencies into .venv"
        "$PY" -m pip install -q --upgrade pip
        "$PY" -m pip install -q -e ".[test]"
        rm -f "$VENV"/.installed-*
        touch "$stamp"
    fi
}

fmi_headers() {
    "$PY" -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))'
}

# Version-neutral source files of a model, as listed in its XML (flat names, under fmu_src/).
model_sources() {
    "$PY" - "$1" <<'EOF'
import sys, xml.etree.ElementTree as ET
root = ET.parse(f"modelDescription/{sys.argv[1]}.xml").getroot()
print(" ".join(f.get("name") for f in root.iter("File")))
EOF
}

find_source() {
    local f
    for d in fmu_src/fmi fmu_src/fmi2 fmu_src/fmi3 fmu_src/core fmu_src/models; do
        if [ -f "$d/$1" ]; then echo "$d/$1"; return; fi
    done
    echo "build.sh: $1 (listed in the XML) is not under fmu_src/" >&2
    exit 1
}

# Cross compilers, each used when installed (.ci/install-tools.sh installs them and ziglang is
# a test dependency, so CI's FMUs carry every platform); without one, its binaries folder is
# left out and the build says so.
#   MINGW_CC    x86_64-w64-mingw32-gcc (Debian's mingw-w64): win64 / x86_64-windows
#   AARCH64_CC  aarch64-linux-gnu-gcc (Debian's gcc-aarch64-linux-gnu): aarch64-linux (FMI 3)
#   ZIG         zig cc from PyPI's ziglang in .venv: macOS x86-64 (darwin64 / x86_64-darwin)
#               and arm64 (aarch64-darwin, FMI 3)
MINGW_CC=${MINGW_CC-$(command -v x86_64-w64-mingw32-gcc || true)}
MINGW_OBJDUMP=${MINGW_CC%gcc}objdump
AARCH64_CC=${AARCH64_CC-$(command -v aarch64-linux-gnu-gcc || true)}
# the one exported symbol beside the FMI functions: the project's non-standard, optional
# many-steps call (fmu_src/fmi/fmu_steps.h)
EXTENSION=drillstringDoSteps
# what the DLL may import: the Windows system libraries (msvcrt is the C runtime Windows ships)
WIN_SYSTEM_DLLS="KERNEL32.dll msvcrt.dll"
# -ftree-vectorize vectorises the node loop (and its AVX2 variant, drillstring.h DsSimdPath);
# it changes no result: there is no reassociation, and -ffp-contract=off keeps every a*b+c two
# roundings on every target and path (GCC's -std=c99 does so already, Clang's does not)
OPT=(-std=c99 -O2 -ftree-vectorize -ffp-contract=off -Wall -Wextra -Werror)

find_zig() {
    if [ -z "${ZIG+set}" ]; then
        ZIG=""
        if "$PY" -c 'import ziglang' 2>/dev/null; then ZIG="$PY -m ziglang"; fi
    fi
}

check_win_dll() {
    local dll=$1 fmi=$2
    local exports imports extra d
    exports=$("$MINGW_OBJDUMP" -p "$dll" |
        sed -n '/\[Ordinal\/Name Pointer\] Table/,/^$/p' | awk '/\[/ && NR > 1 {print $NF}')
    extra=$(echo "$exports" | grep -v "^$fmi" | grep -vx "$EXTENSION" || true)
    if [ -n "$extra" ] || [ -z "$exports" ]; then
        echo "build.sh: $dll exports non-FMI symbols (or none): $extra" >&2
        exit 1
    fi
    imports=$("$MINGW_OBJDUMP" -p "$dll" | awk '/DLL Name:/ {print $3}')
    for d in $imports; do
        case " $WIN_SYSTEM_DLLS " in
            *" $d "*) ;;
            *) echo "build.sh: $dll depends on $d, not a Windows system library" >&2
               exit 1 ;;
        esac
    done
}

check_elf_exports() {
    local so=$1 fmi=$2 nm=$3 extra
    extra=$("$nm" -D --defined-only "$so" | awk '{print $3}' | grep -v "^$fmi" |
        grep -v '^_' | grep -vx "$EXTENSION" || true)
    if [ -n "$extra" ]; then
        echo "build.sh: $so exports non-FMI symbols: $extra" >&2
        exit 1
    fi
}

# build_binary FMI PLATFORM OUT SOURCES...: one platform's binary of a model (FMI: fmi2|fmi3)
build_binary() {
    local fmi=$1 platform=$2 out=$3
    shift 3
    local inc=(-I"$HEADERS" -I"$GEN" -Ifmu_src/fmi -Ifmu_src/"$fmi" -Ifmu_src/core
               -Ifmu_src/models)
    mkdir -p "$(dirname "$out")"
    case $platform in
        linux64|x86_64-linux)
            # the dynamic cost model vectorises the node loop with SSE2 (portable x86-64)
            # shellcheck disable=SC2086
            ${CC:-cc} "${OPT[@]}" -fvect-cost-model=dynamic -fPIC -fvisibility=hidden -shared \
                ${EXTRA_CFLAGS:-} "${inc[@]}" -o "$out" "$@" -lm
            check_elf_exports "$out" "$fmi" nm ;;
        win64|x86_64-windows)
            # -static-libgcc: no libgcc DLL beside ours; the FMI headers mark the functions
            # __declspec(dllexport), so nothing else is exported
            "$MINGW_CC" "${OPT[@]}" -fvect-cost-model=dynamic -shared -static-libgcc -s \
                "${inc[@]}" -o "$out" "$@" -lm
            check_win_dll "$out" "$fmi" ;;
        aarch64-linux)
            "$AARCH64_CC" "${OPT[@]}" -fPIC -fvisibility=hidden -shared "${inc[@]}" -o "$out" \
                "$@" -lm
            check_elf_exports "$out" "$fmi" "${AARCH64_CC%gcc}nm" ;;
        darwin64|x86_64-darwin|aarch64-darwin)
            # checked by tests/test_dropin_platforms.py (Mach-O, architecture, exports)
            local target=x86_64-macos
            [ "$platform" = aarch64-darwin ] && target=aarch64-macos
            # shellcheck disable=SC2086
            $ZIG cc -target "$target" "${OPT[@]}" -fPIC -fvisibility=hidden -shared \
                "${inc[@]}" -o "$out" "$@" -lm ;;
    esac
}

# The platforms this machine builds for one FMI version.
platforms() {
    local fmi=$1 list
    if [ "$fmi" = fmi2 ]; then list=(linux64); else list=(x86_64-linux); fi
    if [ -n "$MINGW_CC" ]; then
        if [ "$fmi" = fmi2 ]; then list+=(win64); else list+=(x86_64-windows); fi
    fi
    if [ "$fmi" = fmi3 ] && [ -n "$AARCH64_CC" ]; then list+=(aarch64-linux); fi
    if [ -n "$ZIG" ]; then
        if [ "$fmi" = fmi2 ]; then list+=(darwin64); else list+=(x86_64-darwin aarch64-darwin); fi
    fi
    echo "${list[@]}"
}

library_name() {
    case $1 in
        win64|x86_64-windows) echo "$2.dll" ;;
        darwin64|x86_64-darwin|aarch64-darwin) echo "$2.dylib" ;;
        *) echo "$2.so" ;;
    esac
}

# build_model MODEL FMI: dist/FMI/MODEL.fmu (FMI: fmi2|fmi3)
build_model() {
    local model=$1 fmi=$2
    local stage=build/fmu/$fmi/$model md=build/md/$fmi
    rm -rf "$stage"
    mkdir -p "$stage/sources" "$stage/resources" "dist/$fmi"
    local srcs=() f p
    for f in $(model_sources "$model") "${fmi}_layer.c"; do srcs+=("$(find_source "$f")"); done
    for p in $(platforms "$fmi"); do
        build_binary "$fmi" "$p" "$stage/binaries/$p/$(library_name "$p" "$model")" "${srcs[@]}"
    done
    cp "$md/$model.xml" "$stage/modelDescription.xml"
    # sources/: flat, everything an importer needs to compile the binary itself
    cp "${srcs[@]}" "$stage/sources/"
    cp fmu_src/fmi/*.h fmu_src/core/*.h fmu_src/models/*.h "$GEN/${model}_vars.h" \
        "$GEN/wellb_survey.h" "$GEN/survey_limits.h" "$stage/sources/"
    if [ "$fmi" = fmi3 ]; then
        cp "$md/${model}_buildDescription.xml" "$stage/sources/buildDescription.xml"
    fi
    cp fmu_src/resources/* "$stage/resources/"
    rm -f "dist/$fmi/$model.fmu"
    (cd "$stage" && "$PY" -c '
import sys, zipfile, os
with zipfile.ZipFile(sys.argv[1], "w", zipfile.ZIP_DEFLATED) as z:
    for d, _, files in sorted(os.walk(".")):
        for f in sorted(files):
            p = os.path.join(d, f)
            z.write(p, os.path.relpath(p, "."))
' "$ROOT/dist/$fmi/$model.fmu")
    echo "== built dist/$fmi/$model.fmu ($(platforms "$fmi"))"
}

# The variable sources -> C tables (build/gen) and both model descriptions (build/md); Well B's
# stations -> the C survey table (build/gen/wellb_survey.h), the survey rules ->
# build/gen/survey_limits.h (from harness/survey_file.py).
generate() {
    local model
    "$PY" fmu_src/gen_survey.py fmu_src/resources/WellB.csv "$GEN"
    for model in "${MODELS[@]}"; do
        "$PY" fmu_src/gen_vars.py "modelDescription/$model.xml" "$GEN"
        "$PY" fmu_src/gen_md.py "modelDescription/$model.xml" build/md
    done
}

build_all() {
    GEN=build/gen
    HEADERS=$(fmi_headers)
    find_zig
    [ -n "$MINGW_CC" ] || echo "== build.sh: no mingw-w64: the FMUs carry no Windows binaries"
    [ -n "$AARCH64_CC" ] || echo "== build.sh: no aarch64-linux-gnu-gcc: no aarch64-linux binaries"
    [ -n "$ZIG" ] || echo "== build.sh: no zig (PyPI ziglang): no macOS binaries"
    generate
    local m
    for m in "${MODELS[@]}"; do
        build_model "$m" fmi2
        build_model "$m" fmi3
        # dist/MODEL.fmu: the FMI 2 FMU, where the harness and the docs find it
        cp "dist/fmi2/$m.fmu" "dist/$m.fmu"
    done
    # the plant and the observer wired as one SSP system, one per FMI version (FMI 3 names
    # some variables differently); dist/DrillStringWithObserver.ssp: the FMI 2 one
    local fmi
    for fmi in fmi2 fmi3; do
        "$PY" fmu_src/gen_ssp.py "dist/$fmi/DrillStringWithObserver.ssp" \
            "dist/$fmi/DrillString.fmu" "dist/$fmi/FrictionObserver.fmu"
        echo "== built dist/$fmi/DrillStringWithObserver.ssp"
    done
    cp dist/fmi2/DrillStringWithObserver.ssp dist/DrillStringWithObserver.ssp
}

setup_venv
build_all

case "${1:-}" in
    "") ;;
    test)
        shift
        "$PY" -m pytest "$@"
        ;;
    demo)
        # the main job at a reduced size (the CI regression run's 3 cases x 6 noisy runs, with
        # the hybrid and the baseline beside the paper's three methods, a few minutes on 2
        # cores); prints Tables II/III beside the paper's
        shift
        mkdir -p out
        "$PY" -m harness compare --runs 6 --out out/demo --method observer --method rdf \
            --method ml --method hybrid --method baseline "$@"
        ;;
    *)
        echo "usage: ./build.sh [test|demo] [args...]" >&2
        exit 2
        ;;
esac
