/* Unit tests of the solver core (fmu_src/core), no FMI. Built and run under ASan + UBSan by
 * tests/c/run.sh. Every check prints one PASS or FAIL line; the exit status is the number of
 * failures (capped), so 0 means all passed.
 *
 *   a. energy conservation of pure transport (no friction, no damping, top held still)
 *   b. energy bookkeeping of the free top drive coupled to the string (rig.c's scheme)
 *   c. survey evaluation (built-in Well B, the same stations from CSV, malformed CSVs)
 *   d. validation messages of ds_string_create
 *   e. the control modes (test_control_modes)
 *   f. the step loop's compiled variants (baseline, AVX2) agree bit for bit
 *   g. the bit torque (static balance, strain energy, state) and the speed input's ramp
 */
#define _POSIX_C_SOURCE 200809L /* mkdtemp, unlink, rmdir for the temporary CSV files */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "drillstring.h"
#include "rig.h"
#include "survey.h"
#include "topdrive.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

#include "check.h"
#include "ref_string.h"

static const DsAllocator AL = {calloc, free};

/* The reference string of docs/design.md section 3 at bitDepth 2500 m, case 1. */
static DsStringConfig ref_config(void) { return ref_string_config(0.34, 0.187); }

/* Lossless string: no friction, no damping. */
static DsStringConfig lossless_config(void)
{
    DsStringConfig c = ref_config();
    c.mu_s = c.mu_k = 0.0;
    c.k_t = 0.0;
    return c;
}

/* omega = 0, tau(x) = 5000*sin(pi*x/L) N*m, exactly 0 at the top and the bit. */
static void set_twisted(DsString *s)
{
    const int nn = ds_string_n_nodes(s);
    const double L = ds_string_node_md(s, nn - 1);
    double *w = calloc((size_t)nn, sizeof(double));
    double *t = calloc((size_t)nn, sizeof(double));
    if (!w || !t) {
        fprintf(stderr, "out of memory\n");
        exit(99);
    }
    for (int i = 1; i < nn - 1; i++) t[i] = 5000.0 * sin(PI * ds_string_node_md(s, i) / L);
    ds_string_set_state(s, w, t);
    free(w);
    free(t);
}

static DsString *make_string(const DsStringConfig *cfg, DsSurvey *sv)
{
    char err[512];
    if (ds_survey_builtin_wellb(sv, &AL, err, sizeof err) != 0) {
        fprintf(stderr, "built-in survey: %s\n", err);
        exit(99);
    }
    DsString *s = ds_string_create(cfg, sv, &AL, err, sizeof err);
    if (!s) {
        fprintf(stderr, "ds_string_create: %s\n", err);
        exit(99);
    }
    return s;
}

/* ------------------------------------------------------------------ a. pure transport */

static void test_transport_energy(void)
{
    printf("\n== a. energy conservation, pure transport (mu_s = mu_k = k_t = 0, top held)\n");
    DsStringConfig cfg = lossless_config();
    DsSurvey sv;
    DsString *s = make_string(&cfg, &sv);
    const double dt = ds_string_dt(s);
    const int nn = ds_string_n_nodes(s);
    printf("   grid: %d nodes, dt = %.6g s, interface node %d, bit node %d\n", nn, dt,
           ds_string_section(s, 1)->first_node, nn - 1);
    set_twisted(s);
    const double e0 = ds_string_energy(s);
    ds_string_step(s, 0.0, NULL);
    const double e1 = ds_string_energy(s);
    ds_string_step(s, 0.0, NULL);
    const double e2 = ds_string_energy(s);
    /* ds_string_set_state writes both parities at once, but the lattice (i+n even) only ever
     * reads the even nodes of step 0; the odd ones are overwritten by step 1 unread. E(0) is
     * evaluated on the even nodes, except that at a section interface on the even parity
     * ds_string_energy also takes the incoming invariants from the interface's odd
     * neighbours, which at step 0 are set_state's values on the unused lattice, and the
     * interface's outgoing invariants are set_state's, not the lossless scattering of those
     * incoming ones. Likewise a top node written with tau(0) != 0 but omega(0) = omega_top is
     * not a reflection (alpha0 != 2*omega_top - beta0), so step 1 changes the energy by the
     * second half of a boundary work that never happened. So E(0) need not be the energy of
     * the state that is transported, and E(1) need not equal it. From step 1 on every value
     * entering the energy was produced (or read) by the scheme; step 2 is the first even step
     * (top node on the lattice) after that, so it is the reference. On the reference grid
     * the interface node is odd (977, printed) and tau(0) = omega(0) = 0, so E(0) happens to
     * agree as well: printed, not asserted. */
    printf("   E(0) = %.12g J, E(1) = %.12g J, E(2) = %.12g J; (E(0)-E(2))/E(2) = %.3g, "
           "(E(1)-E(2))/E(2) = %.3g\n",
           e0, e1, e2, (e0 - e2) / e2, (e1 - e2) / e2);
    const double eref = e2;
    const long n_steps = (long)floor(10.0 / dt + 0.5);
    double max_even = 0.0, max_odd = 0.0;
    double tau_top_max = 0.0;
    for (long n = 3; n <= n_steps; n++) {
        ds_string_step(s, 0.0, NULL);
        double rel = fabs(ds_string_energy(s) - eref) / eref;
        if (n % 2 == 0) max_even = fmax(max_even, rel);
        else max_odd = fmax(max_odd, rel);
        tau_top_max = fmax(tau_top_max, fabs(ds_string_tau_top(s)));
    }
    check(eref > 1e3, "initial string energy %.6g J is that of the twisted string (> 1 kJ)", eref);
    check(tau_top_max > 1000.0,
          "the waves reach the top and reflect (max |tau_top| = %.4g N*m over 10 s)",
          tau_top_max);
    /* Transport is exact (CFL = 1), the top (omega = 0) and the bit (tau = 0) reflect without
     * loss and the interface scatters without loss, and each value carries the same energy
     * weight on both parities, so the energy holds on odd steps as well: checked on every
     * step from step 2 on. */
    check(max_even <= 1e-9,
          "energy constant to 1e-9 relative on every even step over %.0f s (%ld steps): max "
          "rel. deviation %.3g",
          n_steps * dt, n_steps, max_even);
    check(max_odd <= 1e-9,
          "energy constant to 1e-9 relative on every odd step as well: max rel. deviation %.3g",
          max_odd);
    check(fabs(e1 - e2) / e2 <= 1e-9,
          "E(1) = E(2) to 1e-9 (the first step already transports the step-0 lattice "
          "losslessly): %.3g",
          fabs(e1 - e2) / e2);
    ds_string_free(s, &AL);
    ds_survey_free(&sv, &AL);
}

