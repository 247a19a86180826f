#include "observer.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* ---------------------------------------------------------------- validation */

int ds_observer_check(double J_TD, double omega_c, double mu_s_0, double mu_k_0,
                      const DsObserverGains *g, char *err, size_t errlen)
{
    const struct { const char *name; double v; int strict; } v[] = {
        {"J_TD", J_TD, 1},
        {"omega_c", omega_c, 1},
        {"mu_s_0", mu_s_0, 0},
        {"mu_k_0", mu_k_0, 0},
        {"p_0", g->p0, 0},
        {"P_0", g->P0, 0},
        {"p_alpha", g->p_alpha, 0},
        {"p_beta", g->p_beta, 0},
        {"P_1", g->P1, 0},
        {"kappa", g->kappa, 0},
        {"nuFilterTimeConstant", g->tau_nu, 0},
        {"eFilterTimeConstant", g->tau_e, 0},
        {"l_k", g->l_k, 0},
        {"l_s", g->l_s, 0},
        {"delta_s", g->delta_s, 1},
        {"costTimeConstant", g->tau_cost, 1},
        {"adaptStart", g->t_start, 0},
        {"gateDelay", g->gate_delay, 0},
        {"muMin", g->mu_min, 0},
        {"muMax", g->mu_max, 1},
    };
    for (size_t j = 0; j < sizeof v / sizeof v[0]; j++) {
        if (!isfinite(v[j].v)) {
            snprintf(err, errlen, "%s = %g is not finite", v[j].name, v[j].v);
            return -1;
        }
        if (v[j].strict ? !(v[j].v > 0.0) : v[j].v < 0.0) {
            snprintf(err, errlen, "%s = %g must be %s 0", v[j].name, v[j].v,
                     v[j].strict ? ">" : ">=");
            return -1;
        }
    }
    if (!(g->twin_fraction > 0.0 && g->twin_fraction <= 1.0)) {
        snprintf(err, errlen, "twinCellFraction = %g must be in (0, 1]", g->twin_fraction);
        return -1;
    }
    if (g->mu_min >= g->mu_max) {
        snprintf(err, errlen, "muMin = %g must be below muMax = %g", g->mu_min, g->mu_max);
        return -1;
    }
    if (mu_k_0 > mu_s_0) {
        snprintf(err, errlen, "mu_k_0 = %g must not exceed mu_s_0 = %g", mu_k_0, mu_s_0);
        return -1;
    }
    if (mu_k_0 < g->mu_min || mu_s_0 > g->mu_max) {
        snprintf(err, errlen,
                 "initial guesses mu_k_0 = %g, mu_s_0 = %g must lie in [muMin, muMax] = [%g, %g]",
                 mu_k_0, mu_s_0, g->mu_min, g->mu_max);
        return -1;
    }
    if (g->delta_s >= 0.5 * (g->mu_max - g->mu_min)) {
        snprintf(err, errlen, "delta_s = %g must be below half of muMax - muMin = %g", g->delta_s,
                 0.5 * (g->mu_max - g->mu_min));
        return -1;
    }
    return 0;
}

/* ---------------------------------------------------------------- construction */

static void copy_reset(DsObsCopy *c)
{
    c->omega_hat = c->tau_hat = 0.0;
    c->e = c->e_filt = c->nu_filt = 0.0;
    c->band_prev = c->band = 1; /* from rest: the whole string in the band */
    c->cost = 0.0;
}

static double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* The saturation of the paper, mu_s_hat >= mu_k_hat, with room for the lower twin when the
 * twins run (l_s > 0). */
static void saturate(DsObserver *o)
{
    const DsObserverGains *g = &o->g;
    const double gap = g->l_s > 0.0 ? g->delta_s : 0.0;
    o->mu_k_hat = clamp(o->mu_k_hat, g->mu_min, g->mu_max - gap);
    o->mu_s_hat = clamp(o->mu_s_hat, o->mu_k_hat + gap, g->mu_max);
}

static void set_friction(DsObserver *o)
{
    const double ms = o->mu_s_hat, mk = o->mu_k_hat, d = o->g.delta_s;
    ds_string_set_friction(o->ob.s, ms, mk);
    ds_string_set_friction(o->tw_hi.s, ms + d, mk);
    ds_string_set_friction(o->tw_lo.s, ms - d, mk);
    if (o->tw_mid.s) ds_string_set_friction(o->tw_mid.s, ms, mk);
}

