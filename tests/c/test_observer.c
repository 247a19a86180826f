/* Unit tests of the adaptive observer (fmu_src/core/observer.[ch]), no FMI. Built and run under
 * ASan + UBSan by tests/c/run.sh. Every check prints one PASS or FAIL line; the exit status is
 * the number of failures (capped).
 *
 *   a. without friction the state estimate converges (docs/observer.md, "Convergence without
 *      friction"): an observer started at rest on a running plant forgets its initial error
 *   b. with the true friction and the plant's own inputs the observer tracks the bit speed
 *   c. validation messages name the parameter and its limit
 *   d. state save/load round trip continues bit for bit; l_s = 0 freezes mu_s
 *   e. the saturation mu_s_hat >= mu_k_hat + delta_s (l_s > 0) holds under a driving error
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drillstring.h"
#include "observer.h"
#include "rig.h"
#include "startup.h"
#include "survey.h"

#define PI 3.14159265358979323846

#include "check.h"
#include "ref_string.h"

static const DsAllocator AL = {calloc, free};

static DsObserverGains default_gains(void)
{
    DsObserverGains g;
    memset(&g, 0, sizeof g);
    g.p0 = 1.0;
    g.tau_nu = 0.05;
    g.tau_e = 1.0;
    g.l_k = 0.05;
    g.l_s = 0.02;
    g.delta_s = 0.02;
    g.tau_cost = 60.0;
    g.t_start = 30.0;
    g.mu_min = 0.01;
    g.mu_max = 2.0;
    g.twin_fraction = 1.0; /* the twins on the observer's grid, unless a test says */
    return g;
}

typedef struct Plant {
    DsSurvey sv;
    DsString *s;
    DsRig rig;
    int K; /* solver steps per 0.01 s sample */
} Plant;

static void plant_make(Plant *p, double mu_s, double mu_k)
{
    char err[512];
    if (ds_survey_builtin_wellb(&p->sv, &AL, err, sizeof err) != 0) exit(98);
    DsStringConfig c = ref_string_config(mu_s, mu_k);
    p->s = ds_string_create(&c, &p->sv, &AL, err, sizeof err);
    const DsTopDriveConfig td = {2900.0, 38000.0, 100000.0, 1.0};
    if (!p->s || ds_rig_init(&p->rig, p->s, &td, DS_CONTROL_PI, NULL, err, sizeof err) != 0) {
        fprintf(stderr, "plant: %s\n", err);
        exit(98);
    }
    p->K = (int)(0.01 / ds_string_dt(p->s) + 0.5);
}

static void plant_free(Plant *p)
{
    ds_string_free(p->s, &AL);
    ds_survey_free(&p->sv, &AL);
}

/* One 0.01 s sample: returns the measured (tau_m over the last step, omega_td) at its end. */
static void plant_sample(Plant *p, double *tau_m, double *omega)
{
    for (int k = 0; k < p->K; k++) ds_rig_step(&p->rig, 2.0 * PI, 0.0);
    *tau_m = p->rig.tau_m;
    *omega = p->rig.td.omega;
}

static DsObserver *make_observer(const DsSurvey *sv, double mu_s, double mu_k, DsObserverGains g)
{
    char err[512];
    DsStringConfig c = ref_string_config(mu_s, mu_k);
    DsObserver *o = ds_observer_create(&c, sv, &AL, 2900.0, mu_s, mu_k, &g, err, sizeof err);
    if (!o) {
        fprintf(stderr, "observer: %s\n", err);
        exit(98);
    }
    return o;
}

/* Feed one sample (held over it) to the observer. */
static void obs_sample(DsObserver *o, int K, double tau_m, double omega)
{
    for (int k = 0; k < K; k++) ds_observer_step(o, tau_m, omega);
}

/* One sample of the closed loop: the observer takes the last measurement (tau_m, omega) while
 * the plant moves on to the next. */
static void track(Plant *p, DsObserver *o, double *tau_m, double *omega)
{
    obs_sample(o, p->K, *tau_m, *omega);
    plant_sample(p, tau_m, omega);
}

