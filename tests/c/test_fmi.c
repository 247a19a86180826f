/* FMI-level driver test of DrillString: links the FMI 2 layer (fmu_src/fmi2/fmi2_layer.c over fmu_src/fmi/fmu_instance.c),
 * the model files and the solver core, and calls the fmi2* functions directly with its own
 * callbacks (the logger prints every message it gets and counts the errors). Built and run
 * under ASan + UBSan by tests/c/run.sh, from the repository root (the resources folder is
 * taken as fmu_src/resources). Every check prints one PASS or FAIL line; the exit status is
 * the number of failures (capped), so 0 means all passed. */
#define _POSIX_C_SOURCE 200809L /* getcwd */

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "DrillString_vars.h"
#include "fmi2Functions.h"

#define H 0.01                 /* communication step [s] */
#define T_END 120.0            /* record [s] */
#define N_STEPS 12000          /* T_END / H */
#define PI 3.14159265358979323846

#include "check.h"
#include "format.h"

/* ------------------------------------------------------------------ callbacks */

typedef struct LogCtx {
    int n_error;          /* messages with status fmi2Error or fmi2Fatal */
    int n_warning;
    char errors[8192];    /* the error messages, " | " separated */
} LogCtx;

static int quiet_log; /* 1 while sweeping corrupted states: count, do not print */