/* The explicit couplings' limits at one copy's solver step (named for the twins' grid). */
static int check_step(const DsObsCopy *c, double J_TD, double Z, const DsObserverGains *g,
                      const char *grid, char *err, size_t errlen)
{
    const double dt = c->dt;
    /* (8) is stepped explicitly with tau_hat(t,0) held over the two steps between top-node
     * updates (as the plant's top drive), plus the p_0 term. */
    if (J_TD < 4.0 * dt * Z + 2.0 * dt * g->p0 * J_TD || 2.0 * dt * g->p0 >= 1.0) {
        snprintf(err, errlen,
                 "J_TD = %g kg.m2 and p_0 = %g 1/s are beyond the explicit-coupling limit at "
                 "dt = %g s%s (need J_TD >= 4*dt*Z + 2*dt*p_0*J_TD and 2*dt*p_0 < 1); raise J_TD "
                 "or %s, or lower p_0",
                 J_TD, g->p0, dt, grid, grid[0] ? "twinCellFraction" : "nCells");
        return -1;
    }
    if (2.0 * dt * (g->p_alpha + g->p_beta) >= 1.0) {
        snprintf(err, errlen, "p_alpha + p_beta = %g 1/s must be below %g 1/s at dt = %g s%s",
                 g->p_alpha + g->p_beta, 0.5 / dt, dt, grid);
        return -1;
    }
    return 0;
}

static void copy_constants(DsObsCopy *c, const DsObserverGains *g)
{
    const double dt = c->dt = ds_string_dt(c->s);
    c->c_nu = g->tau_nu > 0.0 ? -expm1(-dt / g->tau_nu) : 1.0;
    c->c_e = g->tau_e > 0.0 ? -expm1(-dt / g->tau_e) : 1.0;
    c->c_cost = -expm1(-dt / g->tau_cost);
}

static long steps_per_sync(const DsStringConfig *c, double dt)
{
    return (long)floor(c->sync_step / dt + 0.5);
}

DsObserver *ds_observer_create(const DsStringConfig *cfg, const DsSurvey *survey,
                               const DsAllocator *al, double J_TD, double mu_s_0, double mu_k_0,
                               const DsObserverGains *g, char *err, size_t errlen)
{
    if (ds_observer_check(J_TD, cfg->omega_c, mu_s_0, mu_k_0, g, err, errlen) != 0) return NULL;
    DsStringConfig c = *cfg;
    c.mu_s = mu_s_0;
    c.mu_k = mu_k_0;
    DsObserver *o = al->calloc_fn(1, sizeof(DsObserver));
    if (!o) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    DsStringConfig ct = c;
    const double tw = floor(g->twin_fraction * cfg->n_cells + 0.5);
    ct.n_cells = tw < DS_OBSERVER_MIN_TWIN_CELLS ? DS_OBSERVER_MIN_TWIN_CELLS : (int)tw;
    const int coarse = ct.n_cells < cfg->n_cells;
    DsObsCopy *copies[4] = {&o->ob, &o->tw_hi, &o->tw_lo, &o->tw_mid};
    const int n_copies = coarse ? 4 : 3;
    for (int k = 0; k < n_copies; k++) {
        copies[k]->s = ds_string_create(k == 0 ? &c : &ct, survey, al, err, errlen);
        if (!copies[k]->s) {
            ds_observer_free(o, al);
            return NULL;
        }
        copy_constants(copies[k], g);
    }
    const double Z = ds_string_section(o->ob.s, 0)->Z;
    if (check_step(&o->ob, J_TD, Z, g, "", err, errlen) != 0 ||
        (coarse && check_step(&o->tw_hi, J_TD, Z, g, " (the twins' grid)", err, errlen) != 0)) {
        ds_observer_free(o, al);
        return NULL;
    }
    o->g = *g;
    o->J = J_TD;
    o->omega_c = cfg->omega_c;
    o->Z = Z;
    o->coulomb = ds_string_coulomb_scale(o->ob.s);
    o->per_sync = steps_per_sync(cfg, o->ob.dt);
    o->per_sync_tw = steps_per_sync(cfg, o->tw_hi.dt);
    for (int k = 0; k < n_copies; k++) copy_reset(copies[k]);
    o->steps = 0;
    o->t_band = 0.0;
    o->newton = 0.0;
    o->mu_s_hat = mu_s_0;
    o->mu_k_hat = mu_k_0;
    o->gate = 2;
    saturate(o);
    set_friction(o);
    return o;
}