/* ------------------------------------------------------------------ b. free top drive */

/* Energy bookkeeping of the explicit top-drive coupling (rig.c: the top drive is advanced
 * first with the surface torque held since the last top-node update, then the string is
 * stepped with the new omega_td; the top node is updated on even steps).
 *
 * Let k = 2m be an even step, w_k = omega_td after step k (the speed the top node moved with
 * at step k) and tau_k = tau(t,0) computed at step k. tau_k is held over steps k+1 and k+2:
 *
 *   top drive:  w_{k+2} = w_k - 2*dt*tau_k/J, so
 *               J/2*(w_{k+2}^2 - w_k^2) = -2*dt*tau_k*w_k + 2*dt^2*tau_k^2/J.
 *
 *   string:     the top half-node reflects alpha0 = 2*w_k - beta0, so tau_k = Z*(w_k - beta0)
 *               and alpha0^2 - beta0^2 = (alpha0 - beta0)*(alpha0 + beta0) = (2*tau_k/Z)*2*w_k.
 *               ds_string_energy weights the top half-node's alpha0 and beta0 with Z*dt/4 each,
 *               an interior node's with Z*dt/2. beta0 arrived from node 1 (weight Z*dt/2) and
 *               alpha0 leaves to node 1 at step k+1 (weight Z*dt/2), so the top-boundary work
 *               Z*dt/2*(alpha0^2 - beta0^2) = 2*dt*tau_k*w_k enters the string energy in two
 *               halves, G_k = dt*tau_k*w_k at step k and G_k at step k+1.
 *
 * So the string gains 2*dt*tau_k*w_k and the top drive loses it minus 2*dt^2*tau_k^2/J, as the
 * brief says, but the string's gain is booked over steps (k, k+1) while the top drive's loss
 * falls on steps (k+1, k+2). With E = ds_string_energy + J/2*omega_td^2 read on even steps:
 *
 *   E_{k+2} - E_k = 2*dt^2*tau_k^2/J + G_{k+2} - G_k           (exact in exact arithmetic)
 *
 * i.e. the naive per-pair identity E_{k+2} - E_k = 2*dt^2*tau_k^2/J is off by the change of
 * the half-booked work G. The quantity E*_k = E_k - G_k (the string energy with the top
 * half-node counted before its reflection, Z*dt/2*beta0^2) obeys it exactly:
 *
 *   E*_{k+2} - E*_k = 2*dt^2*tau_k^2/J,   so  0 <= E*(T) - E*(0) <= T*dt*max(tau^2)/J.
 *
 * The raw E telescopes to E(T) - E(0) = sum of 2*dt^2*tau^2/J + G_T - G_0.
 * (There is no dissipation anywhere: mu_s = mu_k = k_t = 0.) */