static void test_no_friction(void)
{
    Plant p;
    plant_make(&p, 0.0, 0.0);
    double tm = 0.0, w = 0.0;
    for (int n = 0; n < 1000; n++) plant_sample(&p, &tm, &w); /* 10 s: plant spun up, twisted */
    DsObserverGains g = default_gains();
    g.l_s = g.l_k = 0.0;
    g.mu_min = 0.0;
    DsObserver *o = make_observer(&p.sv, 0.0, 0.0, g);
    double err_first = 0.0, err_last = 0.0;
    for (int n = 0; n < 6000; n++) {
        track(&p, o, &tm, &w);
        const double d = ds_string_summary(o->ob.s).omega_bit - ds_string_summary(p.s).omega_bit;
        if (n < 500) err_first += d * d;
        if (n >= 5500) err_last += d * d;
    }
    err_first = sqrt(err_first / 500.0);
    err_last = sqrt(err_last / 500.0);
    check(err_first > 0.5 && err_last < 0.01 * err_first,
          "no friction: bit-speed error of an observer started at rest on a running plant "
          "falls from %.3g rad/s (first 5 s) to %.3g rad/s (after 55 s), below 1%%",
          err_first, err_last);
    ds_observer_free(o, &AL);
    plant_free(&p);
}

/* RMS of a copy's bit-speed error against the plant's, and of the plant's bit speed [rpm]. */
typedef struct BitRms {
    double e2, s2;
    long n;
} BitRms;

static void bit_rms_add(BitRms *r, const DsString *plant, const DsString *copy)
{
    const double wb = ds_string_summary(plant).omega_bit;
    const double d = ds_string_summary(copy).omega_bit - wb;
    r->e2 += d * d;
    r->s2 += wb * wb;
    r->n++;
}

static void bit_rms_rpm(const BitRms *r, double *rms, double *sig)
{
    *rms = sqrt(r->e2 / r->n) * 30.0 / PI;
    *sig = sqrt(r->s2 / r->n) * 30.0 / PI;
}

static void test_tracking(void)
{
    Plant p;
    plant_make(&p, 0.34, 0.187);
    DsObserverGains g = default_gains();
    g.l_s = g.l_k = 0.0;
    DsObserver *o = make_observer(&p.sv, 0.34, 0.187, g);
    double tm = 0.0, w = 0.0, rms, sig;
    BitRms acc = {0.0, 0.0, 0};
    for (int n = 0; n < 6000; n++) {
        track(&p, o, &tm, &w);
        if (n >= 2000) bit_rms_add(&acc, p.s, o->ob.s);
    }
    bit_rms_rpm(&acc, &rms, &sig);
    check(rms < 20.0 && sig > 60.0,
          "true friction, noise-free: bit-speed RMS error %.2f rpm over 20-60 s (bit speed RMS "
          "%.1f rpm; bound 20 rpm)", rms, sig);
    check(o->mu_s_hat == 0.34 && o->mu_k_hat == 0.187,
          "l_s = l_k = 0 keeps the estimates at their initial values");
    ds_observer_free(o, &AL);
    plant_free(&p);
}

static void expect_error(const char *what, DsObserverGains g, double J, double mu_s_0,
                         double mu_k_0, const char *needle)
{
    char err[512] = "";
    DsSurvey sv;
    if (ds_survey_builtin_wellb(&sv, &AL, err, sizeof err) != 0) exit(98);
    DsStringConfig c = ref_string_config(mu_s_0, mu_k_0);
    DsObserver *o = ds_observer_create(&c, &sv, &AL, J, mu_s_0, mu_k_0, &g, err, sizeof err);
    check(o == NULL && strstr(err, needle) != NULL, "%s is refused: \"%s\"", what, err);
    ds_observer_free(o, &AL);
    ds_survey_free(&sv, &AL);
}