void ds_observer_free(DsObserver *o, const DsAllocator *al)
{
    if (!o) return;
    ds_string_free(o->ob.s, al);
    ds_string_free(o->tw_hi.s, al);
    ds_string_free(o->tw_lo.s, al);
    ds_string_free(o->tw_mid.s, al);
    al->free_fn(o);
}

void ds_observer_set_estimates(DsObserver *o, double mu_s_hat, double mu_k_hat)
{
    o->mu_s_hat = mu_s_hat;
    o->mu_k_hat = mu_k_hat;
    saturate(o);
    set_friction(o);
}

double ds_observer_dt(const DsObserver *o) { return o->ob.dt; }
double ds_observer_time(const DsObserver *o) { return (double)o->steps * o->ob.dt; }

/* ---------------------------------------------------------------- stepping */

/* One step of one copy: the top drive (8) with its injection, the string (9)-(10) with its
 * boundary injections, the filters. */
static void copy_step(const DsObserver *o, DsObsCopy *c, double tau_m, double omega_meas,
                      int track_band)
{
    const DsObserverGains *g = &o->g;
    const double dt = c->dt;
    const double e = c->omega_hat - omega_meas;
    c->e = e;
    c->e_filt += (e - c->e_filt) * c->c_e;
    c->nu_filt += (tau_m - c->tau_hat - c->nu_filt) * c->c_nu;
    c->cost += (c->e_filt * c->e_filt - c->cost) * c->c_cost;

    /* (8): omega_hat' = a_0*(beta_hat(t,0) - omega_hat) + tau_m/J_TD - p_0*e with a_0 = Z_1/J_TD,
     * i.e. (tau_m - tau_hat(t,0))/J_TD - p_0*e */
    c->omega_hat += dt * ((tau_m - c->tau_hat) / o->J - g->p0 * e);

    const double top = -g->P0 * e + g->kappa * (c->nu_filt / o->Z - c->e_filt);
    const DsInjection inj = {-dt * g->p_alpha * e, -dt * g->p_beta * e, top, -g->P1 * e};
    const long n_new = ds_string_steps_taken(c->s) + 1;
    if (track_band) {
        const int band_now = ds_string_step_flags(c->s, c->omega_hat, &inj, DS_STEP_IN_BAND) != 0;
        c->band = band_now || c->band_prev;
        c->band_prev = band_now;
    } else {
        /* the twins only need their fit: the plant's vectorised step, same arithmetic */
        ds_string_step(c->s, c->omega_hat, &inj);
    }
    if ((n_new & 1) == 0) /* the top node was updated: Z_1*(omega_hat - beta_hat(t,0)) */
        c->tau_hat = o->Z * (c->omega_hat - ds_string_beta_top(c->s));
}

void ds_observer_step(DsObserver *o, double tau_m_meas, double omega_td_meas)
{
    const DsObserverGains *g = &o->g;
    const double dt = o->ob.dt;
    const int twins = g->l_s > 0.0;

    copy_step(o, &o->ob, tau_m_meas, omega_td_meas, 1);
    o->steps++;
    if (twins && !o->tw_mid.s) {
        copy_step(o, &o->tw_hi, tau_m_meas, omega_td_meas, 0);
        copy_step(o, &o->tw_lo, tau_m_meas, omega_td_meas, 0);
    } else if (twins) {
        /* the twins' grid: each twin step k ends at k/per_sync_tw sync steps, taken in the
         * observer's step that reaches it (the same sample, so the same held inputs) */
        /* in long long: long is 32 bits on Windows, and the products pass 2^31 within days */
        while ((long long)(ds_string_steps_taken(o->tw_hi.s) + 1) * o->per_sync <=
               (long long)o->steps * o->per_sync_tw) {
            copy_step(o, &o->tw_hi, tau_m_meas, omega_td_meas, 0);
            copy_step(o, &o->tw_mid, tau_m_meas, omega_td_meas, 0);
            copy_step(o, &o->tw_lo, tau_m_meas, omega_td_meas, 0);
        }
    }
    const double t = (double)o->steps * dt;
    /* band covers the nodes of the last two steps, i.e. the whole string */
    if (o->ob.band) o->t_band = t;
    o->gate = t - o->t_band <= g->gate_delay ? 2 : 1;

    if (o->gate == 1) {
        /* (13): J_TD*p_0*e_f is the low-passed surface-torque mismatch; over C it is the
         * kinetic friction error in steady rotation. */
        o->mu_k_hat += dt * g->l_k * o->J * g->p0 * o->ob.e_filt / o->coulomb;
    } else if (twins) {
        /* (12): Newton step on the mean of e_f^2 from the twins at mu_s_hat +- delta_s. A
         * too-low mu_s_hat lets the observer's string break free early: the lower twin fits
         * worse than the upper one and mu_s_hat grows. */
        const double jh = o->tw_hi.cost, jl = o->tw_lo.cost;
        const double j0 = o->tw_mid.s ? o->tw_mid.cost : o->ob.cost;
        const double d = g->delta_s, curv = jh - 2.0 * j0 + jl;
        if (curv > 0.0) o->newton = -0.5 * d * (jh - jl) / curv;
        else o->newton = jh < jl ? d : (jh > jl ? -d : 0.0);
        if (t > g->t_start) o->mu_s_hat += dt * g->l_s * clamp(o->newton, -d, d);
    }
    saturate(o);
    set_friction(o);
}