static void test_topdrive_energy(void)
{
    printf("\n== b. free top drive (no controller, friction or damping): energy bookkeeping\n");
    DsStringConfig cfg = lossless_config();
    DsSurvey sv, sv2;
    DsString *s = make_string(&cfg, &sv);
    DsString *s2 = make_string(&cfg, &sv2); /* the same, stepped through ds_rig_step */
    const double dt = ds_string_dt(s);
    const double J = 2900.0;
    const double w_init = 2.0; /* rad/s, string at rest and twisted */
    DsTopDriveConfig tdc = {J, 0.0, 0.0, 0.0};
    DsTopDrive td;
    ds_topdrive_init(&td, &tdc, dt);
    td.omega = w_init;
    set_twisted(s);

    char err[512];
    DsRig rig;
    int rc = ds_rig_init(&rig, s2, &tdc, DS_CONTROL_TORQUE_INPUT, NULL, err, sizeof err);
    check(rc == 0, "ds_rig_init in torque-input mode with kp = ki = 0 accepts J_TD = %g (%s)",
          J, rc == 0 ? "ok" : err);
    rig.td.omega = w_init;
    set_twisted(s2);

    long n = 0;
    int rig_identical = 1;
    /* what rig.c does, with tau_m = 0 */
#define STEP()                                                                               \
    do {                                                                                     \
        ds_topdrive_advance(&td, 0.0, 0.0, ds_string_tau_top(s));                            \
        ds_string_step(s, td.omega, NULL);                                                   \
        ds_rig_step(&rig, 0.0, 0.0);                                                         \
        if (td.omega != rig.td.omega || ds_string_tau_top(s) != ds_string_tau_top(s2) ||     \
            ds_string_energy(s) != ds_string_energy(s2))                                     \
            rig_identical = 0;                                                               \
        n++;                                                                                 \
    } while (0)

    /* step 2 is the first even step on the consistent lattice (see a.) */
    STEP();
    STEP();
    double tau_k = ds_string_tau_top(s), w_k = td.omega;
    double E_k = ds_string_energy(s) + 0.5 * J * w_k * w_k;
    const double E_ref = E_k, G_ref = dt * tau_k * w_k, Estar_ref = E_ref - G_ref;
    double sum_pred = 0.0, max_tau2 = tau_k * tau_k;
    double max_pair_err = 0.0, max_pair_naive = 0.0, max_cum_err = 0.0, max_G = fabs(G_ref);
    double min_pred = INFINITY;
    const long n_steps = (long)floor(10.0 / dt + 0.5);
    while (n + 2 <= n_steps) {
        const double pred = 2.0 * dt * dt * tau_k * tau_k / J;
        const double Estar_k = E_k - dt * tau_k * w_k;
        STEP();
        STEP();
        const double tau_n = ds_string_tau_top(s), w_n = td.omega;
        const double E_n = ds_string_energy(s) + 0.5 * J * w_n * w_n;
        const double G_n = dt * tau_n * w_n;
        const double Estar_n = E_n - G_n;
        sum_pred += pred;
        min_pred = fmin(min_pred, pred);
        max_pair_err = fmax(max_pair_err, fabs((Estar_n - Estar_k) - pred));
        max_pair_naive = fmax(max_pair_naive, fabs((E_n - E_k) - pred));
        max_cum_err = fmax(max_cum_err, fabs((Estar_n - Estar_ref) - sum_pred));
        max_G = fmax(max_G, fabs(G_n));
        max_tau2 = fmax(max_tau2, tau_n * tau_n);
        tau_k = tau_n;
        w_k = w_n;
        E_k = E_n;
    }
#undef STEP
    const double T = (n - 2) * dt;
    const double Estar_T = E_k - dt * tau_k * w_k;
    printf("   %ld steps (dt = %.6g s), T = %.4f s after the reference step 2\n", n, dt, T);
    printf("   E(0) = %.10g J, E(T) = %.10g J, E(T)-E(0) = %.6g J; E*(T)-E*(0) = %.6g J; "
           "sum 2*dt^2*tau^2/J = %.6g J; G(T)-G(0) = %.6g J; max|G| = %.4g J\n",
           E_ref, E_k, E_k - E_ref, Estar_T - Estar_ref, sum_pred, dt * tau_k * w_k - G_ref,
           max_G);
    printf("   naive per-pair identity (raw E, without the G terms): max error %.4g J = %.3g of "
           "E; it is the change of G, not round-off\n",
           max_pair_naive, max_pair_naive / E_ref);
    check(rig_identical,
          "the test's top-drive integration is bitwise what ds_rig_step does (torque-input "
          "mode, tau_m_in = 0)");
    check(max_pair_err <= 1e-9 * E_ref,
          "every pair of steps: E* changes by exactly 2*dt^2*tau_top^2/J: max error %.3g J = "
          "%.3g relative to E (limit 1e-9)",
          max_pair_err, max_pair_err / E_ref);
    check(max_cum_err <= 1e-9 * E_ref,
          "cumulative: E*(t) - E*(0) = sum of 2*dt^2*tau^2/J at every even step: max error "
          "%.3g J = %.3g relative (limit 1e-9)",
          max_cum_err, max_cum_err / E_ref);
    const double raw_cum_err = fabs((E_k - E_ref) - (sum_pred + dt * tau_k * w_k - G_ref));
    check(raw_cum_err <= 1e-9 * E_ref,
          "raw E telescopes: E(T) - E(0) = sum 2*dt^2*tau^2/J + G(T) - G(0): error %.3g "
          "relative",
          raw_cum_err / E_ref);
    const double bound = T * dt * max_tau2 / J;
    check(Estar_T - Estar_ref >= 0.0 && Estar_T - Estar_ref <= bound,
          "0 <= E*(T) - E*(0) = %.6g J <= T*dt*max(tau^2)/J = %.6g J", Estar_T - Estar_ref,
          bound);
    check(fabs(E_k - E_ref) <= bound, "|E(T) - E(0)| = %.6g J <= T*dt*max(tau^2)/J = %.6g J",
          fabs(E_k - E_ref), bound);
    check(sum_pred > 1e3 * max_pair_err && sum_pred > 0.0,
          "the check is not vacuous: the Euler energy gain %.4g J is far above the round-off "
          "%.3g J",
          sum_pred, max_pair_err);
    ds_string_free(s, &AL);
    ds_string_free(s2, &AL);
    ds_survey_free(&sv, &AL);
    ds_survey_free(&sv2, &AL);
}

/* ------------------------------------------------------------------ c. survey */

static char tmpdir[512];

static int write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fputs(text, f);
    return fclose(f);
}

static void expect_csv_error(const char *what, const char *name, const char *text)
{
    char path[700], err[1024];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    if (text && write_file(path, text) != 0) {
        check(0, "could not write %s", path);
        return;
    }
    DsSurvey sv;
    err[0] = '\0';
    int rc = ds_survey_read_csv(&sv, path, &AL, err, sizeof err);
    check(rc == -1 && strstr(err, "surveyFile") != NULL && sv.md == NULL,
          "CSV %s: rc = %d, message: %s", what, rc, err);
    if (rc == 0) ds_survey_free(&sv, &AL);
    if (text) unlink(path);
}

