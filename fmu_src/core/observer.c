#include "observer.h"

#include <math.h>
#include <stdio.h>

int ds_observer_init(DsObserver *ob, DsString *string, double J_TD, double omega_c,
                     double mu_s_0, double mu_k_0, const DsObserverGains *g, char *err,
                     size_t errlen)
{
    const struct { const char *name; double v; double lo; int strict; } v[] = {
        {"J_TD", J_TD, 0.0, 1},       {"omega_c", omega_c, 0.0, 1}, {"mu_s_0", mu_s_0, 0.0, 0},
        {"mu_k_0", mu_k_0, 0.0, 0},   {"p_0", g->p0, 0.0, 0},       {"P_0", g->P0, 0.0, 0},
        {"p_alpha", g->p_alpha, 0.0, 0}, {"p_beta", g->p_beta, 0.0, 0}, {"P_1", g->P1, 0.0, 0},
        {"l_s", g->l_s, 0.0, 0},      {"l_k", g->l_k, 0.0, 0},
        {"eFilterTimeConstant", g->tau_e, 0.0, 0}, {"muMin", g->mu_min, 0.0, 0},
        {"muMax", g->mu_max, 0.0, 1}};
    for (size_t j = 0; j < sizeof v / sizeof v[0]; j++) {
        if (!isfinite(v[j].v)) {
            snprintf(err, errlen, "%s = %g is not finite", v[j].name, v[j].v);
            return -1;
        }
        if (v[j].strict ? !(v[j].v > v[j].lo) : v[j].v < v[j].lo) {
            snprintf(err, errlen, "%s = %g must be %s %g", v[j].name, v[j].v,
                     v[j].strict ? ">" : ">=", v[j].lo);
            return -1;
        }
    }
    if (g->mu_min >= g->mu_max) {
        snprintf(err, errlen, "muMin = %g must be below muMax = %g", g->mu_min, g->mu_max);
        return -1;
    }
    if (mu_k_0 > mu_s_0) {
        snprintf(err, errlen, "mu_k_0 = %g must not exceed mu_s_0 = %g", mu_k_0, mu_s_0);
        return -1;
    }
    const double dt = ds_string_dt(string);
    const double Z = ds_string_section(string, 0)->Z;
    /* explicit top drive with tau(t,0) held over two steps, plus the injection */
    const double limit = 4.0 * dt * Z + 2.0 * dt * g->p0 * J_TD;
    if (J_TD < limit || 2.0 * dt * g->p0 >= 1.0) {
        snprintf(err, errlen,
                 "J_TD = %g kg.m2 and p_0 = %g 1/s are beyond the explicit-coupling limit at "
                 "dt = %g s (need J_TD >= 4*dt*Z + 2*dt*p_0*J_TD and 2*dt*p_0 < 1); raise J_TD or "
                 "nCells, or lower p_0",
                 J_TD, g->p0, dt);
        return -1;
    }
    if (2.0 * dt * (g->p_alpha + g->p_beta) >= 1.0) {
        snprintf(err, errlen, "p_alpha + p_beta = %g 1/s is above the limit %g 1/s at dt = %g s",
                 g->p_alpha + g->p_beta, 0.5 / dt, dt);
        return -1;
    }
    ob->string = string;
    ob->g = *g;
    ob->J = J_TD;
    ob->omega_c = omega_c;
    ob->dt = dt;
    ob->coulomb = ds_string_coulomb_scale(string);
    ob->omega_hat = 0.0;
    ob->e = ob->e_filt = 0.0;
    ob->mu_s_hat = mu_s_0;
    ob->mu_k_hat = mu_k_0;
    ob->min_abs_prev = ob->min_abs = 0.0;
    ob->gate = 0;
    ds_string_set_friction(string, mu_s_0, mu_k_0);
    return 0;
}

static double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

void ds_observer_step(DsObserver *ob, double tau_m_meas, double omega_td_meas)
{
    const DsObserverGains *g = &ob->g;
    const double dt = ob->dt;
    const double e = ob->omega_hat - omega_td_meas;
    ob->e = e;
    ob->e_filt += g->tau_e > 0.0 ? (e - ob->e_filt) * (-expm1(-dt / g->tau_e)) : e - ob->e_filt;

    /* (8): omega_hat' = a_0*(beta_hat(t,0) - omega_hat) + tau_m/J_TD - p_0*e, a_0 = Z_1/J_TD,
     * i.e. (tau_m - tau_hat(t,0))/J_TD - p_0*e */
    ob->omega_hat += dt * ((tau_m_meas - ds_string_tau_top(ob->string)) / ob->J - g->p0 * e);

    const DsInjection inj = {-dt * g->p_alpha * e, -dt * g->p_beta * e, -g->P0 * e, -g->P1 * e};
    DsStepStats st;
    ds_string_step_stats(ob->string, ob->omega_hat, &inj, &st);
    ob->min_abs = st.min_abs_omega < ob->min_abs_prev ? st.min_abs_omega : ob->min_abs_prev;
    ob->min_abs_prev = st.min_abs_omega;
    ob->sw = st.static_weight / ob->coulomb;

    /* (12)-(13), switched on min_x |omega_hat| against omega_c; J_TD*p_0*e_f is the low-passed
     * surface-torque mismatch the injection compensates, and dividing by the Coulomb torque per
     * unit friction factor makes l_s and l_k rates [1/s] (docs/observer.md). */
    const double r = ob->J * (g->p0 > 0.0 ? g->p0 : 1.0) * ob->e_filt / ob->coulomb;
    if (ob->min_abs > ob->omega_c) {
        ob->gate = 1;
        ob->mu_k_hat += dt * g->l_k * r;
    } else if (st.static_weight > 0.0) {
        /* mu_s acts only where the static bound holds a node back (around breakaway) */
        ob->gate = 2;
        ob->mu_s_hat += dt * g->l_s * r * (st.static_weight / ob->coulomb);
    } else {
        ob->gate = 0;
    }
    ob->mu_k_hat = clamp(ob->mu_k_hat, g->mu_min, g->mu_max);
    ob->mu_s_hat = clamp(ob->mu_s_hat, g->mu_min, g->mu_max);
    if (ob->mu_s_hat < ob->mu_k_hat) ob->mu_s_hat = ob->mu_k_hat; /* saturation of the paper */
    ds_string_set_friction(ob->string, ob->mu_s_hat, ob->mu_k_hat);
}