static void test_validation(void)
{
    DsObserverGains g = default_gains();
    g.p0 = -1.0;
    expect_error("p_0 < 0", g, 2900.0, 0.3, 0.2, "p_0 = -1 must be >= 0");
    g = default_gains();
    g.delta_s = 0.0;
    expect_error("delta_s = 0", g, 2900.0, 0.3, 0.2, "delta_s = 0 must be > 0");
    g = default_gains();
    g.tau_cost = NAN;
    expect_error("NaN costTimeConstant", g, 2900.0, 0.3, 0.2, "costTimeConstant = nan is not finite");
    g = default_gains();
    g.mu_min = 0.5;
    g.mu_max = 0.4;
    expect_error("muMin >= muMax", g, 2900.0, 0.3, 0.2, "muMin = 0.5 must be below muMax = 0.4");
    expect_error("mu_k_0 > mu_s_0", default_gains(), 2900.0, 0.2, 0.3,
                 "mu_k_0 = 0.3 must not exceed mu_s_0 = 0.2");
    expect_error("mu_s_0 above muMax", default_gains(), 2900.0, 3.0, 0.2,
                 "must lie in [muMin, muMax]");
    g = default_gains();
    g.p0 = 700.0;
    expect_error("p_0 beyond the explicit-coupling limit", g, 2900.0, 0.3, 0.2,
                 "explicit-coupling limit");
    expect_error("J_TD = 0", default_gains(), 0.0, 0.3, 0.2, "J_TD = 0 must be > 0");
    const double bad_fraction[3] = {0.0, 1.5, NAN};
    const char *bad_text[3] = {"twinCellFraction = 0 must be in (0, 1]",
                               "twinCellFraction = 1.5 must be in (0, 1]",
                               "twinCellFraction = nan must be in (0, 1]"};
    for (int k = 0; k < 3; k++) {
        g = default_gains();
        g.twin_fraction = bad_fraction[k];
        expect_error("twinCellFraction outside (0, 1]", g, 2900.0, 0.3, 0.2, bad_text[k]);
    }
}

/* Twins on a coarser grid (twin_fraction 0.4): three of them, stepped on their own grid in
 * the samples' time (the count of their steps is that of the observer's scaled by the grids'
 * steps per sample, exactly, at every sample end), fed the right inputs (the twin at
 * mu_s_hat, at the true friction, tracks the plant's bit speed as the observer does: an input
 * off by a sample or a wrong step count would not), and saved and restored with the rest. */
static void test_twin_grid(void)
{
    Plant p;
    plant_make(&p, 0.34, 0.187);
    DsObserverGains g = default_gains();
    g.l_k = 0.0;
    g.t_start = 1.0e6; /* the twins run, law (12) never moves mu_s */
    g.twin_fraction = 0.4;
    DsObserver *o = make_observer(&p.sv, 0.34, 0.187, g);
    const long nt = ds_string_steps_taken(o->tw_hi.s);
    check(o->tw_mid.s != NULL && ds_string_n_nodes(o->tw_hi.s) < ds_string_n_nodes(o->ob.s) &&
              o->per_sync_tw < o->per_sync && nt == 0,
          "twin_fraction 0.4: three twins of %d nodes (the observer %d), %ld / %ld solver steps "
          "per sample", ds_string_n_nodes(o->tw_hi.s), ds_string_n_nodes(o->ob.s),
          o->per_sync_tw, o->per_sync);
    double tm = 0.0, w = 0.0, rms, sig;
    BitRms acc = {0.0, 0.0, 0};
    int counts = 1;
    for (int n = 0; n < 6000; n++) {
        track(&p, o, &tm, &w);
        const long want = (long)(n + 1) * o->per_sync_tw;
        counts &= ds_string_steps_taken(o->tw_hi.s) == want &&
                  ds_string_steps_taken(o->tw_mid.s) == want &&
                  ds_string_steps_taken(o->tw_lo.s) == want;
        if (n >= 2000) bit_rms_add(&acc, p.s, o->tw_mid.s);
    }
    check(counts, "the twins end every sample on its end: %ld steps in 60 s",
          ds_string_steps_taken(o->tw_hi.s));
    bit_rms_rpm(&acc, &rms, &sig);
    check(rms < 20.0 && sig > 60.0,
          "the twin at mu_s_hat on the coarse grid, true friction: bit-speed RMS error %.2f rpm "
          "over 20-60 s (bit speed RMS %.1f rpm; bound 20 rpm)", rms, sig);
    check(o->mu_s_hat == 0.34, "t_start beyond the run keeps mu_s_hat");
    ds_observer_free(o, &AL);

    /* the state: adaptation on, a restore repeats the twins' costs and both laws */
    g.t_start = 1.0;
    g.tau_cost = 2.0;
    o = make_observer(&p.sv, 0.30, 0.187, g);
    for (int n = 0; n < 800; n++) track(&p, o, &tm, &w);
    void *buf = calloc(1, ds_observer_state_size(o));
    ds_observer_state_save(o, buf);
    double in_t[200], in_w[200], a_s[200], a_c[200];
    for (int n = 0; n < 200; n++) {
        in_t[n] = tm;
        in_w[n] = w;
        track(&p, o, &tm, &w);
        a_s[n] = o->mu_s_hat;
        a_c[n] = o->tw_mid.cost;
    }
    ds_observer_state_load(o, buf);
    int same = 1;
    for (int n = 0; n < 200; n++) {
        obs_sample(o, p.K, in_t[n], in_w[n]);
        same &= a_s[n] == o->mu_s_hat && a_c[n] == o->tw_mid.cost;
    }
    check(same && a_s[199] != 0.30,
          "coarse twins: the 2 s after a restore repeat bit for bit (mu_s_hat %.4f at 10 s)",
          a_s[199]);
    free(buf);
    ds_observer_free(o, &AL);
    plant_free(&p);
}