static void test_survey(void)
{
    printf("\n== c. survey\n");
    char err[1024];
    DsSurvey b;
    check(ds_survey_builtin_wellb(&b, &AL, err, sizeof err) == 0, "built-in Well B loads");
    struct { double md, inc_deg; } pts[] = {{0.0, 0.0},     {150.0, 0.0},   {300.0, 0.0},
                                            {500.0, 20.0},  {700.0, 40.0},  {1000.0, 40.0},
                                            {1287.5, 42.5}, {1325.0, 45.0}, {2000.0, 45.0},
                                            {3000.0, 45.0}};
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        DsSurveyPoint p = ds_survey_eval(&b, pts[i].md);
        check(fabs(p.inc - pts[i].inc_deg * DEG) <= 1e-12,
              "Well B inclination at MD %g m = %.12g deg (expected %g)", pts[i].md, p.inc / DEG,
              pts[i].inc_deg);
    }
    const double build1 = 3.0 * DEG / 30.0, build2 = 2.0 * DEG / 30.0;
    double max_err = 0.0;
    /* At a station ds_survey_eval uses the interval below it (right-continuous derivative):
     * dinc_ds(700) is the hold's 0, dinc_ds(300) the build's. So the build is [300, 700). */
    for (double md = 300.0; md < 700.0; md += 12.5)
        max_err = fmax(max_err, fabs(ds_survey_eval(&b, md).dinc_ds - build1));
    check(max_err <= 1e-12 * build1 + 1e-15,
          "dinc_ds = 3 deg/30 m = %.9g rad/m over the 300-700 m build (max error %.3g rad/m)",
          build1, max_err);
    max_err = 0.0;
    for (double md = 1250.0; md < 1325.0; md += 5.0)
        max_err = fmax(max_err, fabs(ds_survey_eval(&b, md).dinc_ds - build2));
    check(max_err <= 1e-12 * build2 + 1e-15,
          "dinc_ds = 2 deg/30 m over the 1250-1325 m build (max error %.3g rad/m)", max_err);
    double max_hold = 0.0;
    const double holds[] = {100.0, 299.0, 701.0, 1000.0, 1249.0, 1326.0, 2000.0, 2999.0};
    for (size_t i = 0; i < sizeof holds / sizeof holds[0]; i++) {
        DsSurveyPoint p = ds_survey_eval(&b, holds[i]);
        max_hold = fmax(max_hold, fmax(fabs(p.dinc_ds), fabs(p.dazi_ds_sin_inc)));
    }
    check(max_hold <= 1e-12, "dinc_ds = dazi_ds*sin(inc) = 0 on the holds (max %.3g rad/m)",
          max_hold);

    /* the same stations from a CSV file, with a header line first and a comment */
    char path[700];
    snprintf(path, sizeof path, "%s/wellb.csv", tmpdir);
    write_file(path, "md_m,inclination_deg,azimuth_deg\n0,0,0\n# the build\n300,0,0\n700,40,0\n"
                     "1250,40,0\n1325,45,0\n3000,45,0\n");
    DsSurvey c;
    int rc = ds_survey_read_csv(&c, path, &AL, err, sizeof err);
    check(rc == 0, "CSV with the Well B stations loads (%s)", rc == 0 ? "ok" : err);
    if (rc == 0) {
        int same = c.n == b.n;
        long n_cmp = 0;
        for (double md = 0.0; same && md <= 3000.0; md += 7.3) {
            DsSurveyPoint p = ds_survey_eval(&b, md), q = ds_survey_eval(&c, md);
            same = p.inc == q.inc && p.azi == q.azi && p.dinc_ds == q.dinc_ds &&
                   p.dazi_ds_sin_inc == q.dazi_ds_sin_inc;
            n_cmp++;
        }
        check(same, "CSV survey evaluates bitwise identical to the built-in one (%ld MDs)",
              n_cmp);
        ds_survey_free(&c, &AL);
    }
    unlink(path);
    /* Comment lines before the header, as in fmu_src/resources/WellB.csv (survey.h: "Lines
     * that start with '#' and a first line that is not numeric (a header) are skipped"). */
    snprintf(path, sizeof path, "%s/wellb_commented.csv", tmpdir);
    write_file(path, "# Well B\n# MD, inclination, azimuth\nmd_m,inclination_deg,azimuth_deg\n"
                     "0,0,0\n300,0,0\n700,40,0\n1250,40,0\n1325,45,0\n3000,45,0\n");
    rc = ds_survey_read_csv(&c, path, &AL, err, sizeof err);
    check(rc == 0, "CSV with comment lines before its header loads (%s)", rc == 0 ? "ok" : err);
    if (rc == 0) ds_survey_free(&c, &AL);
    unlink(path);
    /* The file shipped in the FMU's resources must load and be the same survey (run.sh runs
     * from the repository root). */
    FILE *probe = fopen("fmu_src/resources/WellB.csv", "r");
    if (probe) {
        fclose(probe);
        rc = ds_survey_read_csv(&c, "fmu_src/resources/WellB.csv", &AL, err, sizeof err);
        check(rc == 0, "fmu_src/resources/WellB.csv loads (%s)", rc == 0 ? "ok" : err);
        if (rc == 0) {
            int same = c.n == b.n;
            for (int i = 0; same && i < c.n; i++)
                same = c.md[i] == b.md[i] && c.inc[i] == b.inc[i] && c.azi[i] == b.azi[i];
            check(same, "fmu_src/resources/WellB.csv holds the built-in stations");
            ds_survey_free(&c, &AL);
        }
    } else {
        printf("   (fmu_src/resources/WellB.csv is not reachable from the working directory: "
               "not checked)\n");
    }

    expect_csv_error("non-numeric field in a data line", "bad_field.csv",
                     "md,inc,azi\n0,0,0\n300,abc,0\n700,40,0\n");
    expect_csv_error("decreasing MD", "decreasing.csv", "0,0,0\n700,40,0\n300,0,0\n");
    expect_csv_error("one station only", "one.csv", "md,inc,azi\n0,0,0\n");
    expect_csv_error("missing file", "does_not_exist.csv", NULL);
    expect_csv_error("inclination 200 deg", "inc200.csv", "0,0,0\n1000,200,0\n");
    expect_csv_error("two fields in a data line", "two_fields.csv", "0,0,0\n1000,20\n");
    expect_csv_error("empty file", "empty.csv", "");
    ds_survey_free(&b, &AL);
}

