/* FrictionObserver.fmu: maps the variables of modelDescription/FrictionObserver.xml onto the
 * adaptive observer of the solver core (observer.h). No physics here, no FMI calls: the FMU
 * instance and the FMI layers do the rest. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "FrictionObserver_vars.h"
#include "model_common.h"
#include "observer.h"
#include "startup.h"

/* The range the estimates were calibrated in: the harness's 100 Hz loop, a Jacobi master (the
 * plant's outputs at t_k for the step from t_k). Gains, the start-up stage's schedule and the
 * accuracy tests (docs/observer.md) were all measured there. */
#define CALIBRATED_STEP MODEL_SYNC_STEP
/* A step within this share of it is the calibrated one (a master's t_(k+1) - t_k rounding).
 * Finer steps are outside the range too: at 0.005 s the static law's mu_s at 120 s moved by
 * -8.9% and the refined mu_s by +1.0% against 0.01 s (case 1, noise-free, Jacobi). */
#define STEP_TOLERANCE 1e-6
/* The start-up stage's SNR above which the inputs are taken as a simulated plant's, noise-free
 * [dB]: its estimate reads a smooth signal's curvature as noise (the noise-free harness run
 * gives 73 dB), rig data and the harness's noisy records lie at 10-40 dB. */
#define NOISE_FREE_SNR 60.0

/* What the observer watches of the master, besides the inputs' values (saved in the state). */
typedef struct Watch {
    double comm_end;    /* the last communication point, the model's time [s] */
    double omega_first; /* the first top-drive speed it was given [rad/s] */
    int have_first;
    int status;         /* FrictionObserver_EstimateStatus_* */
} Watch;
#define WATCH_SCALARS 4

typedef struct Model {
    ModelBase base;     /* first: model_create sets it */
    DsObserver *obs;
    DsStartup *startup; /* NULL: startupStage = false */
    const FmuEnv *env;  /* the host's, for the stage's events */
    double omega_c;     /* [rad/s], the start-up stage's "from rest" bound */
    Watch watch;
} Model;

static int build(void *mp, DsStringConfig *cfg, const void *vp, const FmuEnv *env, char *err,
                 size_t errlen)
{
    Model *m = mp;
    const FrictionObserverVars *v = vp;
    const DsObserverGains g = {
        .p0 = v->p_0,
        .P0 = v->P_0,
        .p_alpha = v->p_alpha,
        .p_beta = v->p_beta,
        .P1 = v->P_1,
        .kappa = v->kappa,
        .tau_nu = v->nuFilterTimeConstant,
        .tau_e = v->eFilterTimeConstant,
        .l_k = v->l_k,
        .l_s = v->l_s,
        .delta_s = v->delta_s,
        .tau_cost = v->costTimeConstant,
        .t_start = v->adaptStart,
        .gate_delay = v->gateDelay,
        .mu_min = v->muMin,
        .mu_max = v->muMax,
        .twin_fraction = v->twinCellFraction,
    };
    /* gains first: their messages name the observer's own parameters */
    if (ds_observer_check(v->J_TD, v->omega_c, v->mu_s_0, v->mu_k_0, &g, err, errlen) != 0)
        return -1;
    if (ds_string_check(cfg, NULL, err, errlen) != 0) return -1;
    if (model_load_survey(&m->base.survey, v->surveyFile, env, &m->base.al, err, errlen) != 0)
        return -1;
    m->obs = ds_observer_create(cfg, &m->base.survey, &m->base.al, v->J_TD, v->mu_s_0, v->mu_k_0,
                                &g, err, errlen);
    if (!m->obs) return -1;
    m->env = env;
    m->omega_c = v->omega_c;
    if (v->startupStage) {
        DsStartupConfig sc = ds_startup_defaults();
        sc.window = v->startupWindow;
        sc.scan_start = v->startupScanStart;
        sc.scan_duration = v->startupScanDuration;
        sc.ratio_max = v->startupRatioMax;
        sc.sample = MODEL_SYNC_STEP;
        m->startup =
            ds_startup_create(&sc, m->obs, cfg, &m->base.survey, &m->base.al, err, errlen);
        if (!m->startup) return -1;
    }
    model_log_grid(m->obs->ob.s, env);
    env->log(env, FMU_LOG_OK, "logEvents",
             "observer: Coulomb torque per unit friction factor %.6g N.m; twins at mu_s_hat "
             "+- %g %s, %s (%d nodes, %ld solver steps per 0.01 s; the observer %d, %ld)",
             m->obs->coulomb, g.delta_s, g.l_s > 0.0 ? "(adaptation of mu_s on)" : "(not run: l_s = 0)",
             m->obs->tw_mid.s ? "three on a coarser grid" : "two on the observer's grid",
             ds_string_n_nodes(m->obs->tw_hi.s), m->obs->per_sync_tw,
             ds_string_n_nodes(m->obs->ob.s), m->obs->per_sync);
    return 0;
}