static void logger(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    LogCtx *ctx = env;
    char buf[4096];
    FORMAT_VARARGS(buf, message);
    static const char *st[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
    if (!quiet_log)
        printf("   [log %s %s %s] %s\n", instanceName ? instanceName : "(null)",
               (unsigned)status <= 5 ? st[status] : "?", category ? category : "(null)", buf);
    if (!ctx) return;
    if (status == fmi2Error || status == fmi2Fatal) {
        ctx->n_error++;
        size_t used = strlen(ctx->errors);
        if (used + strlen(buf) + 4 < sizeof ctx->errors) {
            if (used) strcat(ctx->errors, " | ");
            strcat(ctx->errors, buf);
        }
    } else if (status == fmi2Warning) {
        ctx->n_warning++;
    }
}

static void ctx_clear(LogCtx *ctx) { memset(ctx, 0, sizeof *ctx); }

/* ------------------------------------------------------------------ helpers */

static const fmi2ValueReference OUT_VR[] = {
    DRILLSTRING_VR_omega_td,       DRILLSTRING_VR_tau_m,          DRILLSTRING_VR_tau_surface,
    DRILLSTRING_VR_omega_bit,      DRILLSTRING_VR_stuck_fraction, DRILLSTRING_VR_min_omega,
    DRILLSTRING_VR_energy,         DRILLSTRING_VR_probe_1_omega,  DRILLSTRING_VR_probe_2_omega,
    DRILLSTRING_VR_probe_3_omega,  DRILLSTRING_VR_probe_1_tau,    DRILLSTRING_VR_probe_2_tau,
    DRILLSTRING_VR_probe_3_tau};
static const char *const OUT_NAME[] = {"omega_td",       "tau_m",          "tau_surface",
                                       "omega_bit",      "stuck_fraction", "min_omega",
                                       "energy",         "probe[1].omega", "probe[2].omega",
                                       "probe[3].omega", "probe[1].tau",   "probe[2].tau",
                                       "probe[3].tau"};
#define N_OUT (sizeof OUT_VR / sizeof OUT_VR[0])
enum { O_OMEGA_TD = 0, O_TAU_M = 1, O_TAU_SURF = 2, O_OMEGA_BIT = 3 };

static char resource_uri[4200];

static fmi2Component instantiate(const char *name, LogCtx *ctx, const char *guid,
                                 const char *resources)
{
    fmi2CallbackFunctions cb;
    cb.logger = logger;
    cb.allocateMemory = calloc;
    cb.freeMemory = free;
    cb.stepFinished = NULL;
    cb.componentEnvironment = ctx;
    return fmi2Instantiate(name, fmi2CoSimulation, guid, resources, &cb, fmi2False, fmi2False);
}

static fmi2Status enter_init(fmi2Component c)
{
    fmi2Status st = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    if (st != fmi2OK) return st;
    return fmi2EnterInitializationMode(c);
}

static fmi2Status set_real(fmi2Component c, fmi2ValueReference vr, double x)
{
    return fmi2SetReal(c, &vr, 1, &x);
}

static double get_real(fmi2Component c, fmi2ValueReference vr)
{
    double x = NAN;
    if (fmi2GetReal(c, &vr, 1, &x) != fmi2OK) return NAN;
    return x;
}

/* A ready instance (step-complete state) with the defaults, or with mu_s set. */
static fmi2Component ready(const char *name, LogCtx *ctx, double mu_s)
{
    fmi2Component c = instantiate(name, ctx, DRILLSTRING_GUID, resource_uri);
    if (!c) return NULL;
    if (enter_init(c) != fmi2OK || (mu_s > 0.0 && set_real(c, DRILLSTRING_VR_mu_s, mu_s)) ||
        fmi2ExitInitializationMode(c) != fmi2OK) {
        fmi2FreeInstance(c);
        return NULL;
    }
    return c;
}

/* n communication steps of H from *t, the outputs after each into out[k*N_OUT + j] (out may be
 * NULL). Returns 0, or -1 after printing what went wrong (a failed step, a non-finite
 * output). */
static int run(fmi2Component c, double *t, long n, double *out)
{
    double y[N_OUT];
    for (long k = 0; k < n; k++) {
        fmi2Status st = fmi2DoStep(c, *t, H, fmi2True);
        if (st != fmi2OK) {
            printf("   fmi2DoStep at t = %.6f s returned %d\n", *t, (int)st);
            return -1;
        }
        *t += H;
        if (fmi2GetReal(c, OUT_VR, N_OUT, y) != fmi2OK) {
            printf("   fmi2GetReal failed at t = %.6f s\n", *t);
            return -1;
        }
        for (size_t j = 0; j < N_OUT; j++) {
            if (!isfinite(y[j])) {
                printf("   output %s = %g is not finite at t = %.6f s\n", OUT_NAME[j], y[j], *t);
                return -1;
            }
        }
        if (out) memcpy(out + k * N_OUT, y, sizeof y);
    }
    return 0;
}

static double *alloc_out(long n)
{
    double *p = calloc((size_t)n * N_OUT, sizeof(double));
    if (!p) {
        fprintf(stderr, "out of memory\n");
        exit(99);
    }
    return p;
}

/* Bitwise comparison; reports the first difference. */
static int same(const double *a, const double *b, long n, const char *what)
{
    for (long k = 0; k < n; k++)
        for (size_t j = 0; j < N_OUT; j++)
            if (memcmp(&a[k * N_OUT + j], &b[k * N_OUT + j], sizeof(double)) != 0) {
                printf("   %s: first difference at step %ld (t = %.2f s), %s: %.17g vs %.17g\n",
                       what, k + 1, (k + 1) * H, OUT_NAME[j], a[k * N_OUT + j],
                       b[k * N_OUT + j]);
                return 0;
            }
    return 1;
}

/* ------------------------------------------------------------------ tests */

static double *out_a, *out_b; /* 120 s with the defaults, and with mu_s = 0.45 */
#define MU_S_B 0.45

static void test_reference_run(void)
{
    printf("\n== reference run: defaults (Well B, case 1), 120 s of doStep(0.01)\n");
    LogCtx ctx;
    ctx_clear(&ctx);
    fmi2Component c = instantiate("ref", &ctx, DRILLSTRING_GUID, resource_uri);
    check(c != NULL, "fmi2Instantiate with GUID %s", DRILLSTRING_GUID);
    if (!c) return;
    check(enter_init(c) == fmi2OK, "fmi2SetupExperiment + fmi2EnterInitializationMode");
    check(fmi2ExitInitializationMode(c) == fmi2OK, "fmi2ExitInitializationMode");
    fmi2ValueReference vn = DRILLSTRING_VR_nNodes;
    fmi2Integer nn = 0;
    fmi2GetInteger(c, &vn, 1, &nn);
    const double dt = get_real(c, DRILLSTRING_VR_solverStep);
    printf("   nNodes = %d, solverStep = %.6g s, travelTime = %.6g s\n", (int)nn, dt,
           get_real(c, DRILLSTRING_VR_travelTime));
    check(nn > 500 && nn < 2000 && dt > 0.0 && fabs(H / dt - floor(H / dt + 0.5)) < 1e-9,
          "grid facts: nNodes = %d near nCells = 1000, solverStep divides 0.01 s", (int)nn);
    double t = 0.0;
    int rc = run(c, &t, N_STEPS, out_a);
    check(rc == 0, "120 s run: every doStep OK and every output finite");
    if (rc == 0) {
        double wmin = INFINITY, wmax = -INFINITY, tmin = INFINITY, tmax = -INFINITY;
        double tdmin = INFINITY, tdmax = -INFINITY;
        for (long k = 0; k < N_STEPS; k++) {
            if ((k + 1) * H <= 20.0) continue;
            const double *y = out_a + k * N_OUT;
            wmin = fmin(wmin, y[O_OMEGA_BIT]);
            wmax = fmax(wmax, y[O_OMEGA_BIT]);
            tmin = fmin(tmin, y[O_TAU_M]);
            tmax = fmax(tmax, y[O_TAU_M]);
            tdmin = fmin(tdmin, y[O_OMEGA_TD]);
            tdmax = fmax(tdmax, y[O_OMEGA_TD]);
        }
        const double rpm = 60.0 / (2.0 * PI);
        printf("   t > 20 s: omega_bit %.4g..%.4g rpm, tau_m %.4g..%.4g kN*m, omega_td "
               "%.4g..%.4g rpm\n",
               wmin * rpm, wmax * rpm, tmin / 1e3, tmax / 1e3, tdmin * rpm, tdmax * rpm);
        long n_stuck = 0, n_back = 0, n_late = 0;
        for (long k = 0; k < N_STEPS; k++) {
            if ((k + 1) * H <= 20.0) continue;
            const double w = out_a[k * N_OUT + O_OMEGA_BIT];
            n_late++;
            n_stuck += fabs(w) < 0.1;
            n_back += w < 0.0;
        }
        printf("   t > 20 s: |omega_bit| < 0.1 rad/s in %ld of %ld outputs, omega_bit < 0 in %ld\n",
               n_stuck, n_late, n_back);
        check(wmin < 0.1, "stick-slip: omega_bit reaches %.4g rad/s < 0.1 rad/s after 20 s", wmin);
        check(n_stuck > 0, "stick-slip: the bit sticks, |omega_bit| < 0.1 rad/s in %ld outputs "
                           "after 20 s", n_stuck);
        check(wmax * rpm > 150.0, "stick-slip: omega_bit reaches %.4g rpm > 150 rpm after 20 s",
              wmax * rpm);
    }
    check(ctx.n_error == 0, "no error messages logged (%d)", ctx.n_error);

    /* reset and rerun */
    check(fmi2Reset(c) == fmi2OK, "fmi2Reset");
    double *again = alloc_out(N_STEPS);
    t = 0.0;
    rc = enter_init(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK ? 0 : -1;
    if (rc == 0) rc = run(c, &t, N_STEPS, again);
    check(rc == 0 && same(out_a, again, N_STEPS, "reset rerun"),
          "after fmi2Reset the rerun gives bitwise identical outputs (120 s)");

    /* a reset restores the start values, not the values set before it */
    check(fmi2Reset(c) == fmi2OK, "fmi2Reset after a run with mu_s = %.2f", MU_S_B);
    t = 0.0;
    rc = enter_init(c) == fmi2OK && set_real(c, DRILLSTRING_VR_mu_s, MU_S_B) == fmi2OK &&
                 fmi2ExitInitializationMode(c) == fmi2OK
             ? 0
             : -1;
    if (rc == 0) rc = run(c, &t, N_STEPS, out_b);
    check(rc == 0, "120 s run with mu_s = %.2f alone", MU_S_B);
    check(rc == 0 && !same(out_a, out_b, N_STEPS, "(expected to differ) mu_s 0.34 vs 0.45"),
          "mu_s = %.2f gives a different record (the comparison below is not vacuous)", MU_S_B);
    fmi2Reset(c);
    t = 0.0;
    rc = enter_init(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK ? 0 : -1;
    if (rc == 0) rc = run(c, &t, 2000, again);
    check(rc == 0 && same(out_a, again, 2000, "reset to start values"),
          "fmi2Reset restores the start values: mu_s = %g again, first 20 s identical",
          get_real(c, DRILLSTRING_VR_mu_s));
    free(again);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
}

static void test_interleaved(void)
{
    printf("\n== two instances (mu_s 0.34 and %.2f) interleaved in one process\n", MU_S_B);
    LogCtx ca, cb;
    ctx_clear(&ca);
    ctx_clear(&cb);
    fmi2Component a = ready("A", &ca, 0.0), b = ready("B", &cb, MU_S_B);
    check(a && b, "both instances ready");
    if (!a || !b) {
        if (a) fmi2FreeInstance(a);
        if (b) fmi2FreeInstance(b);
        return;
    }
    double *ya = alloc_out(N_STEPS), *yb = alloc_out(N_STEPS);
    double ta = 0.0, tb = 0.0;
    int rc = 0;
    for (long k = 0; k < N_STEPS && rc == 0; k++) {
        rc = run(a, &ta, 1, ya + k * N_OUT);
        if (rc == 0) rc = run(b, &tb, 1, yb + k * N_OUT);
    }
    check(rc == 0, "interleaved 120 s runs complete");
    check(rc == 0 && same(out_a, ya, N_STEPS, "interleaved A"),
          "instance A (mu_s 0.34) interleaved = A alone, bitwise");
    check(rc == 0 && same(out_b, yb, N_STEPS, "interleaved B"),
          "instance B (mu_s %.2f) interleaved = B alone, bitwise", MU_S_B);
    free(ya);
    free(yb);
    fmi2FreeInstance(a);
    fmi2FreeInstance(b);
}

static void test_resource_survey(void)
{
    printf("\n== surveyFile = 'WellB.csv' found in the resources folder\n");
    LogCtx ctx;
    ctx_clear(&ctx);
    fmi2Component c = instantiate("res", &ctx, DRILLSTRING_GUID, resource_uri);
    if (!c) {
        check(0, "fmi2Instantiate");
        return;
    }
    fmi2ValueReference vs = DRILLSTRING_VR_surveyFile;
    fmi2String file = "WellB.csv";
    fmi2Status st = enter_init(c);
    if (st == fmi2OK) st = fmi2SetString(c, &vs, 1, &file);
    if (st == fmi2OK) st = fmi2ExitInitializationMode(c);
    check(st == fmi2OK, "fmi2ExitInitializationMode with surveyFile = 'WellB.csv' (the file "
                        "shipped in resources/) returns %d", (int)st);
    if (st == fmi2OK) {
        double *y = alloc_out(2000), t = 0.0;
        int rc = run(c, &t, 2000, y);
        check(rc == 0 && same(out_a, y, 2000, "resources WellB.csv"),
              "resources/WellB.csv gives the built-in survey's record, bitwise (20 s)");
        free(y);
    }
    fmi2FreeInstance(c);
}

typedef struct BadCase {
    const char *what;
    const char *name;   /* expected in the logged message */
    fmi2ValueReference vr;
    double value;
    const char *string; /* for surveyFile */
    int at_set;         /* 1: fmi2SetReal itself must fail */
} BadCase;

static void test_bad_parameters(void)
{
    printf("\n== bad parameters: fmi2Error with a logged message, no crash\n");
    const BadCase cases[] = {
        {"mu_k = 0.5 > mu_s = 0.34", "mu_k", DRILLSTRING_VR_mu_k, 0.5, NULL, 0},
        {"pipe.id = 0.2 >= pipe.od", "pipe.id", DRILLSTRING_VR_pipe_id, 0.2, NULL, 0},
        {"mu_s = NaN via fmi2SetReal", "mu_s", DRILLSTRING_VR_mu_s, NAN, NULL, 1},
        {"pipe.od = +inf via fmi2SetReal", "pipe.od", DRILLSTRING_VR_pipe_od, INFINITY, NULL, 1},
        {"mu_s = -1 below its minimum", "mu_s", DRILLSTRING_VR_mu_s, -1.0, NULL, 1},
        {"bitDepth = 100 m < bha.length", "bitDepth", DRILLSTRING_VR_bitDepth, 100.0, NULL, 0},
        {"nonexistent surveyFile", "surveyFile", DRILLSTRING_VR_surveyFile, 0.0,
         "no_such_survey_file.csv", 0},
        {"J_TD = 1 below the explicit-coupling limit", "J_TD", DRILLSTRING_VR_J_TD, 1.0, NULL, 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const BadCase *bc = &cases[i];
        LogCtx ctx;
        ctx_clear(&ctx);
        fmi2Component c = instantiate("bad", &ctx, DRILLSTRING_GUID, resource_uri);
        if (!c || enter_init(c) != fmi2OK) {
            check(0, "%s: could not instantiate", bc->what);
            if (c) fmi2FreeInstance(c);
            continue;
        }
        fmi2Status st_set, st;
        if (bc->string) st_set = fmi2SetString(c, &bc->vr, 1, &bc->string);
        else st_set = set_real(c, bc->vr, bc->value);
        if (bc->at_set) {
            double kept = get_real(c, bc->vr);
            check(st_set == fmi2Error && ctx.n_error > 0 && strstr(ctx.errors, bc->name),
                  "%s: fmi2SetReal returns %d, logged: %s", bc->what, (int)st_set,
                  ctx.n_error ? ctx.errors : "(nothing)");
            check(isfinite(kept) && kept >= 0.0,
                  "%s: the rejected value is not stored (%s is still %g)", bc->what, bc->name,
                  kept);
            st = fmi2ExitInitializationMode(c);
            check(st == fmi2OK, "%s: the instance still initialises with the old value",
                  bc->what);
        } else {
            st = fmi2ExitInitializationMode(c);
            check(st_set == fmi2OK && st == fmi2Error && ctx.n_error > 0 &&
                      strstr(ctx.errors, bc->name),
                  "%s: set %d, fmi2ExitInitializationMode %d, logged: %s", bc->what,
                  (int)st_set, (int)st, ctx.n_error ? ctx.errors : "(nothing)");
            /* the failed instance refuses to step, without crashing */
            fmi2Status sd = fmi2DoStep(c, 0.0, H, fmi2True);
            check(sd == fmi2Error, "%s: fmi2DoStep after the failed initialisation returns %d",
                  bc->what, (int)sd);
        }
        fmi2FreeInstance(c);
    }
    /* out-of-range integer */
    LogCtx ctx;
    ctx_clear(&ctx);
    fmi2Component c = instantiate("bad", &ctx, DRILLSTRING_GUID, resource_uri);
    if (c && enter_init(c) == fmi2OK) {
        fmi2ValueReference vr = DRILLSTRING_VR_nCells;
        fmi2Integer n = 5;
        fmi2Status st = fmi2SetInteger(c, &vr, 1, &n);
        check(st == fmi2Error && strstr(ctx.errors, "nCells"),
              "nCells = 5 below its minimum: fmi2SetInteger returns %d, logged: %s", (int)st,
              ctx.errors);
    }
    if (c) fmi2FreeInstance(c);
}

static void test_step_errors(void)
{
    printf("\n== doStep with a wrong time or step size; wrong GUID\n");
    LogCtx ctx;
    ctx_clear(&ctx);
    fmi2Component c = ready("steps", &ctx, 0.0);
    if (!c) {
        check(0, "instance ready");
        return;
    }
    double t = 0.0;
    run(c, &t, 10, NULL);
    int e0 = ctx.n_error;
    fmi2Status st = fmi2DoStep(c, t + 0.005, H, fmi2True);
    check(st == fmi2Error && ctx.n_error > e0,
          "doStep at t = %.3f s while the FMU is at %.3f s returns %d (logged)", t + 0.005, t,
          (int)st);
    e0 = ctx.n_error;
    st = fmi2DoStep(c, t, -H, fmi2True);
    check(st == fmi2Error && ctx.n_error > e0, "doStep with step -0.01 s returns %d (logged)",
          (int)st);
    e0 = ctx.n_error;
    st = fmi2DoStep(c, t, 0.0, fmi2True);
    check(st == fmi2Error && ctx.n_error > e0, "doStep with step 0 returns %d (logged)", (int)st);
    e0 = ctx.n_error;
    st = fmi2DoStep(c, t, NAN, fmi2True);
    check(st == fmi2Error && ctx.n_error > e0, "doStep with step NaN returns %d (logged)",
          (int)st);
    e0 = ctx.n_error;
    st = fmi2DoStep(c, t - 1.0, H, fmi2True);
    check(st == fmi2Error && ctx.n_error > e0, "doStep back in time returns %d (logged)",
          (int)st);
    /* a step within the declared limit (1e6 s) but of about 1.2e9 solver steps: refused at
     * once, naming the step and the limit, and the instance steps on from where it was */
    e0 = ctx.n_error;
    ctx.errors[0] = '\0';
    st = fmi2DoStep(c, t, 1.0e6, fmi2True);
    check(st == fmi2Error && ctx.n_error > e0 && strstr(ctx.errors, "1e+06 s needs") &&
              strstr(ctx.errors, "one call takes at most 1000000"),
          "doStep of 1e6 s returns %d at once (logged: %s)", (int)st, ctx.errors);
    st = fmi2DoStep(c, t, H, fmi2True);
    check(st == fmi2OK, "after it, a step from the same time returns %d", (int)st);
    fmi2FreeInstance(c);

    ctx_clear(&ctx);
    c = instantiate("guid", &ctx, "{00000000-0000-0000-0000-000000000000}", resource_uri);
    check(c == NULL && ctx.n_error > 0, "wrong GUID: fmi2Instantiate returns NULL (logged: %s)",
          ctx.errors);
    if (c) fmi2FreeInstance(c);
    ctx_clear(&ctx);
    c = instantiate("guid", &ctx, NULL, resource_uri);
    check(c == NULL, "NULL GUID: fmi2Instantiate returns NULL");
    if (c) fmi2FreeInstance(c);
}

/* Mirror of StateHeader in fmu_src/fmi/fmu_instance.c (private there), to name the field a
 * corrupted byte belongs to. Only used for reporting and to pick the fields to corrupt. */
typedef struct MirrorHeader {
    uint32_t magic, version;
    uint64_t total_size;
    char guid[64];
    int32_t layer_state, pad;
    double t_start, time, dt;
    int64_t n_done, snap_prev_n, snap_cur_n;
    uint64_t model_size;
} MirrorHeader;

/* Which single-byte corruptions of the header must be rejected. The structural fields are
 * checked by the layer; dt and n_done are redundant with the rest (dt must equal the solver
 * step of the model rebuilt from the state's parameters, and time = t_start + n_done*dt within
 * one solver step) and a corrupted value makes doStep run the model at the wrong rate, freeze
 * it, or take ~1e17 solver steps in one call (n_done corrupted to a large negative number).
 * The GUID counts up to its terminating NUL; the bytes after it are unused. The others cannot
 * all be caught without a checksum (a flipped low byte of time or t_start moves them by less
 * than a step) and are reported only. */
#define GUID_USED (sizeof DRILLSTRING_GUID) /* with the NUL */
static const struct { const char *name; size_t off, len; int must_reject; } FIELDS[] = {
    {"magic", offsetof(MirrorHeader, magic), 4, 1},
    {"version", offsetof(MirrorHeader, version), 4, 1},
    {"total_size", offsetof(MirrorHeader, total_size), 8, 1},
    {"guid (through its NUL)", offsetof(MirrorHeader, guid), GUID_USED, 1},
    {"guid (unused bytes after the NUL)", offsetof(MirrorHeader, guid) + GUID_USED,
     64 - GUID_USED, 0},
    {"layer_state", offsetof(MirrorHeader, layer_state), 4, 1},
    {"pad", offsetof(MirrorHeader, pad), 4, 0},
    {"t_start", offsetof(MirrorHeader, t_start), 8, 0},
    {"time", offsetof(MirrorHeader, time), 8, 0},
    {"dt", offsetof(MirrorHeader, dt), 8, 1},
    {"n_done", offsetof(MirrorHeader, n_done), 8, 1},
    {"snap_prev_n", offsetof(MirrorHeader, snap_prev_n), 8, 0},
    {"snap_cur_n", offsetof(MirrorHeader, snap_cur_n), 8, 0},
    {"model_size", offsetof(MirrorHeader, model_size), 8, 1},
};

/* Deserialize and set a blob on c. Returns fmi2OK only if both accept it. */
static fmi2Status try_blob(fmi2Component c, const char *blob, size_t n)
{
    fmi2FMUstate s = NULL;
    fmi2Status st = fmi2DeSerializeFMUstate(c, blob, n, &s);
    if (st == fmi2OK) st = fmi2SetFMUstate(c, s);
    if (s) fmi2FreeFMUstate(c, &s);
    return st;
}

static void test_fmu_state(void)
{
    printf("\n== FMU state: get/set/serialize/deserialize at t = 30 s, run to 40 s\n");
    LogCtx ctx;
    ctx_clear(&ctx);
    fmi2Component c = ready("state", &ctx, 0.0);
    if (!c) {
        check(0, "instance ready");
        return;
    }
    const long n30 = 3000, n10 = 1000;
    double t = 0.0;
    int rc = run(c, &t, n30, NULL);
    fmi2FMUstate s30 = NULL;
    fmi2Status st = fmi2GetFMUstate(c, &s30);
    check(rc == 0 && st == fmi2OK && s30, "fmi2GetFMUstate at t = %.2f s", t);
    if (st != fmi2OK || rc != 0) {
        fmi2FreeInstance(c);
        return;
    }
    double *y1 = alloc_out(n10), *y2 = alloc_out(n10), *y3 = alloc_out(n10);
    double t1 = t;
    rc = run(c, &t1, n10, y1);
    check(rc == 0 && same(out_a + n30 * N_OUT, y1, n10, "30-40 s after GetFMUstate"),
          "taking a state does not disturb the run: 30-40 s = the reference run, bitwise");

    /* restore, run again */
    st = fmi2SetFMUstate(c, s30);
    double t2 = 30.0;
    double tnow = NAN;
    fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &tnow);
    check(st == fmi2OK && fabs(tnow - t) < 1e-12,
          "fmi2SetFMUstate back to t = 30 s (the FMU reports %.6f s)", tnow);
    t2 = tnow;
    rc = st == fmi2OK ? run(c, &t2, n10, y2) : -1;
    check(rc == 0 && same(y1, y2, n10, "restored"),
          "restored state continues identically to 40 s (bitwise)");

    /* serialize, deserialize, set */
    size_t sz = 0;
    st = fmi2SerializedFMUstateSize(c, s30, &sz);
    char *blob = calloc(sz ? sz : 1, 1);
    if (st == fmi2OK && blob) st = fmi2SerializeFMUstate(c, s30, blob, sz);
    check(st == fmi2OK && sz > sizeof(MirrorHeader), "fmi2SerializeFMUstate: %zu bytes", sz);
    if (st == fmi2OK && sz > sizeof(MirrorHeader)) {
        MirrorHeader mh;
        memcpy(&mh, blob, sizeof mh);
        const double dt = get_real(c, DRILLSTRING_VR_solverStep);
        check(mh.magic == 0x53554D46u && mh.total_size == sz &&
                  strncmp(mh.guid, DRILLSTRING_GUID, sizeof mh.guid) == 0 && mh.dt == dt &&
                  mh.time == t,
              "the blob's header has the layout this test assumes (magic, total_size = %llu, "
              "GUID, dt = %.6g s, time = %.3f s, n_done = %lld)",
              (unsigned long long)mh.total_size, mh.dt, mh.time, (long long)mh.n_done);
    }
    fmi2FMUstate s_des = NULL;
    if (st == fmi2OK) st = fmi2DeSerializeFMUstate(c, blob, sz, &s_des);
    if (st == fmi2OK) st = fmi2SetFMUstate(c, s_des);
    double t3 = t;
    rc = st == fmi2OK ? run(c, &t3, n10, y3) : -1;
    check(rc == 0 && same(y1, y3, n10, "deserialized"),
          "serialize -> deserialize -> set continues identically to 40 s (bitwise)");

    /* the blob restores into another instance, one with other parameters, and into one not
     * yet initialised: the state carries the parameters */
    {
        LogCtx c2;
        ctx_clear(&c2);
        fmi2Component o = ready("other", &c2, MU_S_B);
        fmi2Component fresh = instantiate("fresh", &c2, DRILLSTRING_GUID, resource_uri);
        fmi2FMUstate so = NULL, sf = NULL;
        st = o ? fmi2DeSerializeFMUstate(o, blob, sz, &so) : fmi2Error;
        if (st == fmi2OK) st = fmi2SetFMUstate(o, so);
        double to = t;
        rc = st == fmi2OK ? run(o, &to, n10, y3) : -1;
        check(rc == 0 && same(y1, y3, n10, "other instance"),
              "the blob set on another instance (mu_s = %.2f) continues like the original",
              MU_S_B);
        st = fresh ? fmi2DeSerializeFMUstate(fresh, blob, sz, &sf) : fmi2Error;
        if (st == fmi2OK) st = fmi2SetFMUstate(fresh, sf);
        double tf = t;
        rc = st == fmi2OK ? run(fresh, &tf, n10, y3) : -1;
        check(rc == 0 && same(y1, y3, n10, "fresh instance"),
              "the blob set on a just-instantiated instance continues like the original");
        if (o) {
            fmi2FreeFMUstate(o, &so);
            fmi2FreeInstance(o);
        }
        if (fresh) {
            fmi2FreeFMUstate(fresh, &sf);
            fmi2FreeInstance(fresh);
        }
    }

    /* fmi2GetFMUstate into an existing state (reused buffer), at t = 40 s */
    st = fmi2GetFMUstate(c, &s30);
    double t4 = t3;
    fmi2Status st2 = fmi2SetFMUstate(c, s30);
    double *y4 = alloc_out(100);
    rc = st == fmi2OK && st2 == fmi2OK ? run(c, &t4, 100, y4) : -1;
    check(rc == 0 && same(out_a + (n30 + n10) * N_OUT, y4, 100, "state re-taken at 40 s"),
          "fmi2GetFMUstate over an existing state at 40 s, set, run to 41 s = reference");
    free(y4);

    /* corrupted blobs */
    printf("   corrupted blobs (errors are counted, not printed):\n");
    char *bad = malloc(sz + 16);
    int e0 = ctx.n_error;
    quiet_log = 1;
    memcpy(bad, blob, sz);
    bad[0] ^= 0x01;
    fmi2Status r_magic = try_blob(c, bad, sz);
    memcpy(bad, blob, sz);
    fmi2Status r_trunc = try_blob(c, bad, sz - 1);
    fmi2Status r_short = try_blob(c, bad, 16);
    memset(bad + sz, 0, 16);
    fmi2Status r_long = try_blob(c, bad, sz + 8);
    quiet_log = 0;
    check(r_magic == fmi2Error, "a flipped magic byte is rejected (%d)", (int)r_magic);
    check(r_trunc == fmi2Error, "the blob truncated by one byte is rejected (%d)", (int)r_trunc);
    check(r_short == fmi2Error, "a 16-byte blob is rejected (%d)", (int)r_short);
    check(r_long == fmi2Error, "the blob with 8 bytes appended is rejected (%d)", (int)r_long);
    check(ctx.n_error >= e0 + 4, "each rejection logged an error (%d)", ctx.n_error - e0);

    /* every byte of every header field, all bits flipped */
    for (size_t f = 0; f < sizeof FIELDS / sizeof FIELDS[0]; f++) {
        int accepted = 0;
        for (size_t b = 0; b < FIELDS[f].len; b++) {
            memcpy(bad, blob, sz);
            bad[FIELDS[f].off + b] ^= (char)0xFF;
            quiet_log = 1;
            fmi2Status r = try_blob(c, bad, sz);
            quiet_log = 0;
            if (r == fmi2OK) accepted++;
        }
        if (FIELDS[f].must_reject)
            check(accepted == 0, "header field %s: %d of %zu single-byte corruptions accepted",
                  FIELDS[f].name, accepted, FIELDS[f].len);
        else
            printf("   (header field %s: %d of %zu single-byte corruptions accepted; reported, "
                   "not checked)\n",
                   FIELDS[f].name, accepted, FIELDS[f].len);
    }
    /* after all that, the good blob still works */
    st = try_blob(c, blob, sz);
    double t5 = t;
    rc = st == fmi2OK ? run(c, &t5, n10, y3) : -1;
    check(rc == 0 && same(y1, y3, n10, "good blob after the corrupted ones"),
          "the intact blob still restores and continues identically");

    free(bad);
    free(blob);
    free(y1);
    free(y2);
    free(y3);
    fmi2FreeFMUstate(c, &s_des);
    fmi2FreeFMUstate(c, &s30);
    fmi2FreeInstance(c);
}

/* The importer's calloc fails at its k-th call, for every k an instance's life reaches
 * (instantiate, initialise with the default survey and a survey file, a step, FMU state get
 * and serialise): each failure ends in a NULL instance or fmi2Error/fmi2Fatal with "out of
 * memory" logged, nothing crashes, and ASan's leak check sees everything freed. */
static long calloc_budget = -1; /* calls left before calloc fails; -1: never fails */
static long calloc_calls;

static void *failing_calloc(size_t n, size_t size)
{
    calloc_calls++;
    if (calloc_budget == 0) return NULL;
    if (calloc_budget > 0) calloc_budget--;
    return calloc(n, size);
}

/* One life of an instance; 1 when every call succeeded. */
static int oom_life(LogCtx *ctx, const char *survey)
{
    fmi2CallbackFunctions cb = {logger, failing_calloc, free, NULL, ctx};
    fmi2Component c = fmi2Instantiate("oom", fmi2CoSimulation, DRILLSTRING_GUID, resource_uri,
                                      &cb, fmi2False, fmi2False);
    if (!c) return 0;
    int ok = enter_init(c) == fmi2OK;
    const fmi2ValueReference vr = DRILLSTRING_VR_surveyFile;
    if (ok && survey) ok = fmi2SetString(c, &vr, 1, &survey) == fmi2OK;
    ok = ok && fmi2ExitInitializationMode(c) == fmi2OK;
    ok = ok && fmi2DoStep(c, 0.0, H, fmi2True) == fmi2OK;
    fmi2FMUstate state = NULL;
    size_t size = 0;
    ok = ok && fmi2GetFMUstate(c, &state) == fmi2OK &&
         fmi2SerializedFMUstateSize(c, state, &size) == fmi2OK;
    if (state) fmi2FreeFMUstate(c, &state);
    fmi2FreeInstance(c);
    return ok;
}

static void test_out_of_memory(void)
{
    static const char *const surveys[] = {NULL, "WellB.csv"};
    for (int s = 0; s < 2; s++) {
        LogCtx ctx;
        ctx_clear(&ctx);
        calloc_budget = -1;
        calloc_calls = 0;
        int full = oom_life(&ctx, surveys[s]);
        const long needed = calloc_calls;
        long handled = 0, unexplained = 0;
        quiet_log = 1;
        for (long k = 0; k < needed; k++) {
            ctx_clear(&ctx);
            calloc_budget = k;
            calloc_calls = 0;
            int ok = oom_life(&ctx, surveys[s]);
            if (!ok && strstr(ctx.errors, "out of memory")) handled++;
            else if (!ok) unexplained++;
        }
        quiet_log = 0;
        calloc_budget = -1;
        check(full && needed > 3 && handled == needed && unexplained == 0,
              "calloc failing at each of its %ld calls (survey %s): %ld ended in an error "
              "naming it, %ld unexplained", needed, surveys[s] ? surveys[s] : "built-in",
              handled, unexplained);
    }
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    char cwd[4096];
    if (!getcwd(cwd, sizeof cwd)) {
        perror("getcwd");
        return 99;
    }
    /* run from the repository root: the FMU's resources are fmu_src/resources */
    snprintf(resource_uri, sizeof resource_uri, "file://%s/fmu_src/resources", cwd);
    printf("resources: %s\n", resource_uri);
    out_a = alloc_out(N_STEPS);
    out_b = alloc_out(N_STEPS);
    test_reference_run();
    test_interleaved();
    test_resource_survey();
    test_bad_parameters();
    test_step_errors();
    test_fmu_state();
    test_out_of_memory();
    free(out_a);
    free(out_b);
    printf("\ntest_fmi: %d passed, %d failed\n", n_pass, n_fail);
    return n_fail > 100 ? 100 : n_fail;
}
