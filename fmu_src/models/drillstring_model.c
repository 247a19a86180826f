/* DrillString.fmu: maps the variables of modelDescription/DrillString.xml onto the solver
 * core (string + top drive). No physics here, no FMI calls: the FMU instance and the FMI layers do the rest. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "DrillString_vars.h"
#include "model_common.h"
#include "rig.h"

#define N_PROBES 3

typedef struct Model {
    ModelBase base; /* first: model_create sets it */
    DsString *string;
    DsRig rig;
    int probe_node[N_PROBES];
} Model;

static int build(void *mp, DsStringConfig *cfg, const void *vp, const FmuEnv *env, char *err,
                 size_t errlen)
{
    Model *m = mp;
    const DrillStringVars *v = vp;
    if (model_load_survey(&m->base.survey, v->surveyFile, env, &m->base.al, err, errlen) != 0)
        return -1;
    m->string = ds_string_create(cfg, &m->base.survey, &m->base.al, err, errlen);
    if (!m->string) return -1;
    const DsTopDriveConfig td = {v->J_TD, v->kp, v->ki, v->setpointTimeConstant};
    const DsMitigationConfig mit = {v->zTorqueImpedance, v->zTorqueCutoff,
                                    v->softTorqueImpedance, v->softTorqueFrequency,
                                    v->softTorqueDamping};
    if (ds_rig_init(&m->rig, m->string, &td, (DsControlMode)v->controlMode, &mit, err,
                    errlen) != 0)
        return -1;
    const double fractions[N_PROBES] = {v->probe_1_fraction, v->probe_2_fraction,
                                        v->probe_3_fraction};
    for (int k = 0; k < N_PROBES; k++)
        m->probe_node[k] = ds_string_node_at_md(m->string, fractions[k] * v->bitDepth);
    model_log_grid(m->string, env);
    return 0;
}

static double solver_step(const void *mp) { return ds_string_dt(((const Model *)mp)->string); }

static void step(void *mp, const void *vp)
{
    Model *m = mp;
    const DrillStringVars *v = vp;
    ds_string_set_bit_torque(m->string, v->tau_bit);
    ds_rig_step(&m->rig, v->omega_sp, v->tau_m_in);
}

/* controlMode = speedInput: omega_td_in is the speed at the end of the communication step,
 * reached linearly from the top drive's speed at its start (modelDescription/DrillString.xml,
 * omega_td_in) */
static void interval(void *mp, const void *vp, double steps)
{
    Model *m = mp;
    const DrillStringVars *v = vp;
    if (m->rig.mode == DS_CONTROL_SPEED_INPUT) ds_rig_speed_target(&m->rig, v->omega_td_in, steps);
}

static void outputs(const void *mp, void *vp, const unsigned char *wanted)
{
    const Model *m = mp;
    DrillStringVars *v = vp;
    const DsString *s = m->string;
    v->omega_td = m->rig.td.omega;
    v->tau_m = m->rig.tau_m;
    v->tau_surface = ds_string_tau_top(s);
    v->omega_bit = ds_string_omega_bit(s);
    /* the passes over the whole string, only when read (fmu_model.h) */
    MODEL_STRING_SUMMARY(s, wanted, DrillStringVars, v, min_omega, stuck_fraction);
    if (FMU_OUTPUT_WANTED(wanted, DrillStringVars, energy))
        v->energy =
            ds_string_energy(s) + 0.5 * m->rig.td.cfg.J * m->rig.td.omega * m->rig.td.omega;
    double *const p_omega[N_PROBES] = {&v->probe_1_omega, &v->probe_2_omega, &v->probe_3_omega};
    double *const p_tau[N_PROBES] = {&v->probe_1_tau, &v->probe_2_tau, &v->probe_3_tau};
    double *const p_md[N_PROBES] = {&v->probe_1_md, &v->probe_2_md, &v->probe_3_md};
    for (int k = 0; k < N_PROBES; k++) {
        *p_omega[k] = ds_string_node_omega(s, m->probe_node[k]);
        *p_tau[k] = ds_string_node_tau(s, m->probe_node[k]);
        *p_md[k] = ds_string_node_md(s, m->probe_node[k]);
    }
    model_grid_facts(s, &v->solverStep, &v->nNodes, &v->stringLengthModel, &v->travelTime);
    v->controlStage = (double)m->rig.stage;
    v->stageSwitches = (double)m->rig.switches;
    v->pipeImpedance = m->rig.zeta_top;
    v->torsionalModeFrequency = m->rig.mode_freq;
}

/* dynamic state: string invariants + the rig's (top drive, last motor torque, the feedback
 * filters and the switching stage) */
static size_t state_size(const void *mp)
{
    return ds_string_state_size(((const Model *)mp)->string) + ds_rig_state_size();
}

static void state_save(const void *mp, void *buf)
{
    const Model *m = mp;
    unsigned char *p = buf;
    ds_string_state_save(m->string, p);
    ds_rig_state_save(&m->rig, p + ds_string_state_size(m->string));
}

static void state_load(void *mp, const void *buf)
{
    Model *m = mp;
    const unsigned char *p = buf;
    ds_string_state_load(m->string, p);
    ds_rig_state_load(&m->rig, p + ds_string_state_size(m->string));
}

static void release(void *mp)
{
    Model *m = mp;
    ds_string_free(m->string, &m->base.al);
}

MODEL_DEFINE(DrillStringVars, DRILLSTRING_TABLES, mu_s, mu_k, interval)