static double solver_step(const void *mp) { return ds_observer_dt(((const Model *)mp)->obs); }

static void log_startup(const Model *m, DsStartupStatus before)
{
    const DsStartupResult r = ds_startup_result(m->startup, m->obs);
    if (r.status == before) return;
    const double t = ds_observer_time(m->obs);
    if (r.status == DS_STARTUP_SCANNING)
        m->env->log(m->env, FMU_LOG_OK, "logEvents",
                    "start-up stage: scanning mu_s from t = %g s at mu_k = %.5g (SNR %.1f dB)",
                    t, r.mu_k, r.snr_db);
    else if (r.status == DS_STARTUP_REFINED)
        m->env->log(m->env, FMU_LOG_OK, "logEvents",
                    "start-up stage at t = %g s: mu_s %.5g (fit %.5g, weight %.2f)", t, r.mu_s,
                    r.mu_s_fit, r.weight);
    else if (r.status == DS_STARTUP_NOT_APPLICABLE)
        m->env->log(m->env, FMU_LOG_OK, "logEvents",
                    "start-up stage at t = %g s: not applicable (SNR %.1f dB, weight %.2f; not "
                    "from rest, too noisy or no fit): mu_s_hat stays the static law's",
                    t, r.snr_db, r.weight);
}

/* The first departure from the calibrated range: kept, and said once. */
static int leave_range(Model *m, int status)
{
    if (m->watch.status != FrictionObserver_EstimateStatus_ok) return 0;
    m->watch.status = status;
    return 1;
}

/* At the start of each communication step (FmuModel.interval): its length, from the end of
 * the last one to this one's end; the first inputs of the run. */
static void interval(void *mp, const void *vp, double steps)
{
    Model *m = mp;
    const FrictionObserverVars *v = vp;
    const double end = ds_observer_time(m->obs) + steps * ds_observer_dt(m->obs);
    const double h = end - m->watch.comm_end;
    if (!m->watch.have_first) {
        m->watch.omega_first = v->omega_td_meas;
        m->watch.have_first = 1;
    }
    if (fabs(h - CALIBRATED_STEP) > CALIBRATED_STEP * STEP_TOLERANCE &&
        leave_range(m, FrictionObserver_EstimateStatus_stepOutsideCalibratedRange))
        m->env->log(m->env, FMU_LOG_WARNING, "logStatusWarning",
                    "communication step %g s at t = %g s is %s than the %g s the observer's "
                    "estimates were calibrated for (calibrated range: communication steps of "
                    "%g s, inputs at 100 Hz): mu_s_hat, mu_k_hat, mu_s_law and the start-up "
                    "stage are outside their calibrated range for the rest of the run "
                    "(estimateStatus = stepOutsideCalibratedRange); step at %g s",
                    h, m->watch.comm_end, h > CALIBRATED_STEP ? "coarser" : "finer",
                    CALIBRATED_STEP, CALIBRATED_STEP, CALIBRATED_STEP);
    if (end > m->watch.comm_end) m->watch.comm_end = end;
}

/* When the start-up stage has measured the inputs' noise (it leaves `waiting`): a noise-free
 * run from rest that a Jacobi master feeds starts at the plant's speed 0 exactly; one step
 * fresher inputs (a Gauss-Seidel master stepping the plant first) start above it. Noisy
 * inputs carry no such mark: the order is then not judged. */
static void check_order(Model *m, DsStartupStatus before)
{
    const DsStartupResult r = ds_startup_result(m->startup, m->obs);
    if (before != DS_STARTUP_WAITING || r.status == DS_STARTUP_WAITING) return;
    const double w0 = m->watch.omega_first;
    if (r.snr_db >= NOISE_FREE_SNR && w0 != 0.0 && fabs(w0) <= m->omega_c &&
        leave_range(m, FrictionObserver_EstimateStatus_inputOrderOutsideCalibration))
        m->env->log(m->env, FMU_LOG_WARNING, "logStatusWarning",
                    "the run starts from rest with noise-free inputs (SNR %.0f dB) but its first "
                    "top-drive speed is %g rad/s, not the plant's 0: the inputs come one "
                    "communication step fresher than in the calibration (a Gauss-Seidel master "
                    "stepping the plant first; calibrated range: a Jacobi master, the plant's "
                    "outputs at t_k for the step from t_k). mu_k_hat and mu_s_law are outside "
                    "their calibrated range (estimateStatus = inputOrderOutsideCalibration)",
                    r.snr_db, w0);
}