static void test_state_roundtrip(void)
{
    Plant p;
    plant_make(&p, 0.34, 0.187);
    DsObserverGains g = default_gains();
    g.t_start = 1.0;
    g.tau_cost = 2.0;
    DsObserver *o = make_observer(&p.sv, 0.30, 0.20, g);
    double tm = 0.0, w = 0.0;
    for (int n = 0; n < 800; n++) {
        track(&p, o, &tm, &w);
    }
    const size_t sz = ds_observer_state_size(o);
    void *buf = calloc(1, sz);
    ds_observer_state_save(o, buf);
    double in_t[200], in_w[200], a_s[200], a_k[200], a_b[200];
    for (int n = 0; n < 200; n++) {
        in_t[n] = tm;
        in_w[n] = w;
        track(&p, o, &tm, &w);
        a_s[n] = o->mu_s_hat;
        a_k[n] = o->mu_k_hat;
        a_b[n] = ds_string_summary(o->ob.s).omega_bit;
    }
    ds_observer_state_load(o, buf);
    int same = 1;
    for (int n = 0; n < 200; n++) {
        obs_sample(o, p.K, in_t[n], in_w[n]);
        same &= a_s[n] == o->mu_s_hat && a_k[n] == o->mu_k_hat &&
                a_b[n] == ds_string_summary(o->ob.s).omega_bit;
    }
    check(same, "state save/load: the 2 s after a restore repeat bit for bit (mu_s_hat %.4f, "
                "mu_k_hat %.4f at 10 s)", a_s[199], a_k[199]);
    check(a_s[199] != 0.30 && a_k[199] != 0.20, "both laws moved the estimates within 10 s");
    free(buf);
    ds_observer_free(o, &AL);
    plant_free(&p);
}

static void test_saturation(void)
{
    DsSurvey sv;
    char err[256];
    if (ds_survey_builtin_wellb(&sv, &AL, err, sizeof err) != 0) exit(98);
    DsObserverGains g = default_gains();
    g.l_k = 50.0; /* a large kinetic rate driven by a constant error */
    DsObserver *o = make_observer(&sv, 0.30, 0.20, g);
    const int K = (int)(0.01 / ds_observer_dt(o) + 0.5);
    int ok = 1;
    for (int n = 0; n < 3000; n++) {
        /* a motor torque far above the string's friction spins the observer up; the
         * measured speed stays at 0, so e > 0 drives mu_k_hat up */
        obs_sample(o, K, 60000.0, 0.0);
        ok &= o->mu_s_hat >= o->mu_k_hat + g.delta_s - 1e-15 && o->mu_k_hat <= g.mu_max &&
              o->mu_s_hat <= g.mu_max && isfinite(o->mu_s_hat);
    }
    check(ok && o->mu_k_hat > 0.5,
          "saturation: mu_s_hat >= mu_k_hat + delta_s at every sample while mu_k_hat is driven "
          "to %.3f", o->mu_k_hat);
    ds_observer_free(o, &AL);
    ds_survey_free(&sv, &AL);
}

/* The live start-up stage on a plant run from rest (case 1), at a short schedule (scan from
 * 40 s over 10 s) to keep the sanitizer run short: the states follow each other at the
 * planned times, the result is plausible (the 1.5% target at the FMU's schedule is
 * tests/test_observer_live.py's), a state saved mid-scan replays bit for bit, and the
 * schedule's limits are refused with the parameter's name. */