/* ------------------------------------------------------------------ d. validation */

static void expect_create_error(const char *what, const DsStringConfig *cfg, const DsSurvey *sv,
                                const char *name)
{
    char err[1024] = "";
    DsString *s = ds_string_create(cfg, sv, &AL, err, sizeof err);
    check(s == NULL && strstr(err, name) != NULL, "%s: %s, message names '%s': %s", what,
          s ? "created (expected NULL)" : "NULL", name, err);
    char err2[1024] = "";
    int rc = ds_string_check(cfg, sv, err2, sizeof err2);
    /* the grid-dependent limits are found by create only */
    if (rc == 0 && strstr(err, "grid") == NULL && strstr(err, "half a grid step") == NULL)
        check(0, "%s: ds_string_check accepts what ds_string_create rejects", what);
    if (s) ds_string_free(s, &AL);
}

static void test_validation(void)
{
    printf("\n== d. validation of ds_string_create\n");
    char err[1024];
    DsSurvey sv;
    if (ds_survey_builtin_wellb(&sv, &AL, err, sizeof err) != 0) {
        check(0, "built-in survey: %s", err);
        return;
    }
    DsStringConfig ok = ref_config();
    DsString *s = ds_string_create(&ok, &sv, &AL, err, sizeof err);
    check(s != NULL, "the reference configuration is accepted");
    if (s) {
        double len = 0.0;
        for (int k = 0; k < ds_string_n_sections(s); k++) {
            const DsSectionGrid *g = ds_string_section(s, k);
            double err_len = g->length_model - ok.sec[k].length;
            check(fabs(err_len) <= 0.5 * g->dx,
                  "section %d rounded to %d steps of %.4g m: length error %.4g m within half a "
                  "step",
                  k + 1, g->n_steps, g->dx, err_len);
            len += ok.sec[k].length;
        }
        check(ds_string_node_md(s, ds_string_n_nodes(s) - 1) == len,
              "bit node at the exact bit depth %g m", len);
        check(fabs(0.01 / ds_string_dt(s) - floor(0.01 / ds_string_dt(s) + 0.5)) < 1e-9 &&
                  (long)floor(0.01 / ds_string_dt(s) + 0.5) % 2 == 0,
              "dt = %.6g s divides the 0.01 s sync step an even number of times",
              ds_string_dt(s));
        ds_string_free(s, &AL);
    }

    DsStringConfig c;
    c = ok; c.sec[0].id = c.sec[0].od;
    expect_create_error("pipe id = od", &c, &sv, "pipe.id");
    c = ok; c.sec[1].id = 0.25;
    expect_create_error("bha id > od", &c, &sv, "bha.id");
    c = ok; c.sec[0].od = 0.0; c.sec[0].id = 0.0;
    expect_create_error("pipe od = 0", &c, &sv, "pipe.od");
    c = ok; c.sec[0].od = -0.1;
    expect_create_error("pipe od < 0", &c, &sv, "pipe.od");
    c = ok; c.sec[0].length = NAN;
    expect_create_error("pipe length NaN", &c, &sv, "pipe.length");
    c = ok; c.sec[1].G = INFINITY;
    expect_create_error("bha G infinite", &c, &sv, "bha.G");
    c = ok; c.sec_name[0] = NULL; c.sec[0].rho = 0.0;
    expect_create_error("unnamed section rho = 0", &c, &sv, "section[1].rho");
    c = ok; c.mu_k = 0.5;
    expect_create_error("mu_k > mu_s", &c, &sv, "mu_k");
    c = ok; c.mu_s = NAN;
    expect_create_error("mu_s NaN", &c, &sv, "mu_s");
    c = ok; c.omega_c = 0.0;
    expect_create_error("omega_c = 0", &c, &sv, "omega_c");
    c = ok; c.omega_c = -1.0;
    expect_create_error("omega_c < 0", &c, &sv, "omega_c");
    c = ok; c.k_t = -0.1;
    expect_create_error("k_t < 0", &c, &sv, "k_t");
    c = ok; c.n_cells = DS_MIN_NODES - 1;
    expect_create_error("nCells below the minimum", &c, &sv, "nCells");
    c = ok; c.n_cells = DS_MAX_NODES + 1;
    expect_create_error("nCells above the maximum", &c, &sv, "nCells");
    c = ok; c.n_cells = -5;
    expect_create_error("nCells negative", &c, &sv, "nCells");
    c = ok; c.n_sections = 0;
    expect_create_error("no sections", &c, &sv, "sections");
    c = ok; c.sec[1].length = 0.5;
    expect_create_error("BHA shorter than half a grid step", &c, &sv, "bha.length");
    c = ok; c.normal_force = DS_NF_SOFT_STRING; c.mud_density = 8000.0;
    expect_create_error("softString with mud denser than steel", &c, &sv, "mudDensity");

    /* a survey that ends above the bit */
    char path[700];
    snprintf(path, sizeof path, "%s/short.csv", tmpdir);
    write_file(path, "0,0,0\n1000,10,0\n");
    DsSurvey short_sv;
    int rc = ds_survey_read_csv(&short_sv, path, &AL, err, sizeof err);
    check(rc == 0, "2-station survey to 1000 m loads (%s)", rc == 0 ? "ok" : err);
    if (rc == 0) {
        expect_create_error("survey ends at 1000 m above the 2500 m bit", &ok, &short_sv,
                            "surveyFile");
        ds_survey_free(&short_sv, &AL);
    }
    unlink(path);
    ds_survey_free(&sv, &AL);
}

