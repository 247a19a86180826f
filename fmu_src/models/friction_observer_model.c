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

typedef struct Model {
    ModelBase base;     /* first: model_create sets it */
    DsObserver *obs;
    DsStartup *startup; /* NULL: startupStage = false */
    const FmuEnv *env;  /* the host's, for the stage's events */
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

static void step(void *mp, const void *vp)
{
    Model *m = mp;
    const FrictionObserverVars *v = vp;
    ds_observer_step(m->obs, v->tau_m_meas, v->omega_td_meas);
    if (m->startup) {
        const DsStartupStatus before = ds_startup_result(m->startup, m->obs).status;
        ds_startup_step(m->startup, m->obs, v->tau_m_meas, v->omega_td_meas);
        log_startup(m, before);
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
}

/* dynamic state: the observer, then the start-up stage (when it runs) */
static size_t state_size(const void *mp)
{
    const Model *m = mp;
    return ds_observer_state_size(m->obs) + (m->startup ? ds_startup_state_size(m->startup) : 0);
}

static void state_save(const void *mp, void *buf)
{
    const Model *m = mp;
    ds_observer_state_save(m->obs, buf);
    if (m->startup)
        ds_startup_state_save(m->startup, (unsigned char *)buf + ds_observer_state_size(m->obs));
}

static void state_load(void *mp, const void *buf)
{
    Model *m = mp;
    ds_observer_state_load(m->obs, buf);
    if (m->startup)
        ds_startup_state_load(m->startup,
                              (const unsigned char *)buf + ds_observer_state_size(m->obs));
}

static void release(void *mp)
{
    Model *m = mp;
    ds_startup_free(m->startup, &m->base.al);
    ds_observer_free(m->obs, &m->base.al);
}

/* The string is checked with the initial guesses as its friction factors. */
MODEL_DEFINE(FrictionObserverVars, FRICTIONOBSERVER_TABLES, mu_s_0, mu_k_0, NULL)
