/* A minimal FMI 3.0 co-simulation importer, the FMI 3 twin of fmu_driver.c: it loads an FMU
 * binary as a simulation tool does (dlopen, or LoadLibrary on Windows) and knows nothing of
 * the model. tests/test_dropin_platforms.py runs it natively on binaries/x86_64-linux and,
 * cross-compiled for aarch64, under qemu-user on binaries/aarch64-linux; tests/c/run.sh runs it
 * under the sanitizers.
 *
 *   fmu_driver3 [--csv FILE] [--string VR=TEXT ...] LIB TOKEN RESOURCE_DIR STOP STEP OUT_VRS
 *               [VR=VALUE ...]
 *
 * The same run as fmu_driver's (OUT_VRS: scalar Float64 outputs; VR=VALUE: Float64 inputs held
 * for the whole run): instantiate, initialise, fmi3DoStep(STEP) to STOP reading the outputs
 * after every step (each finite; --csv writes them, with the time, as %.17g); at STOP/2 the FMU
 * state is taken, serialised, deserialised and the second half run again from it (bit for bit
 * the same); then fmi3Reset and one more second; terminate and free. Exits 0 only if every call
 * returned fmi3OK and every check held. */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdbool.h>

#include "fmi_common.h"
#include "fmi3Functions.h"

typedef struct Api3 {
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3FreeInstanceTYPE *free_instance;
    fmi3EnterInitializationModeTYPE *enter_init;
    fmi3ExitInitializationModeTYPE *exit_init;
    fmi3TerminateTYPE *terminate;
    fmi3ResetTYPE *reset;
    fmi3GetFloat64TYPE *get_float64;
    fmi3SetFloat64TYPE *set_float64;
    fmi3SetStringTYPE *set_string;
    fmi3DoStepTYPE *do_step;
    fmi3GetFMUStateTYPE *get_state;
    fmi3SetFMUStateTYPE *set_state;
    fmi3FreeFMUStateTYPE *free_state;
    fmi3SerializedFMUStateSizeTYPE *state_size;
    fmi3SerializeFMUStateTYPE *serialize;
    fmi3DeserializeFMUStateTYPE *deserialize;
} Api3;

/* instanceEnvironment: an int counting the messages of status fmi3Error and above */
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message)
{
    int *n_error = env;
    printf("   [log %d %s] %s\n", (int)status, category, message);
    if (status >= fmi3Error) (*n_error)++;
}

static Library api_load(const char *path, Api3 *api)
{
    Library lib = lib_load(path);
    if (!lib) return NULL;
    *(void **)&api->instantiate = sym(lib, "fmi3InstantiateCoSimulation");
    *(void **)&api->free_instance = sym(lib, "fmi3FreeInstance");
    *(void **)&api->enter_init = sym(lib, "fmi3EnterInitializationMode");
    *(void **)&api->exit_init = sym(lib, "fmi3ExitInitializationMode");
    *(void **)&api->terminate = sym(lib, "fmi3Terminate");
    *(void **)&api->reset = sym(lib, "fmi3Reset");
    *(void **)&api->get_float64 = sym(lib, "fmi3GetFloat64");
    *(void **)&api->set_float64 = sym(lib, "fmi3SetFloat64");
    *(void **)&api->set_string = sym(lib, "fmi3SetString");
    *(void **)&api->do_step = sym(lib, "fmi3DoStep");
    *(void **)&api->get_state = sym(lib, "fmi3GetFMUState");
    *(void **)&api->set_state = sym(lib, "fmi3SetFMUState");
    *(void **)&api->free_state = sym(lib, "fmi3FreeFMUState");
    *(void **)&api->state_size = sym(lib, "fmi3SerializedFMUStateSize");
    *(void **)&api->serialize = sym(lib, "fmi3SerializeFMUState");
    *(void **)&api->deserialize = sym(lib, "fmi3DeserializeFMUState");
    return lib;
}

static int ok(fmi3Status st, const char *what) { return status_ok((int)st, what); }

#define FMI_VERSION 3
#define DRIVER_API Api3
#define DRIVER_INSTANCE fmi3Instance
#include "driver_calls.h"

static int instantiate(void *inst, const DriverArgs *d, int *n_error)
{
    X->c = X->api.instantiate("driver", d->token, d->resources, false, false, false, false, NULL,
                              0, n_error, logger, NULL);
    return X->c != NULL;
}

static int enter_init(void *inst)
{
    return ok(X->api.enter_init(X->c, false, 0.0, 0.0, false, 0.0),
              "fmi3EnterInitializationMode");
}

static int set_string(void *inst, unsigned vr, const char *value)
{
    return ok(X->api.set_string(X->c, &vr, 1, &value, 1), "fmi3SetString(parameter)");
}

static int set_real(void *inst, unsigned vr, double value)
{
    return ok(X->api.set_float64(X->c, &vr, 1, &value, 1), "fmi3SetFloat64(input)");
}

/* A whole step, with no event, early return or request to terminate. */
static int step(void *inst, double t, double h)
{
    fmi3Boolean event = false, terminate = false, early = false;
    fmi3Float64 last = 0.0;
    if (!ok(X->api.do_step(X->c, t, h, true, &event, &terminate, &early, &last), "fmi3DoStep"))
        return 0;
    t += h;
    if (event || terminate || early || fabs(last - t) > 1e-9 * fmax(1.0, t)) {
        printf("FAIL: fmi3DoStep to %g s: eventHandlingNeeded %d, terminateSimulation %d, "
               "earlyReturn %d, lastSuccessfulTime %.17g\n",
               t, (int)event, (int)terminate, (int)early, last);
        return 0;
    }
    return 1;
}

static int get_reals(void *inst, const unsigned *vr, size_t nv, double *y)
{
    return ok(X->api.get_float64(X->c, vr, nv, y, nv), "fmi3GetFloat64");
}

int main(int argc, char **argv)
{
    return driver_run(argc, argv, "fmi3InstantiateCoSimulation", "fmu_driver3");
}
