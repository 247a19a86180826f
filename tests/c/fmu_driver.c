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

/* The driver's instance: the library's functions and the component. */

typedef struct Inst {
    Api api;
    fmi2Component c;
    DoStepsFn *do_steps; /* NULL if the library does not export it (an FMU built elsewhere) */
} Inst;

#define X ((Inst *)inst)

static Library load(void *inst, const char *path)
{
    Library lib = api_load(path, &X->api);
    /* optional: lib_sym, not sym (which exits when a symbol is missing) */
    if (lib) *(void **)&X->do_steps = lib_sym(lib, "drillstringDoSteps");
    return lib;
}

static int instantiate(void *inst, const DriverArgs *d, int *n_error)
{
    const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, n_error};
    X->c = X->api.instantiate("driver", fmi2CoSimulation, d->token, d->resources, &cb,
                              fmi2False, fmi2False);
    return X->c != NULL;
}

static void free_instance(void *inst) { X->api.free_instance(X->c); }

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

static int exit_init(void *inst)
{
    return ok(X->api.exit_init(X->c), "fmi2ExitInitializationMode");
}

static int step(void *inst, double t, double h)
{
    return ok(X->api.do_step(X->c, t, h, fmi2True), "fmi2DoStep");
}

static int get_reals(void *inst, const unsigned *vr, size_t nv, double *y)
{
    return ok(X->api.get_real(X->c, vr, nv, y), "fmi2GetReal");
}

static int get_state(void *inst, void **state)
{
    return ok(X->api.get_state(X->c, state), "fmi2GetFMUstate");
}

static int state_size(void *inst, void *state, size_t *size)
{
    return ok(X->api.state_size(X->c, state, size), "fmi2SerializedFMUstateSize");
}

static int serialize(void *inst, void *state, unsigned char *blob, size_t size)
{
    return ok(X->api.serialize(X->c, state, (fmi2Byte *)blob, size), "fmi2SerializeFMUstate");
}

static int deserialize(void *inst, const unsigned char *blob, size_t size, void **state)
{
    return ok(X->api.deserialize(X->c, (const fmi2Byte *)blob, size, state),
              "fmi2DeSerializeFMUstate");
}

static int set_state(void *inst, void *state)
{
    return ok(X->api.set_state(X->c, state), "fmi2SetFMUstate");
}

static int free_state(void *inst, void **state)
{
    return ok(X->api.free_state(X->c, state), "fmi2FreeFMUstate");
}

static int reset(void *inst) { return ok(X->api.reset(X->c), "fmi2Reset"); }

static int terminate(void *inst) { return ok(X->api.terminate(X->c), "fmi2Terminate"); }

static int steps_many(void *inst, double t, double h, long n, const unsigned *in_vr, size_t k,
                      const double *u, const unsigned *vr, size_t nv, double *out)
{
    return driver_do_steps(X->do_steps, X->c, t, h, n, in_vr, k, u, vr, nv, out);
}

int main(int argc, char **argv)
{
    static const DriverOps ops = {
        "fmi2Instantiate", load,      instantiate, free_instance, enter_init, set_string,
        set_real,          exit_init, step,        get_reals,     get_state,  state_size,
        serialize,         deserialize, set_state, free_state,    reset,      terminate,
        steps_many};
    Inst inst;
    return driver_main(argc, argv, "fmu_driver", &ops, &inst);
}