#define REPLAY 500
static void test_startup_stage(int quick)
{
    Plant p;
    plant_make(&p, 0.34, 0.187);
    DsObserver *o = make_observer(&p.sv, 0.30, 0.20, default_gains());
    DsStringConfig c = ref_string_config(0.30, 0.20);
    DsStartupConfig sc = ds_startup_defaults();
    sc.scan_start = 40.0;
    sc.scan_duration = 10.0;
    if (quick) {
        /* under valgrind (tests/c/memcheck.sh): the same code paths on a fifth of the copies
         * (the full grid runs under ASan, tests/c/run.sh) */
        sc.coarse_step = 0.02;
        sc.half_width = 0.01;
        sc.step = 0.0025;
    }
    char err[512];
    DsStartup *st = ds_startup_create(&sc, o, &c, &p.sv, &AL, err, sizeof err);
    if (!st) {
        fprintf(stderr, "startup: %s\n", err);
        exit(98);
    }
    double tm = 0.0, w = 0.0, t_scan = -1.0, t_done = -1.0;
    void *buf_o = calloc(1, ds_observer_state_size(o));
    void *buf_s = calloc(1, ds_startup_state_size(st));
    static double in_t[REPLAY], in_w[REPLAY], out_mu[REPLAY];
    const int from = 4500; /* 45 s: mid-scan */
    for (int n = 0; n < 6000; n++) {
        if (n == from) {
            ds_observer_state_save(o, buf_o);
            ds_startup_state_save(st, buf_s);
        }
        if (n >= from && n < from + REPLAY) {
            in_t[n - from] = tm;
            in_w[n - from] = w;
        }
        for (int k = 0; k < p.K; k++) {
            ds_observer_step(o, tm, w);
            ds_startup_step(st, o, tm, w);
        }
        const DsStartupResult r = ds_startup_result(st, o);
        if (n >= from && n < from + REPLAY) out_mu[n - from] = r.mu_s + 10.0 * r.status;
        if (r.status == DS_STARTUP_SCANNING && t_scan < 0.0) t_scan = (n + 1) * 0.01;
        if (r.status == DS_STARTUP_REFINED && t_done < 0.0) t_done = (n + 1) * 0.01;
        plant_sample(&p, &tm, &w);
    }
    const DsStartupResult r = ds_startup_result(st, o);
    check(t_scan > 39.99 && t_scan < 40.02 && t_done > 40.0 && t_done <= 50.0,
          "start-up stage: scanning from t = %.2f s, refined at t = %.2f s (scan 40 s + 10 s)",
          t_scan, t_done);
    check(r.status == DS_STARTUP_REFINED && fabs(r.mu_s / 0.34 - 1.0) < 0.05 && r.weight > 0.0,
          "start-up stage: mu_s %.4f for 0.34 (fit %.4f, weight %.2f, mu_k %.4f, SNR %.0f dB) "
          "within 5%% at this short schedule", r.mu_s, r.mu_s_fit, r.weight, r.mu_k, r.snr_db);
    ds_observer_state_load(o, buf_o);
    ds_startup_state_load(st, buf_s);
    int same = 1;
    for (int n = 0; n < REPLAY; n++) {
        for (int k = 0; k < p.K; k++) {
            ds_observer_step(o, in_t[n], in_w[n]);
            ds_startup_step(st, o, in_t[n], in_w[n]);
        }
        const DsStartupResult q = ds_startup_result(st, o);
        same &= out_mu[n] == q.mu_s + 10.0 * q.status;
    }
    check(same, "start-up stage: the 5 s after a state restored mid-scan (t = 45 s) repeat bit "
                "for bit, the end of the scan included");
    /* the schedule's limits */
    DsStartupConfig bad = sc;
    bad.window = 50.0;
    check(!ds_startup_create(&bad, o, &c, &p.sv, &AL, err, sizeof err) &&
              strstr(err, "startupWindow") && strstr(err, "startupScanStart"),
          "start-up stage: window beyond the scan start refused: %s", err);
    bad = sc;
    bad.scan_start = 40.005;
    check(!ds_startup_create(&bad, o, &c, &p.sv, &AL, err, sizeof err) &&
              strstr(err, "whole multiples"),
          "start-up stage: a scan start off the 0.01 s grid refused: %s", err);
    free(buf_o);
    free(buf_s);
    ds_startup_free(st, &AL);
    ds_observer_free(o, &AL);
    plant_free(&p);
}

/* test_observer [--quick]: --quick runs the start-up stage on a coarser grid */
int main(int argc, char **argv)
{
    const int quick = argc > 1 && strcmp(argv[1], "--quick") == 0;
    test_no_friction();
    test_tracking();
    test_validation();
    test_state_roundtrip();
    test_twin_grid();
    test_saturation();
    test_startup_stage(quick);
    printf("%d passed, %d failed\n", n_pass, n_fail);
    return n_fail > 100 ? 100 : n_fail;
}