static void step(void *mp, const void *vp)
{
    Model *m = mp;
    const FrictionObserverVars *v = vp;
    ds_observer_step(m->obs, v->tau_m_meas, v->omega_td_meas);
    if (m->startup) {
        const DsStartupStatus before = ds_startup_result(m->startup, m->obs).status;
        ds_startup_step(m->startup, m->obs, v->tau_m_meas, v->omega_td_meas);
        log_startup(m, before);
        check_order(m, before);
    }
}

static void outputs(const void *mp, void *vp, const unsigned char *wanted)
{
    const Model *m = mp;
    FrictionObserverVars *v = vp;
    const DsObserver *o = m->obs;
    const DsString *s = o->ob.s;
    v->mu_s_law = o->mu_s_hat;
    v->mu_s_hat = o->mu_s_hat;
    v->mu_k_hat = o->mu_k_hat;
    v->startup = DS_STARTUP_OFF;
    v->startupMuK = v->startupMuSFit = v->startupWeight = v->startupSnr = 0.0;
    if (m->startup) {
        const DsStartupResult r = ds_startup_result(m->startup, o);
        v->mu_s_hat = r.mu_s;
        v->startup = r.status;
        v->startupMuK = r.mu_k;
        v->startupMuSFit = r.mu_s_fit;
        v->startupWeight = r.weight;
        v->startupSnr = r.snr_db;
    }
    v->omega_bit_hat = ds_string_omega_bit(s);
    /* the pass over the whole string, only when read (fmu_model.h) */
    MODEL_STRING_SUMMARY(s, wanted, FrictionObserverVars, v, min_omega_hat, stuck_fraction_hat);
    v->tau_surface_hat = o->ob.tau_hat;
    v->omega_td_hat = o->ob.omega_hat;
    v->e = o->ob.e;
    v->e_filt = o->ob.e_filt;
    v->gate = (double)o->gate;
    v->cost = o->ob.cost;
    v->newtonStep = o->newton;
    model_grid_facts(s, &v->solverStep, &v->nNodes, &v->stringLengthModel, &v->travelTime);
    v->coulombScale = o->coulomb;
    v->estimateStatus = m->watch.status;
}

/* dynamic state: the watch, the observer, then the start-up stage (when it runs) */
static size_t state_size(const void *mp)
{
    const Model *m = mp;
    return WATCH_SCALARS * sizeof(double) + ds_observer_state_size(m->obs) +
           (m->startup ? ds_startup_state_size(m->startup) : 0);
}

static void state_save(const void *mp, void *buf)
{
    const Model *m = mp;
    const Watch *w = &m->watch;
    const double head[WATCH_SCALARS] = {w->comm_end, w->omega_first, (double)w->have_first,
                                        (double)w->status};
    unsigned char *p = buf;
    memcpy(p, head, sizeof head);
    p += sizeof head;
    ds_observer_state_save(m->obs, p);
    if (m->startup) ds_startup_state_save(m->startup, p + ds_observer_state_size(m->obs));
}

static void state_load(void *mp, const void *buf)
{
    Model *m = mp;
    double head[WATCH_SCALARS];
    const unsigned char *p = buf;
    memcpy(head, p, sizeof head);
    p += sizeof head;
    m->watch.comm_end = head[0];
    m->watch.omega_first = head[1];
    m->watch.have_first = head[2] != 0.0;
    /* a status out of the items' range (a blob not written here) reads as a departure */
    m->watch.status = head[3] >= 0.0 &&
                              head[3] <= FrictionObserver_EstimateStatus_inputOrderOutsideCalibration
                          ? (int)head[3]
                          : FrictionObserver_EstimateStatus_stepOutsideCalibratedRange;
    ds_observer_state_load(m->obs, p);
    if (m->startup) ds_startup_state_load(m->startup, p + ds_observer_state_size(m->obs));
}

static void release(void *mp)
{
    Model *m = mp;
    ds_startup_free(m->startup, &m->base.al);
    ds_observer_free(m->obs, &m->base.al);
}

/* The string is checked with the initial guesses as its friction factors. */
MODEL_DEFINE(FrictionObserverVars, FRICTIONOBSERVER_TABLES, mu_s_0, mu_k_0, interval)
