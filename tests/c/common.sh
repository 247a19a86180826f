# Shared by tests/c/run.sh (ASan + UBSan) and tests/c/memcheck.sh (valgrind): the FMI headers,
# the model sources as each XML lists them, and how to build the C tests, a model's shared
# library and the dlopen driver with a given set of flags. Sourced from the repository root.

GEN=build/gen
if [ ! -f "$GEN/DrillString_vars.h" ]; then
    echo "tests/c: $GEN/DrillString_vars.h is missing; run ./build.sh first" >&2
    exit 2
fi
PY=.venv/bin/python
[ -x "$PY" ] || PY=python3
FMI_HEADERS=$("$PY" -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))' 2>/dev/null) || true
if [ -z "$FMI_HEADERS" ] || [ ! -f "$FMI_HEADERS/fmi2Functions.h" ]; then
    echo "tests/c: FMI headers not found (fmpy's c-code folder); run ./build.sh first" >&2
    exit 2
fi
INCLUDES=(-Ifmu_src/core -Ifmu_src/fmi -Ifmu_src/fmi2 -Ifmu_src/models -I"$GEN" -I"$FMI_HEADERS")
CORE_SRCS=(fmu_src/core/*.c)
# the resources folder an instance is given (as in the FMU, taken from the source tree)
RESOURCE_URI="file://$PWD/fmu_src/resources"

# model_srcs MODEL [fmi2|fmi3]: the sources of its FMI 2 (default) or FMI 3 build, as build.sh
# takes them (those its XML lists and the layer), so that other models in fmu_src/models (each
# defining fmu_model()) are not linked in
model_srcs() {
    local f d out=() fmi=${2:-fmi2}
    for f in $(sed -n 's/.*<File[^>]*name="\([^"]*\)".*/\1/p' "modelDescription/$1.xml") \
        "${fmi}_layer.c"; do
        for d in fmu_src/fmi fmu_src/"$fmi" fmu_src/core fmu_src/models; do
            if [ -f "$d/$f" ]; then out+=("$d/$f"); break; fi
        done
    done
    if [ ${#out[@]} -eq 0 ]; then
        echo "tests/c: no <File> entries found in modelDescription/$1.xml" >&2
        exit 2
    fi
    echo "${out[@]}"
}

# cbuild OUT_DIR NAME CFLAGS_ARRAY_NAME SOURCES... : one executable; 1 on failure
cbuild() {
    local out=$1 name=$2
    local -n flags=$3
    shift 3
    echo "== building $out/$name"
    if ! "$CC" "${flags[@]}" "${INCLUDES[@]}" -o "$out/$name" "$@" -lm -ldl; then
        echo "FAIL: $name does not build" >&2
        return 1
    fi
}

# c_tests RUN: build the C unit tests (test_core, test_observer, test_fmi) with the caller's
# CFLAGS into $OUT and run each as RUN NAME BINARY (test_observer with the caller's array
# OBSERVER_ARGS, if set); a build failure sets status=1
c_tests() {
    local run=$1
    if cbuild "$OUT" test_core CFLAGS tests/c/test_core.c "${CORE_SRCS[@]}"; then
        "$run" test_core "$OUT/test_core"
    else status=1; fi
    if cbuild "$OUT" test_observer CFLAGS tests/c/test_observer.c "${CORE_SRCS[@]}"; then
        "$run" test_observer "$OUT/test_observer" ${OBSERVER_ARGS[@]+"${OBSERVER_ARGS[@]}"}
    else status=1; fi
    # shellcheck disable=SC2046
    if cbuild "$OUT" test_fmi CFLAGS tests/c/test_fmi.c $(model_srcs DrillString); then
        "$run" test_fmi "$OUT/test_fmi"
    else status=1; fi
}

# build_fmu_lib OUT_DIR MODEL CFLAGS_ARRAY_NAME [fmi2|fmi3]: the model's shared library, as
# build.sh builds it but with the given flags
build_fmu_lib() {
    local out=$1 model=$2 fmi=${4:-fmi2}
    local -n lflags=$3
    mkdir -p "$out"
    echo "== building $out/$model.so ($fmi)"
    # shellcheck disable=SC2046
    if ! "$CC" "${lflags[@]}" -fPIC -shared -fvisibility=hidden "${INCLUDES[@]/fmu_src\/fmi2/fmu_src/$fmi}" \
        -o "$out/$model.so" $(model_srcs "$model" "$fmi") -lm; then
        echo "FAIL: $model.so does not build" >&2
        return 1
    fi
}

# driver_cmd DRIVER LIB MODEL [fmi2|fmi3]: the fmu_driver (fmu_driver3) command line of MODEL's
# reference run (the runs are defined in tests/c/fmu_args.py); FMI 3 gets the resources as a
# folder, FMI 2 as a URI
driver_cmd() {
    local driver=$1 lib=$2 model=$3 res=$RESOURCE_URI
    local a
    [ "${4:-fmi2}" = fmi3 ] && res=$PWD/fmu_src/resources/
    # shellcheck disable=SC2207
    a=($("$PY" tests/c/fmu_args.py "$model"))
    echo "$driver $lib ${a[0]} $res ${a[*]:1}"
}

DRIVER_MODELS=(DrillString FrictionObserver)