/* ---------------------------------------------------------------- control modes */

static void expect_rig_error(const char *what, DsString *s, const DsTopDriveConfig *td,
                             DsControlMode mode, const DsMitigationConfig *mit, const char *name,
                             const char *limit)
{
    char err[512] = "";
    DsRig rig;
    int rc = ds_rig_init(&rig, s, td, mode, mit, err, sizeof err);
    check(rc != 0 && strstr(err, name) && strstr(err, limit), "%s refused naming %s and '%s' (%s)",
          what, name, limit, rc != 0 ? err : "accepted");
}

static void test_control_modes(void)
{
    printf("\n== e. control modes: the lowest mode, validation, 30 s of case 1 in each mode\n");
    DsStringConfig cfg = ref_config();
    cfg.n_cells = 200;
    DsSurvey sv;
    DsString *probe = make_string(&cfg, &sv);
    const DsTopDriveConfig td = {2900.0, 38000.0, 100000.0, 1.0};
    const DsMitigationConfig mit = {0.0, 0.0, 0.0, 0.0, 1.0};

    /* a uniform string held at the top, free at the bit: quarter wave, pi*c/(2*L) */
    {
        DsStringConfig u = lossless_config();
        u.n_sections = 1;
        u.sec[0].length = 2500.0;
        u.n_cells = 400;
        DsSurvey usv;
        DsString *us = make_string(&u, &usv);
        const DsSectionGrid *g = ds_string_section(us, 0);
        const double expect = 3.14159265358979323846 * g->c / (2.0 * g->length_model);
        const double got = ds_string_lowest_mode(us);
        check(fabs(got - expect) < 1e-9 * expect,
              "lowest mode of a uniform string = pi*c/(2L) = %.9g rad/s (got %.9g)", expect, got);
        ds_string_free(us, &AL);
        ds_survey_free(&usv, &AL);
    }

    expect_rig_error("softTorque without mitigation settings", probe, &td, DS_CONTROL_SOFT_TORQUE,
                     NULL, "controlMode", "mitigation");
    expect_rig_error("controlMode 7", probe, &td, (DsControlMode)7, &mit, "controlMode",
                     "switching");
    {
        DsMitigationConfig b = mit;
        b.z_impedance = -1.0;
        expect_rig_error("zTorqueImpedance -1", probe, &td, DS_CONTROL_Z_TORQUE, &b,
                         "zTorqueImpedance", ">= 0");
        b = mit;
        b.z_cutoff = NAN;
        expect_rig_error("zTorqueCutoff NaN", probe, &td, DS_CONTROL_Z_TORQUE, &b,
                         "zTorqueCutoff", "not finite");
        b = mit;
        b.st_damping = 0.0;
        expect_rig_error("softTorqueDamping 0", probe, &td, DS_CONTROL_SOFT_TORQUE, &b,
                         "softTorqueDamping", "> 0");
        b = mit;
        b.st_frequency = 1e6;
        expect_rig_error("softTorqueFrequency 1e6", probe, &td, DS_CONTROL_SOFT_TORQUE, &b,
                         "softTorqueFrequency", "1/solverStep");
        b = mit;
        b.z_impedance = 1.0;
        expect_rig_error("zTorqueImpedance 1 (too stiff for the explicit coupling)", probe, &td,
                         DS_CONTROL_Z_TORQUE, &b, "J_TD", "Z_feedback");
    }
    ds_string_free(probe, &AL);
    ds_survey_free(&sv, &AL);

    static const char *names[DS_CONTROL_N_MODES] = {"pi",      "torqueInput", "softTorque",
                                                    "zTorque", "switching",   "speedInput"};
    for (int mode = 0; mode < DS_CONTROL_N_MODES; mode++) {
        DsString *s = make_string(&cfg, &sv);
        char err[512];
        DsRig rig;
        int rc = ds_rig_init(&rig, s, &td, (DsControlMode)mode, &mit, err, sizeof err);
        check(rc == 0, "%s: ds_rig_init accepts the defaults (%s)", names[mode],
              rc == 0 ? "ok" : err);
        if (rc != 0) {
            ds_string_free(s, &AL);
            ds_survey_free(&sv, &AL);
            continue;
        }
        const long n = (long)floor(30.0 / ds_string_dt(s) + 0.5);
        int finite = 1, stage_ok = 1;
        size_t size = ds_string_state_size(s) + ds_rig_state_size();
        unsigned char *blob = malloc(size), *blob2 = malloc(size);
        double w_saved = 0.0;
        /* speed input: 60 rpm reached over the first second (the ramp is rig state too) */
        if (mode == DS_CONTROL_SPEED_INPUT)
            ds_rig_speed_target(&rig, 6.283185307179586, 1.0 / ds_string_dt(s));
        for (long k = 0; k < n; k++) {
            ds_rig_step(&rig, 6.283185307179586, 15000.0);
            if (k == n / 2) {
                ds_string_state_save(s, blob);
                ds_rig_state_save(&rig, blob + ds_string_state_size(s));
            }
            const double w = ds_string_summary(s).omega_bit;
            if (!isfinite(w) || !isfinite(rig.td.omega) || !isfinite(rig.tau_m)) finite = 0;
            if (mode == DS_CONTROL_SWITCHING ? (rig.stage != 1 && rig.stage != 2)
                                             : rig.stage != 0)
                stage_ok = 0;
        }
        w_saved = ds_string_summary(s).omega_bit;
        const int stage_end = rig.stage;
        const long switches = rig.switches;
        /* restore the half-time state and repeat the second half */
        ds_string_state_load(s, blob);
        ds_rig_state_load(&rig, blob + ds_string_state_size(s));
        for (long k = n / 2 + 1; k < n; k++) ds_rig_step(&rig, 6.283185307179586, 15000.0);
        ds_string_state_save(s, blob2);
        check(finite && stage_ok, "%s: 30 s of case 1 from rest, every output finite, stage %d",
              names[mode], stage_end);
        check(ds_string_summary(s).omega_bit == w_saved && rig.stage == stage_end &&
                  rig.switches == switches,
              "%s: the second 15 s after a state restore repeat bit for bit", names[mode]);
        if (mode == DS_CONTROL_SWITCHING)
            check(stage_end == 2 && switches % 2 == 1,
                  "switching: in stage 2 after 30 s (%ld stage changes)", switches);
        free(blob);
        free(blob2);
        ds_string_free(s, &AL);
        ds_survey_free(&sv, &AL);
    }
}

