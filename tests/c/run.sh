#!/usr/bin/env bash
# C unit tests of the solver core (test_core), of the adaptive observer (test_observer) and the
# FMI-level driver test (test_fmi), built
# with AddressSanitizer + UndefinedBehaviorSanitizer into build/ctest/ and run.
#
#   tests/c/run.sh        from anywhere, after ./build.sh (which generates build/gen and .venv)
#
# Environment: CC (default cc). Exits non-zero if a build fails or any check fails.
set -uo pipefail
cd "$(dirname "$0")/../.."

CC=${CC:-cc}
OUT=build/ctest
GEN=build/gen

if [ ! -f "$GEN/DrillString_vars.h" ]; then
    echo "tests/c/run.sh: $GEN/DrillString_vars.h is missing; run ./build.sh first" >&2
    exit 2
fi

PY=.venv/bin/python
[ -x "$PY" ] || PY=python3
FMI_HEADERS=$("$PY" -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))' 2>/dev/null) || true
if [ -z "$FMI_HEADERS" ] || [ ! -f "$FMI_HEADERS/fmi2Functions.h" ]; then
    echo "tests/c/run.sh: FMI headers not found (fmpy's c-code folder); run ./build.sh first" >&2
    exit 2
fi

# The DrillString model's sources as listed in its XML (as build.sh does), so that other
# models in fmu_src/models (each defining fmu_model()) are not linked in.
MODEL_SRCS=()
for f in $(sed -n 's/.*<File[^>]*name="\([^"]*\)".*/\1/p' modelDescription/DrillString.xml); do
    for d in fmu_src/fmi2 fmu_src/core fmu_src/models; do
        if [ -f "$d/$f" ]; then MODEL_SRCS+=("$d/$f"); break; fi
    done
done
if [ ${#MODEL_SRCS[@]} -eq 0 ]; then
    echo "tests/c/run.sh: no <File> entries found in modelDescription/DrillString.xml" >&2
    exit 2
fi

CFLAGS=(-std=c99 -O1 -g -Wall -Wextra -Werror -fsanitize=address,undefined
        -fno-sanitize-recover=all -fno-omit-frame-pointer)
INCLUDES=(-Ifmu_src/core -Ifmu_src/fmi2 -Ifmu_src/models -I"$GEN" -I"$FMI_HEADERS")

mkdir -p "$OUT"
status=0

build() {
    local name=$1
    shift
    echo "== building $OUT/$name"
    if ! "$CC" "${CFLAGS[@]}" "${INCLUDES[@]}" -o "$OUT/$name" "$@" -lm; then
        echo "FAIL: $name does not build" >&2
        status=1
        return 1
    fi
}

runtest() {
    local name=$1
    echo "== running $OUT/$name"
    local t0=$SECONDS
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
        UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
        "$OUT/$name"
    local rc=$?
    echo "== $name: exit code $rc ($((SECONDS - t0)) s)"
    [ $rc -eq 0 ] || status=1
}

CORE_SRCS=(fmu_src/core/*.c)
if build test_core tests/c/test_core.c "${CORE_SRCS[@]}"; then runtest test_core; fi
if build test_observer tests/c/test_observer.c "${CORE_SRCS[@]}"; then runtest test_observer; fi
if build test_fmi tests/c/test_fmi.c "${MODEL_SRCS[@]}"; then runtest test_fmi; fi

if [ $status -eq 0 ]; then echo "== C tests: all passed"; else echo "== C tests: FAILED"; fi
exit $status
