/* What the FMI 2 and FMI 3 test importers (fmi_import.h, fmu_driver3.c) share: loading a
 * library as a simulation tool does (dlopen, or LoadLibrary on Windows), value-reference lists,
 * the masters' CSV output and the drivers' run over either version's calls (driver_main).
 * Static functions: each master is one translation unit. */
#ifndef FMI_COMMON_H
#define FMI_COMMON_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
static Library lib_open(const char *path) { return LoadLibraryA(path); }
static void *lib_sym(Library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static void lib_close(Library lib) { FreeLibrary(lib); }
static const char *lib_error(void) { return "LoadLibrary failed"; }
#else
#include <dlfcn.h>
typedef void *Library;
static Library lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(Library lib, const char *name) { return dlsym(lib, name); }
static void lib_close(Library lib) { dlclose(lib); }
static const char *lib_error(void) { return dlerror(); }
#endif

#define MAX_VARS 256

/* The library at path, or NULL after printing why. */
static Library lib_load(const char *path)
{
    Library lib = lib_open(path);
    if (!lib) fprintf(stderr, "%s: %s\n", path, lib_error());
    return lib;
}

/* 1 if an FMI call returned OK (fmi2OK and fmi3OK are both 0); else 0, saying which call. */
static int status_ok(int status, const char *what)
{
    if (status == 0) return 1;
    printf("FAIL: %s returned %d\n", what, status);
    return 0;
}

static void *sym(Library lib, const char *name)
{
    void *p = lib_sym(lib, name);
    if (!p) {
        fprintf(stderr, "%s not exported\n", name);
        exit(2);
    }
    return p;
}

/* A comma-separated list of value references into vr (at most MAX_VARS); their number. */
static size_t parse_vrs(char *list, unsigned *vr)
{
    size_t n = 0;
    for (char *tok = strtok(list, ","); tok && n < MAX_VARS; tok = strtok(NULL, ","))
        vr[n++] = (unsigned)strtoul(tok, NULL, 10);
    return n;
}

/* The --csv output of the masters: time, then the values, as %.17g (exact round trip). */
static FILE *csv_open(const char *path, const char *prog)
{
    FILE *f = path ? fopen(path, "w") : NULL;
    if (path && !f) fprintf(stderr, "%s: cannot write %s\n", prog, path);
    return f;
}

static void csv_row(FILE *f, double t, const double *y, size_t n)
{
    if (!f) return;
    fprintf(f, "%.17g", t);
    for (size_t j = 0; j < n; j++) fprintf(f, ",%.17g", y[j]);
    fputc('\n', f);
}

/* 1 if the file (or none) was written completely. */
static int csv_close(FILE *f, const char *path)
{
    if (!f || fclose(f) == 0) return 1;
    printf("FAIL: writing %s\n", path);
    return 0;
}


/* The command line of the two drivers (fmu_driver.c, fmu_driver3.c):
 *   [--csv FILE] [--string VR=TEXT ...] LIB TOKEN RESOURCES STOP STEP OUT_VRS [VR=VALUE ...] */
typedef struct DriverArgs {
    const char *csv_path, *lib, *token, *resources;
    size_t n_strings, n_inputs, nv;
    unsigned string_vr[MAX_VARS], input_vr[MAX_VARS], vr[MAX_VARS];
    const char *string_value[MAX_VARS];
    double input_value[MAX_VARS];
    double stop, h;
    long n, half; /* steps, and the step at which the state is taken */
} DriverArgs;

/* 0, or 2 after printing the usage or what is wrong. (inline: rig_loop.c does not use it) */
static inline int driver_args(int argc, char **argv, const char *prog, DriverArgs *d)
{
    memset(d, 0, sizeof *d);
    int a = 1;
    for (; a + 1 < argc && strncmp(argv[a], "--", 2) == 0; a += 2) {
        if (strcmp(argv[a], "--csv") == 0) {
            d->csv_path = argv[a + 1];
        } else if (strcmp(argv[a], "--string") == 0 && d->n_strings < MAX_VARS) {
            const char *eq = strchr(argv[a + 1], '=');
            d->string_vr[d->n_strings] = (unsigned)strtoul(argv[a + 1], NULL, 10);
            d->string_value[d->n_strings++] = eq ? eq + 1 : "";
        } else {
            break;
        }
    }
    if (argc - a < 6) {
        fprintf(stderr, "usage: %s [--csv FILE] [--string VR=TEXT ...] LIB TOKEN RESOURCES STOP "
                        "STEP OUT_VRS [VR=VALUE ...]\n", prog);
        return 2;
    }
    d->lib = argv[a];
    d->token = argv[a + 1];
    d->resources = argv[a + 2];
    d->stop = atof(argv[a + 3]);
    d->h = atof(argv[a + 4]);
    d->nv = parse_vrs(argv[a + 5], d->vr);
    for (int i = a + 6; i < argc && d->n_inputs < MAX_VARS; i++) {
        const char *eq = strchr(argv[i], '=');
        d->input_vr[d->n_inputs] = (unsigned)strtoul(argv[i], NULL, 10);
        d->input_value[d->n_inputs++] = eq ? atof(eq + 1) : 0.0;
    }
    d->n = (long)(d->stop / d->h + 0.5);
    d->half = d->n / 2;
    if (d->nv == 0 || d->n < 2 || !(d->h > 0.0)) {
        fprintf(stderr, "%s: need outputs and at least two steps\n", prog);
        return 2;
    }
    return 0;
}

/* One FMI version's side of the drivers' common run (driver_main): each call returns 1 if the
 * FMU returned OK, else 0 after a FAIL line naming the function. inst is the driver's own
 * instance (its library's functions and the FMU instance); states are the FMU's handles. */
typedef struct DriverOps {
    const char *instantiate_name;                     /* for the FAIL line of a NULL instance */
    Library (*load)(void *inst, const char *path);    /* NULL: message printed */
    int (*instantiate)(void *inst, const DriverArgs *d, int *n_error); /* 0: none made */
    void (*free_instance)(void *inst);
    int (*enter_init)(void *inst); /* the experiment from 0, no tolerance or stop time */
    int (*set_string)(void *inst, unsigned vr, const char *value);
    int (*set_real)(void *inst, unsigned vr, double value);
    int (*exit_init)(void *inst);
    int (*step)(void *inst, double t, double h); /* doStep from t to t + h */
    int (*get_reals)(void *inst, const unsigned *vr, size_t nv, double *y);
    int (*get_state)(void *inst, void **state);
    int (*state_size)(void *inst, void *state, size_t *size);
    int (*serialize)(void *inst, void *state, unsigned char *blob, size_t size);
    int (*deserialize)(void *inst, const unsigned char *blob, size_t size, void **state);
    int (*set_state)(void *inst, void *state);
    int (*free_state)(void *inst, void **state);
    int (*reset)(void *inst);
    int (*terminate)(void *inst);
    /* optional (NULL: not checked): the project's non-standard drillstringDoSteps
     * (fmu_src/fmi/fmu_steps.h), n steps of h from t, the k inputs in_vr = u set before each
     * step, the nv outputs after each into out[k*nv ...]; 1 if it returned OK, 0 if not (FAIL
     * line), -1 if the library does not export it */
    int (*steps_many)(void *inst, double t, double h, long n, const unsigned *in_vr, size_t k,
                      const double *u, const unsigned *vr, size_t nv, double *out);
} DriverOps;

/* The project's non-standard many-steps call (fmu_src/fmi/fmu_steps.h). */
typedef int DoStepsFn(void *instance, double t0, double h, size_t n, const unsigned int in_vr[],
                      size_t k, const double u[], const unsigned int out_vr[], size_t m,
                      double y[], size_t *done, int *failed);

/* DriverOps.steps_many through fn (NULL: not exported, -1) on the library's instance c. */
static inline int driver_do_steps(DoStepsFn *fn, void *c, double t, double h, long n,
                                  const unsigned *in_vr, size_t k, const double *u,
                                  const unsigned *vr, size_t nv, double *out)
{
    size_t done = 0;
    int failed = -1;
    if (!fn) return -1;
    const int st = fn(c, t, h, (size_t)n, in_vr, k, u, vr, nv, out, &done, &failed);
    if (st == 0 && done == (size_t)n && failed == 0) return 1;
    printf("FAIL: drillstringDoSteps returned %d after %zu of %ld steps (call %d failed)\n", st,
           done, n, failed);
    return 0;
}

/* n steps of h from *t; outputs of each step (each must be finite) into out[k*nv ...] and as
 * CSV rows into csv (either may be NULL). */
static inline int driver_steps(const DriverOps *ops, void *inst, const DriverArgs *d, double *t,
                               long n, double *out, FILE *csv)
{
    double y[MAX_VARS];
    for (long k = 0; k < n; k++) {
        if (!ops->step(inst, *t, d->h)) return 0;
        *t += d->h;
        if (!ops->get_reals(inst, d->vr, d->nv, y)) return 0;
        for (size_t j = 0; j < d->nv; j++)
            if (!isfinite(y[j])) {
                printf("FAIL: output vr %u = %g at t = %g s\n", d->vr[j], y[j], *t);
                return 0;
            }
        if (out) memcpy(out + (size_t)k * d->nv, y, d->nv * sizeof(double));
        csv_row(csv, *t, y, d->nv);
    }
    return 1;
}

static inline int check_steps_many(const DriverOps *ops, void *inst, const DriverArgs *d,
                                   void *state, double t, long n, const double *expected)
{
    const size_t k = d->n_inputs, rows = (size_t)n;
    double *u = calloc(rows * (k ? k : 1), sizeof(double));
    double *out = calloc(rows * (d->nv ? d->nv : 1), sizeof(double));
    int good = u && out && ops->set_state(inst, state);
    for (size_t i = 0; good && i < rows; i++)
        for (size_t j = 0; j < k; j++) u[i * k + j] = d->input_value[j];
    int r = good ? ops->steps_many(inst, t, d->h, n, d->input_vr, k, u, d->vr, d->nv, out) : 0;
    if (r < 0) {
        printf("   drillstringDoSteps is not exported: not checked\n");
        free(u);
        free(out);
        return 1;
    }
    good = good && r == 1;
    if (good && memcmp(out, expected, rows * d->nv * sizeof(double)) != 0) {
        printf("FAIL: drillstringDoSteps gives other outputs than the doStep/getReal loop\n");
        good = 0;
    }
    if (good)
        printf("PASS: drillstringDoSteps, %ld steps with %zu inputs each, equals the loop bit "
               "for bit\n", n, k);
    free(u);
    free(out);
    return good;
}

/* On an instance: initialise (parameters and inputs set), run to STOP/2, take the state,
 * serialise it, run the second half, deserialise and restore the state and run the second half
 * again (bit for bit the same), reset, one more second, terminate. 1 if every call and check
 * held; *size: the serialised state's. */
static inline int driver_session(const DriverOps *ops, void *inst, const DriverArgs *d,
                                 FILE *csv, size_t *size)
{
    const long n = d->n, half = d->half;
    const size_t rest = (size_t)(n - half) * d->nv;
    int good = ops->enter_init(inst);
    for (size_t i = 0; i < d->n_strings && good; i++)
        good &= ops->set_string(inst, d->string_vr[i], d->string_value[i]);
    for (size_t i = 0; i < d->n_inputs && good; i++)
        good &= ops->set_real(inst, d->input_vr[i], d->input_value[i]);
    good &= ops->exit_init(inst);

    double *first = calloc(rest, sizeof(double));
    double *again = calloc(rest, sizeof(double));
    double t = 0.0, t_half = 0.0;
    void *state = NULL, *restored = NULL;
    unsigned char *blob = NULL;
    if (good && first && again) {
        good &= driver_steps(ops, inst, d, &t, half, NULL, csv);
        t_half = t;
        good = good && ops->get_state(inst, &state) && ops->state_size(inst, state, size);
        if (good && (blob = malloc(*size)) != NULL) {
            good = ops->serialize(inst, state, blob, *size) &&
                   driver_steps(ops, inst, d, &t, n - half, first, csv) &&
                   ops->deserialize(inst, blob, *size, &restored) &&
                   ops->set_state(inst, restored);
            t = t_half;
            good = good && driver_steps(ops, inst, d, &t, n - half, again, NULL);
            if (good && memcmp(first, again, rest * sizeof(double)) != 0) {
                printf("FAIL: the run restored from the state differs from the original\n");
                good = 0;
            }
            /* the second half once more, restored again, through the many-steps extension
             * (the run's inputs set again before every step): the same outputs bit for bit */
            if (good && ops->steps_many) good = check_steps_many(ops, inst, d, restored, t_half,
                                                                 n - half, first);
        } else {
            good = 0;
        }
        if (state) good &= ops->free_state(inst, &state);
        if (restored) good &= ops->free_state(inst, &restored);
        /* reset and one more second */
        good = good && ops->reset(inst) && ops->enter_init(inst) && ops->exit_init(inst);
        t = 0.0;
        good = good && driver_steps(ops, inst, d, &t, (long)(1.0 / d->h + 0.5), NULL, NULL) &&
               ops->terminate(inst);
    } else {
        good = 0;
    }
    free(blob);
    free(first);
    free(again);
    return good;
}

/* A driver's main(): the command line, the library, an instance, driver_session, the summary
 * line. 0 only if every call returned OK, every check held and no error was logged. */
static inline int driver_main(int argc, char **argv, const char *prog, const DriverOps *ops,
                              void *inst)
{
    DriverArgs d;
    if (driver_args(argc, argv, prog, &d) != 0) return 2;
    FILE *csv = csv_open(d.csv_path, prog);
    if (d.csv_path && !csv) return 2;
    Library lib = ops->load(inst, d.lib);
    if (!lib) return 2;
    int n_error = 0;
    if (!ops->instantiate(inst, &d, &n_error)) {
        printf("FAIL: %s\n", ops->instantiate_name);
        lib_close(lib);
        return 1;
    }
    size_t size = 0;
    int good = driver_session(ops, inst, &d, csv, &size);
    if (!csv_close(csv, d.csv_path)) good = 0;
    printf("%s: %s, %ld steps of %g s, %zu outputs, state of %zu bytes restored identically, "
           "%d errors logged\n",
           good && n_error == 0 ? "PASS" : "FAIL", d.lib, d.n, d.h, d.nv, size, n_error);
    ops->free_instance(inst);
    lib_close(lib);
    return good && n_error == 0 ? 0 : 1;
}

#endif