/* ------------------------------------------------------------------ f. SIMD paths */

/* The same string stepped on each compiled variant of the step loop (drillstring.h,
 * DsSimdPath) through stick-slip, with an observer's injection and the step's flags on every
 * other step (each set of them in turn): every flag and the whole state equal bit for bit. */
static void test_simd_paths(void)
{
    printf("\n== f. step loop variants: baseline against %s\n", ds_simd_name(ds_simd_best()));
    DsSurvey sv[2];
    DsStringConfig cfg = ref_config();
    DsString *s[2] = {make_string(&cfg, &sv[0]), make_string(&cfg, &sv[1])};
    check(ds_string_set_simd(s[0], DS_SIMD_BASELINE) == 0 &&
              ds_string_simd(s[0]) == DS_SIMD_BASELINE,
          "a string can be set to the baseline path");
    check(ds_string_set_simd(s[1], ds_simd_best()) == 0 && ds_string_simd(s[1]) == ds_simd_best(),
          "and to the best path of this CPU (%s)", ds_simd_name(ds_simd_best()));
    if (ds_simd_best() == DS_SIMD_BASELINE)
        check(ds_string_set_simd(s[1], DS_SIMD_AVX2) == -1, "AVX2 is refused on this CPU");
    const double dt = ds_string_dt(s[0]);
    int flags_equal = 1, implied = 1, seen[4] = {0, 0, 0, 0};
    long n_steps = (long)(60.0 / dt);
    for (long n = 0; n < n_steps; n++) {
        const double t = (double)n * dt;
        /* a ramp to 60 rpm over 5 s: breakaway, then stick-slip */
        const double omega_top = 2.0 * PI * (t < 5.0 ? t / 5.0 : 1.0);
        const DsInjection inj = {1e-4 * sin(t), -2e-4 * cos(t), 1e-3 * sin(3.0 * t), 5e-4};
        if (n & 1) {
            const int which = (int)((n >> 1) % 3) + 1; /* in band, below, both */
            int fl[2];
            for (int k = 0; k < 2; k++) fl[k] = ds_string_step_flags(s[k], omega_top, &inj, which);
            flags_equal &= fl[0] == fl[1] && (fl[0] & ~which) == 0;
            /* |omega| <= omega_c implies omega <= omega_c */
            implied &= !(fl[0] & DS_STEP_IN_BAND) || which != (DS_STEP_IN_BAND | DS_STEP_BELOW) ||
                       (fl[0] & DS_STEP_BELOW);
            if (which == (DS_STEP_IN_BAND | DS_STEP_BELOW)) seen[fl[0]] = 1;
        } else {
            for (int k = 0; k < 2; k++) ds_string_step(s[k], omega_top, &inj);
        }
    }
    check(flags_equal, "step flags equal over %ld steps, none reported that was not asked for",
          n_steps);
    check(implied, "a step in the band is a step below omega_c");
    /* stick-slip turns forward (neither flag), sticks (both) and slips forward through the
     * band (in band and below) */
    check(seen[0] && seen[DS_STEP_IN_BAND | DS_STEP_BELOW],
          "the run saw steps with no node at or below omega_c and steps with one in the band");
    const size_t nb = ds_string_state_size(s[0]);
    unsigned char *buf[2] = {malloc(nb), malloc(nb)};
    if (!buf[0] || !buf[1]) {
        fprintf(stderr, "out of memory\n");
        exit(99);
    }
    for (int k = 0; k < 2; k++) ds_string_state_save(s[k], buf[k]);
    DsStringSummary q0 = ds_string_summary(s[0]), q1 = ds_string_summary(s[1]);
    check(memcmp(buf[0], buf[1], nb) == 0, "the state after 60 s equal bit for bit (%zu bytes)", nb);
    check(q0.stuck_fraction > 0.0 && q0.min_omega < ds_string_omega_c(s[0]),
          "the run went through the stick band (stuck fraction %.3f at the end, min omega %.3g "
          "rad/s)", q0.stuck_fraction, q0.min_omega);
    check(memcmp(&q0, &q1, sizeof q0) == 0, "summary equal bit for bit");
    for (int k = 0; k < 2; k++) {
        free(buf[k]);
        ds_string_free(s[k], &AL);
        ds_survey_free(&sv[k], &AL);
    }
}

