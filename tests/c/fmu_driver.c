/* A minimal FMI 2.0 co-simulation importer for the memory checks (tests/c/run.sh under ASan +
 * UBSan, tests/c/memcheck.sh under valgrind) and for the Windows check (the same source
 * cross-compiled with mingw-w64 and run under Wine, tests/test_dropin_windows.py): it loads an
 * FMU binary as a simulation tool does (dlopen, or LoadLibrary on Windows) and knows nothing of
 * the model.
 *
 *   fmu_driver [--csv FILE] [--string VR=TEXT ...] LIB GUID RESOURCE_URI STOP STEP OUT_VRS
 *              [VR=VALUE ...]
 *
 * OUT_VRS is a comma-separated list of Real output value references; each VR=VALUE sets a
 * Real input (held for the whole run), each --string VR=TEXT a String parameter. The run:
 * instantiate, initialise, doStep(STEP) to STOP reading the outputs after every step (each must
 * be finite; --csv writes them, with the time, as %.17g); at STOP/2 the FMU state is taken,
 * serialised, deserialised and the second half is run again from it (it must give the same
 * outputs bit for bit); then fmi2Reset and one more second; terminate and free. Prints a
 * summary line; exits 0 only if every call returned fmi2OK and every check held. */
#define _POSIX_C_SOURCE 200809L

#include "fmi_import.h"

#define FMI_VERSION 2
#define DRIVER_API Api
#define DRIVER_INSTANCE fmi2Component
#include "driver_calls.h"

static int instantiate(void *inst, const DriverArgs *d, int *n_error)
{
    const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, n_error};
    X->c = X->api.instantiate("driver", fmi2CoSimulation, d->token, d->resources, &cb,
                              fmi2False, fmi2False);
    return X->c != NULL;
}

/* FMI 2 gives the experiment in its own call */
static int enter_init(void *inst)
{
    int good = ok(X->api.setup(X->c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    return good & ok(X->api.enter_init(X->c), "fmi2EnterInitializationMode");
}

static int set_string(void *inst, unsigned vr, const char *value)
{
    return ok(X->api.set_string(X->c, &vr, 1, &value), "fmi2SetString(parameter)");
}

static int set_real(void *inst, unsigned vr, double value)
{
    return ok(X->api.set_real(X->c, &vr, 1, &value), "fmi2SetReal(input)");
}

static int step(void *inst, double t, double h)
{
    return ok(X->api.do_step(X->c, t, h, fmi2True), "fmi2DoStep");
}

static int get_reals(void *inst, const unsigned *vr, size_t nv, double *y)
{
    return ok(X->api.get_real(X->c, vr, nv, y), "fmi2GetReal");
}

int main(int argc, char **argv) { return driver_run(argc, argv, "fmi2Instantiate", "fmu_driver"); }
