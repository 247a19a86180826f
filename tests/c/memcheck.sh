#!/usr/bin/env bash
# valgrind memcheck over the C tests (test_core, test_observer, test_fmi: the FMI-level test
# includes DrillString's full 120 s reference run) built without sanitizers, and over the
# dlopen driver (tests/c/fmu_driver.c) running the shipped binaries/linux64 of each dist/*.fmu
# (DrillString: the 120 s reference run; FrictionObserver: 20 s), with an FMU state round trip
# and a reset. Every run must end with zero memcheck errors and no leak (definite, indirect
# or possible). Prints one summary line per run and the total of findings.
#
#   tests/c/memcheck.sh       after ./build.sh; needs valgrind (.ci/install-tools.sh)
#
# Environment: CC (default cc), MEMCHECK_JOBS (runs at once; default one per core). Exits 0 only
# if every run passed with zero findings.
set -uo pipefail
cd "$(dirname "$0")/../.."

CC=${CC:-cc}
OUT=build/memcheck
# shellcheck source=tests/c/common.sh
source tests/c/common.sh
if ! command -v valgrind >/dev/null; then
    echo "tests/c/memcheck.sh: valgrind is not installed (run .ci/install-tools.sh)" >&2
    exit 2
fi

CFLAGS=(-std=c99 -O1 -g -Wall -Wextra -Werror)
VALGRIND=(valgrind --tool=memcheck --error-exitcode=97 --leak-check=full
          --show-leak-kinds=definite,indirect,possible --errors-for-leak-kinds=definite,indirect,possible
          --track-origins=no)

mkdir -p "$OUT"
rm -f "$OUT"/*.result
status=0
findings=0
# the runs are independent and valgrind is single-threaded: MEMCHECK_JOBS of them at a time
# (default: one per core; CI runs the test suite on one core, so the second is otherwise idle)
JOBS=${MEMCHECK_JOBS:-$(nproc 2>/dev/null || echo 1)}
RUNS=()

# memcheck NAME CMD...: starts NAME's run in the background (at most JOBS at once); its exit
# code and time go to $OUT/NAME.result, read by report_runs
memcheck() {
    local name=$1
    shift
    RUNS+=("$name")
    while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n; done
    echo "== valgrind $name"
    (
        t0=$SECONDS
        "${VALGRIND[@]}" --log-file="$OUT/$name.valgrind.log" "$@" > "$OUT/$name.out" 2>&1
        echo "$? $((SECONDS - t0))" > "$OUT/$name.result"
    ) &
}

# report_runs: waits for every run, then one summary line per run in the order they started
report_runs() {
    wait
    local name rc secs errors log
    for name in "${RUNS[@]}"; do
        log="$OUT/$name.valgrind.log"
        read -r rc secs < "$OUT/$name.result" || { rc=1; secs=0; }
        errors=$(sed -n 's/.*ERROR SUMMARY: \([0-9]*\) errors.*/\1/p' "$log" | tail -1)
        errors=${errors:-1}
        findings=$((findings + errors))
        echo "== memcheck $name: exit code $rc, $errors errors (leaks included), $secs s"
        if [ "$rc" -ne 0 ] || [ "$errors" -ne 0 ]; then
            status=1
            grep -E "FAIL" "$OUT/$name.out" | head -20
            sed -n '/^==[0-9]*== [A-Z]/,$p' "$log" | head -60
        fi
    done
}

# the start-up stage's copies on a coarser grid: the same code paths under valgrind in a fifth
# of the time (the full grid runs under ASan and UBSan, tests/c/run.sh)
OBSERVER_ARGS=(--quick)
c_tests memcheck
if cbuild "$OUT" fmu_driver CFLAGS tests/c/fmu_driver.c; then
    for m in "${DRIVER_MODELS[@]}"; do
        mkdir -p "$OUT/$m"
        if ! "$PY" -c 'import sys, zipfile; z = zipfile.ZipFile(sys.argv[1]); open(sys.argv[2], "wb").write(z.read(sys.argv[3]))' \
            "dist/$m.fmu" "$OUT/$m/$m.so" "binaries/linux64/$m.so"; then
            echo "FAIL: dist/$m.fmu has no binaries/linux64/$m.so (run ./build.sh)"
            status=1
            continue
        fi
        # shellcheck disable=SC2046
        memcheck "fmu_driver-$m" $(driver_cmd "$OUT/fmu_driver" "$OUT/$m/$m.so" "$m")
    done
else status=1; fi

report_runs
echo "== memcheck: $findings findings in all"
if [ $status -eq 0 ]; then echo "== memcheck: all passed"; else echo "== memcheck: FAILED"; fi
exit $status