/* ------------------------------------------------------------------ g. bit torque, speed input */

/* The bit torque: a string without friction held still at the top, a torque tau_b applied at
 * the bit from rest: damping brings it to the static balance, the same torque tau_b all along the string
 * (no friction to take any of it), with the strain energy tau_b^2/2 * sum L_i/(G_i*J_i) over
 * the lengths the waves see. The torque leaves and comes back with the state blob. */
static void test_inputs(void)
{
    printf("\n== g. bit torque: static balance of a string held at the top, the state blob; "
           "the speed input's ramp\n");
    DsStringConfig cfg = lossless_config();
    cfg.k_t = 1.0; /* the lowest mode decays as exp(-k_t*t/2): e^-30 after 60 s */
    cfg.n_cells = 200;
    DsSurvey sv;
    DsString *s = make_string(&cfg, &sv);
    const double tau_b = 7500.0;
    ds_string_set_bit_torque(s, tau_b);
    const long n = (long)floor(60.0 / ds_string_dt(s) + 0.5);
    for (long k = 0; k < n; k++) ds_string_step(s, 0.0, NULL);
    double worst = 0.0;
    for (int i = 0; i < ds_string_n_nodes(s); i++)
        worst = fmax(worst, fabs(ds_string_node_tau(s, i) - tau_b));
    check(fabs(ds_string_tau_top(s) - tau_b) < 1e-6 * tau_b && worst < 1e-6 * tau_b,
          "after 60 s every node holds tau_bit = %g N*m (surface %.9g, worst node off by %.3g)",
          tau_b, ds_string_tau_top(s), worst);
    check(fabs(ds_string_omega_bit(s)) < 1e-9, "and the bit is at rest (%.3g rad/s)",
          ds_string_omega_bit(s));
    double strain = 0.0;
    for (int k = 0; k < ds_string_n_sections(s); k++) {
        const DsSection *q = &cfg.sec[k];
        const double J = PI / 32.0 * (pow(q->od, 4) - pow(q->id, 4));
        strain += 0.5 * tau_b * tau_b * ds_string_section(s, k)->length_model / (q->G * J);
    }
    const double e = ds_string_energy(s);
    check(fabs(e - strain) < 1e-6 * strain,
          "string energy %.9g J = strain energy of the uniform torque %.9g J", e, strain);
    unsigned char *blob = malloc(ds_string_state_size(s));
    if (!blob) exit(99);
    ds_string_state_save(s, blob);
    ds_string_set_bit_torque(s, 0.0);
    ds_string_state_load(s, blob);
    check(ds_string_bit_torque(s) == tau_b, "the state blob holds the bit torque (%g N*m)",
          ds_string_bit_torque(s));
    free(blob);

    /* The speed input's ramp, on the same string: the top drive moves linearly to the target
     * over the given steps, lands on it exactly and holds it. (Its motor torque is checked
     * against the PI's, whose speed trace a speed-input run replays: tests/test_speed_input.py.) */
    const DsTopDriveConfig td = {2900.0, 38000.0, 100000.0, 1.0};
    char err[512];
    DsRig rig;
    if (ds_rig_init(&rig, s, &td, DS_CONTROL_SPEED_INPUT, NULL, err, sizeof err) != 0) {
        check(0, "ds_rig_init(speedInput): %s", err);
    } else {
        const double target = 3.0;
        ds_rig_speed_target(&rig, target, 12.0);
        int linear = 1;
        for (int k = 1; k <= 20; k++) {
            ds_rig_step(&rig, 0.0, 0.0);
            const double expect = k >= 12 ? target : target * k / 12.0;
            if (fabs(rig.td.omega - expect) > 1e-15 * target ||
                (k >= 12 && rig.td.omega != target))
                linear = 0;
        }
        check(linear, "speed input: 12 steps to %g rad/s, linear, exactly the target at step 12 "
                      "and after",
              target);
        ds_rig_speed_target(&rig, 1.0, 0.0);
        ds_rig_step(&rig, 0.0, 0.0);
        check(rig.td.omega == 1.0, "speed input, steps = 0: the target at the next step (%g rad/s)",
              rig.td.omega);
    }
    ds_string_free(s, &AL);
    ds_survey_free(&sv, &AL);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/ds_test_core_XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(tmpdir)) {
        perror("mkdtemp");
        return 99;
    }
    test_transport_energy();
    test_topdrive_energy();
    test_survey();
    test_validation();
    test_control_modes();
    test_simd_paths();
    test_inputs();
    rmdir(tmpdir);
    printf("\ntest_core: %d passed, %d failed\n", n_pass, n_fail);
    return n_fail > 100 ? 100 : n_fail;
}
