/* What the FMI 2 driver (fmu_driver.c) and the FMI 3 driver (fmu_driver3.c) share: the
 * driver's instance, loading the library, and the calls whose signatures are the same in both
 * versions. The includer defines first:
 *   FMI_VERSION      2 or 3
 *   DRIVER_API       its table of the library's functions, loaded by api_load(path, &api)
 *   DRIVER_INSTANCE  its instance handle type
 * and ok(status, what), which reports a call that did not return OK. */
#ifndef DRIVER_CALLS_H
#define DRIVER_CALLS_H

/* The name a failed call is reported under (the versions spell the state calls differently). */
#if FMI_VERSION == 2
#define CALL_NAME(fmi2_name, fmi3_name) fmi2_name
#else
#define CALL_NAME(fmi2_name, fmi3_name) fmi3_name
#endif

/* The driver's instance: the library's functions and the FMU instance. */
typedef struct Inst {
    DRIVER_API api;
    DRIVER_INSTANCE c;
    DoStepsFn *do_steps; /* NULL if the library does not export it (an FMU built elsewhere) */
} Inst;

#define X ((Inst *)inst)

/* the calls whose signatures differ, defined by the includer */
static int instantiate(void *inst, const DriverArgs *d, int *n_error);
static int enter_init(void *inst);
static int set_string(void *inst, unsigned vr, const char *value);
static int set_real(void *inst, unsigned vr, double value);
static int step(void *inst, double t, double h);
static int get_reals(void *inst, const unsigned *vr, size_t nv, double *y);

static Library load(void *inst, const char *path)
{
    Library lib = api_load(path, &X->api);
    /* optional: lib_sym, not sym (which exits when a symbol is missing) */
    if (lib) *(void **)&X->do_steps = lib_sym(lib, "drillstringDoSteps");
    return lib;
}

static void free_instance(void *inst) { X->api.free_instance(X->c); }

static int exit_init(void *inst)
{
    return ok(X->api.exit_init(X->c), CALL_NAME("fmi2ExitInitializationMode",
                                                "fmi3ExitInitializationMode"));
}

static int get_state(void *inst, void **state)
{
    return ok(X->api.get_state(X->c, state), CALL_NAME("fmi2GetFMUstate", "fmi3GetFMUState"));
}

static int state_size(void *inst, void *state, size_t *size)
{
    return ok(X->api.state_size(X->c, state, size),
              CALL_NAME("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"));
}

/* void * converts to either version's byte pointer (fmi2Byte is char, fmi3Byte uint8_t) */
static int serialize(void *inst, void *state, unsigned char *blob, size_t size)
{
    return ok(X->api.serialize(X->c, state, (void *)blob, size),
              CALL_NAME("fmi2SerializeFMUstate", "fmi3SerializeFMUState"));
}

static int deserialize(void *inst, const unsigned char *blob, size_t size, void **state)
{
    return ok(X->api.deserialize(X->c, (const void *)blob, size, state),
              CALL_NAME("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"));
}

static int set_state(void *inst, void *state)
{
    return ok(X->api.set_state(X->c, state), CALL_NAME("fmi2SetFMUstate", "fmi3SetFMUState"));
}

static int free_state(void *inst, void **state)
{
    return ok(X->api.free_state(X->c, state), CALL_NAME("fmi2FreeFMUstate", "fmi3FreeFMUState"));
}

static int reset(void *inst) { return ok(X->api.reset(X->c), CALL_NAME("fmi2Reset", "fmi3Reset")); }

static int terminate(void *inst)
{
    return ok(X->api.terminate(X->c), CALL_NAME("fmi2Terminate", "fmi3Terminate"));
}

static int steps_many(void *inst, double t, double h, long n, const unsigned *in_vr, size_t k,
                      const double *u, const unsigned *vr, size_t nv, double *out)
{
    return driver_do_steps(X->do_steps, X->c, t, h, n, in_vr, k, u, vr, nv, out);
}

/* The driver's main: PROG's run of the library (see driver_main), INSTANTIATE_NAME the
 * function it must export. */
static int driver_run(int argc, char **argv, const char *instantiate_name, const char *prog)
{
    const DriverOps ops = {instantiate_name, load, instantiate, free_instance, enter_init,
                           set_string, set_real, exit_init, step, get_reals, get_state,
                           state_size, serialize, deserialize, set_state, free_state, reset,
                           terminate, steps_many};
    Inst inst;
    return driver_main(argc, argv, prog, &ops, &inst);
}

#endif