/* ---------------------------------------------------------------- state */

#define COPY_SCALARS 8
#define OBS_SCALARS 8

static size_t copy_bytes(const DsObsCopy *c)
{
    return c->s ? ds_string_state_size(c->s) + COPY_SCALARS * sizeof(double) : 0;
}

size_t ds_observer_state_size(const DsObserver *o)
{
    return copy_bytes(&o->ob) + copy_bytes(&o->tw_hi) + copy_bytes(&o->tw_lo) +
           copy_bytes(&o->tw_mid) + OBS_SCALARS * sizeof(double);
}

/* The band flags are stored as the smallest |omega| they stand for (0 in the band, infinity
 * outside), so that a state saved when they were minima loads the same: in the band when at most
 * omega_c. */
static double band_as_min(int band) { return band ? 0.0 : INFINITY; }

static unsigned char *save_copy(const DsObsCopy *c, unsigned char *p)
{
    if (!c->s) return p;
    ds_string_state_save(c->s, p);
    p += ds_string_state_size(c->s);
    const double v[COPY_SCALARS] = {c->omega_hat, c->tau_hat,
                                    c->e,         c->e_filt,
                                    c->nu_filt,   band_as_min(c->band_prev),
                                    band_as_min(c->band), c->cost};
    memcpy(p, v, sizeof v);
    return p + sizeof v;
}

static const unsigned char *load_copy(DsObsCopy *c, double omega_c, const unsigned char *p)
{
    if (!c->s) return p;
    ds_string_state_load(c->s, p);
    p += ds_string_state_size(c->s);
    double v[COPY_SCALARS];
    memcpy(v, p, sizeof v);
    c->omega_hat = v[0];
    c->tau_hat = v[1];
    c->e = v[2];
    c->e_filt = v[3];
    c->nu_filt = v[4];
    c->band_prev = v[5] <= omega_c;
    c->band = v[6] <= omega_c;
    c->cost = v[7];
    return p + sizeof v;
}

void ds_observer_state_save(const DsObserver *o, void *buf)
{
    unsigned char *p = buf;
    p = save_copy(&o->ob, p);
    p = save_copy(&o->tw_hi, p);
    p = save_copy(&o->tw_lo, p);
    p = save_copy(&o->tw_mid, p);
    const double v[OBS_SCALARS] = {(double)o->steps, o->t_band,   o->newton,      o->mu_s_hat,
                                   o->mu_k_hat,      (double)o->gate, 0.0, 0.0};
    memcpy(p, v, sizeof v);
}

void ds_observer_state_load(DsObserver *o, const void *buf)
{
    const unsigned char *p = buf;
    p = load_copy(&o->ob, o->omega_c, p);
    p = load_copy(&o->tw_hi, o->omega_c, p);
    p = load_copy(&o->tw_lo, o->omega_c, p);
    p = load_copy(&o->tw_mid, o->omega_c, p);
    double v[OBS_SCALARS];
    memcpy(v, p, sizeof v);
    o->steps = (long)v[0];
    o->t_band = v[1];
    o->newton = v[2];
    o->mu_s_hat = v[3];
    o->mu_k_hat = v[4];
    o->gate = (int)v[5];
}
