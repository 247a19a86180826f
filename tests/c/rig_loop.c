/* The plant and the observer in a rig simulator's loop, in C: a minimal co-simulation master
 * of its own (no Python, no fmpy) that runs DrillString and FrictionObserver side by side,
 * feeding the plant's measured motor torque and top-drive speed to the observer at every
 * communication point, as the harness's master does (harness/cosim.py: at t = k*h read the
 * plant, set the observer's inputs, read the observer, then step both from t). It is what an
 * integrator writes; tests/test_dropin_windows.py runs it natively and, cross-compiled, under
 * Wine, and compares it with the harness's co-simulation.
 *
 *   rig_loop [--csv FILE] PLANT_LIB PLANT_GUID OBS_LIB OBS_GUID RESOURCE_URI STOP STEP
 *            PLANT_OUT_VRS OBS_IN_VRS OBS_OUT_VRS
 *
 * PLANT_OUT_VRS and OBS_IN_VRS are comma-separated lists of Real value references of the same
 * length, connected in order; OBS_OUT_VRS are recorded (--csv: time, then those outputs, at
 * every point, %.17g). Both FMUs keep their default parameters. Exits 0 only if every call
 * returned fmi2OK, no error was logged and every value was finite. */
#define _POSIX_C_SOURCE 200809L

#include <math.h>

#include "fmi_import.h"

typedef struct Fmu {
    Api api;
    Library lib;
    fmi2Component c;
} Fmu;

static int fmu_start(Fmu *f, const char *path, const char *name, const char *guid,
                     const char *resources, const fmi2CallbackFunctions *cb)
{
    f->c = NULL;
    f->lib = api_load(path, &f->api);
    if (!f->lib) return 0;
    f->c = f->api.instantiate(name, fmi2CoSimulation, guid, resources, cb, fmi2False, fmi2False);
    if (!f->c) {
        printf("FAIL: fmi2Instantiate %s\n", name);
        return 0;
    }
    return ok(f->api.setup(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment") &&
           ok(f->api.enter_init(f->c), "fmi2EnterInitializationMode") &&
           ok(f->api.exit_init(f->c), "fmi2ExitInitializationMode");
}

static void fmu_end(Fmu *f)
{
    if (f->c) {
        f->api.terminate(f->c);
        f->api.free_instance(f->c);
    }
    if (f->lib) lib_close(f->lib);
}

static int finite_all(const double *y, size_t n, double t)
{
    for (size_t j = 0; j < n; j++)
        if (!isfinite(y[j])) {
            printf("FAIL: value %zu = %g at t = %g s\n", j, y[j], t);
            return 0;
        }
    return 1;
}

int main(int argc, char **argv)
{
    const char *csv_path = NULL;
    if (argc > 2 && strcmp(argv[1], "--csv") == 0) {
        csv_path = argv[2];
        argc -= 2;
        argv += 2;
    }
    if (argc != 11) {
        fprintf(stderr, "usage: rig_loop [--csv FILE] PLANT_LIB PLANT_GUID OBS_LIB OBS_GUID "
                        "RESOURCE_URI STOP STEP PLANT_OUT_VRS OBS_IN_VRS OBS_OUT_VRS\n");
        return 2;
    }
    const double stop = atof(argv[6]), h = atof(argv[7]);
    fmi2ValueReference plant_out[MAX_VARS], obs_in[MAX_VARS], obs_out[MAX_VARS];
    const size_t n_link = parse_vrs(argv[8], plant_out);
    const size_t n_obs_in = parse_vrs(argv[9], obs_in);
    const size_t n_rec = parse_vrs(argv[10], obs_out);
    const long n = (long)(stop / h + 0.5);
    if (n_link == 0 || n_link != n_obs_in || n_rec == 0 || n < 1 || !(h > 0.0)) {
        fprintf(stderr, "rig_loop: need matching connections, outputs and at least one step\n");
        return 2;
    }
    FILE *csv = csv_open(csv_path, "rig_loop");
    if (csv_path && !csv) return 2;

    int n_error = 0;
    const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, &n_error};
    Fmu plant, obs;
    memset(&plant, 0, sizeof plant);
    memset(&obs, 0, sizeof obs);
    int good = fmu_start(&plant, argv[1], "plant", argv[2], argv[5], &cb);
    good = good && fmu_start(&obs, argv[3], "observer", argv[4], argv[5], &cb);
    double u[MAX_VARS], y[MAX_VARS];
    for (long k = 0; k <= n && good; k++) {
        const double t = (double)k * h; /* the master's clock: k*h, never a running sum */
        good = ok(plant.api.get_real(plant.c, plant_out, n_link, u), "plant fmi2GetReal") &&
               finite_all(u, n_link, t) &&
               ok(obs.api.set_real(obs.c, obs_in, n_link, u), "observer fmi2SetReal") &&
               ok(obs.api.get_real(obs.c, obs_out, n_rec, y), "observer fmi2GetReal") &&
               finite_all(y, n_rec, t);
        if (good) csv_row(csv, t, y, n_rec);
        if (good && k < n)
            good = ok(plant.api.do_step(plant.c, t, h, fmi2True), "plant fmi2DoStep") &&
                   ok(obs.api.do_step(obs.c, t, h, fmi2True), "observer fmi2DoStep");
    }
    if (!csv_close(csv, csv_path)) good = 0;
    fmu_end(&obs);
    fmu_end(&plant);
    good = good && n_error == 0;
    printf("%s: plant and observer, %ld steps of %g s, %zu connections, %zu outputs recorded, "
           "%d errors logged\n",
           good ? "PASS" : "FAIL", n, h, n_link, n_rec, n_error);
    return good ? 0 : 1;
}
