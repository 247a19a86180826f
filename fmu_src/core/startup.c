#include "startup.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SNR_CAP_DB 300.0
/* median of |second difference| of white noise of deviation sigma: 0.6745*sqrt(6)*sigma */
#define MAD_FACTOR (0.6744897501960817 * 2.449489742783178)

enum { PHASE_COARSE = 0, PHASE_FINE = 1 };

/* What a state save/restore carries besides the arrays. */
typedef struct Dynamic {
    long steps;          /* solver steps seen */
    long n_samples;
    double sum_mu_s, sum_mu_k;
    long n_mean;
    int status, phase, n_grid, j;
    long copy_steps;     /* solver steps of the current copy */
    double acc;          /* sum of e^2 at the sample times of the current copy */
    long budget;         /* copy steps per solver step */
    double mu_k, mu_s_law, snr_db, sigma_w, snr_weight;
    double mu_s_fit, weight, mu_s_out;
    int n_fine, pad;
} Dynamic;

struct DsStartup {
    DsStartupConfig cfg;
    DsObserver *copy;     /* the observer's copy at fixed friction */
    unsigned char *rest;  /* its state at rest */
    size_t rest_size;
    double dt, omega_c, mu_max;
    long sync, window_steps, scan_start_steps, n_samples_max;
    int coarse_cap, fine_cap;
    double *inputs;       /* tau_m, omega_td at each solver step of the window */
    double *samples;      /* tau_m, omega_td at each sample time until scan_start */
    double *coarse, *coarse_cost, *fine, *fine_cost;
    double *scratch;      /* medians */
    Dynamic d;
};

DsStartupConfig ds_startup_defaults(void)
{
    const DsStartupConfig c = {
        .window = 10.0,
        .scan_start = 80.0,
        .scan_duration = 30.0,
        .ratio_max = 2.5,
        .coarse_step = 0.01,
        .half_width = 0.04,
        .step = 0.001,
        .snr_full = 25.0,
        .snr_off = 20.0,
        .plateau = 0.02,
        .excess_trusted = 0.1,
        .excess_rejected = 0.5,
        .sample = 0.01,
    };
    return c;
}

/* n = round(x / unit) if x is (within 1e-9 relative) a whole multiple of unit, else -1 */
static long whole_multiple(double x, double unit)
{
    const double q = x / unit;
    const double r = floor(q + 0.5);
    return fabs(q - r) <= 1e-9 * fmax(1.0, q) ? (long)r : -1;
}

void ds_startup_free(DsStartup *st, const DsAllocator *al)
{
    if (!st) return;
    ds_observer_free(st->copy, al);
    double *arrays[] = {st->inputs, st->samples, st->coarse, st->coarse_cost, st->fine,
                        st->fine_cost, st->scratch};
    for (size_t k = 0; k < sizeof arrays / sizeof arrays[0]; k++)
        if (arrays[k]) al->free_fn(arrays[k]);
    if (st->rest) al->free_fn(st->rest);
    al->free_fn(st);
}

DsStartup *ds_startup_create(const DsStartupConfig *cfg, const DsObserver *o,
                             const DsStringConfig *string_cfg, const DsSurvey *survey,
                             const DsAllocator *al, char *err, size_t errlen)
{
    const struct { const char *name; double v; } positive[] = {
        {"startupWindow", cfg->window},
        {"startupScanStart", cfg->scan_start},
        {"startupScanDuration", cfg->scan_duration},
    };
    for (size_t k = 0; k < sizeof positive / sizeof positive[0]; k++)
        if (!(positive[k].v > 0.0) || !isfinite(positive[k].v)) {
            snprintf(err, errlen, "%s = %g s must be > 0", positive[k].name, positive[k].v);
            return NULL;
        }
    if (!(cfg->ratio_max > 1.0) || !isfinite(cfg->ratio_max)) {
        snprintf(err, errlen, "startupRatioMax = %g must be > 1 (the scan runs from mu_k up)",
                 cfg->ratio_max);
        return NULL;
    }
    if (cfg->window > cfg->scan_start) {
        snprintf(err, errlen, "startupWindow = %g s must not exceed startupScanStart = %g s",
                 cfg->window, cfg->scan_start);
        return NULL;
    }
    const double dt = ds_observer_dt(o);
    const long sync = whole_multiple(cfg->sample, dt);
    const long window_samples = whole_multiple(cfg->window, cfg->sample);
    const long start_samples = whole_multiple(cfg->scan_start, cfg->sample);
    if (sync < 1 || window_samples < 1 || start_samples < 1) {
        snprintf(err, errlen, "startupWindow = %g s and startupScanStart = %g s must be whole "
                 "multiples of %g s", cfg->window, cfg->scan_start, cfg->sample);
        return NULL;
    }
    DsStartup *st = al->calloc_fn(1, sizeof(DsStartup));
    if (!st) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    st->cfg = *cfg;
    st->dt = dt;
    st->omega_c = o->omega_c;
    st->mu_max = o->g.mu_max;
    st->sync = sync;
    st->window_steps = window_samples * sync;
    st->scan_start_steps = start_samples * sync;
    st->n_samples_max = start_samples;
    st->coarse_cap = (int)ceil((cfg->ratio_max - 1.0) * st->mu_max / cfg->coarse_step) + 2;
    st->fine_cap = 2 * (int)floor(cfg->half_width / cfg->step + 0.5) + 1;
    st->inputs = al->calloc_fn(2 * (size_t)st->window_steps, sizeof(double));
    st->samples = al->calloc_fn(2 * (size_t)st->n_samples_max, sizeof(double));
    st->coarse = al->calloc_fn((size_t)st->coarse_cap, sizeof(double));
    st->coarse_cost = al->calloc_fn((size_t)st->coarse_cap, sizeof(double));
    st->fine = al->calloc_fn((size_t)st->fine_cap, sizeof(double));
    st->fine_cost = al->calloc_fn((size_t)st->fine_cap, sizeof(double));
    const long scratch = st->n_samples_max > st->coarse_cap ? st->n_samples_max : st->coarse_cap;
    st->scratch = al->calloc_fn((size_t)(scratch > st->fine_cap ? scratch : st->fine_cap),
                                sizeof(double));
    if (!st->inputs || !st->samples || !st->coarse || !st->coarse_cost || !st->fine ||
        !st->fine_cost || !st->scratch) {
        snprintf(err, errlen, "out of memory");
        ds_startup_free(st, al);
        return NULL;
    }
    /* the copy: the observer's string and gains without adaptation (what the offline stage
     * runs: FrictionObserver with l_s = l_k = 0) */
    DsObserverGains g = o->g;
    g.l_s = 0.0;
    g.l_k = 0.0;
    st->copy = ds_observer_create(string_cfg, survey, al, o->J, o->mu_s_hat, o->mu_k_hat, &g,
                                  err, errlen);
    if (!st->copy) {
        ds_startup_free(st, al);
        return NULL;
    }
    st->rest_size = ds_observer_state_size(st->copy);
    st->rest = al->calloc_fn(st->rest_size, 1);
    if (!st->rest) {
        snprintf(err, errlen, "out of memory");
        ds_startup_free(st, al);
        return NULL;
    }
    ds_observer_state_save(st->copy, st->rest);
    st->d.status = DS_STARTUP_WAITING;
    return st;
}

/* ---------------------------------------------------------------- the offline stage's rules */

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* numpy's median: the middle value, or the mean of the two middle ones */
static double median(const double *x, int n, double *scratch)
{
    memcpy(scratch, x, (size_t)n * sizeof(double));
    qsort(scratch, (size_t)n, sizeof(double), cmp_double);
    return n % 2 ? scratch[n / 2] : 0.5 * (scratch[n / 2 - 1] + scratch[n / 2]);
}

static int argmin(const double *x, int n)
{
    int i = 0;
    for (int k = 1; k < n; k++)
        if (x[k] < x[i]) i = k;
    return i;
}

/* white-noise deviation of channel ch of the samples, from second differences */
static double noise_sigma(DsStartup *st, int ch)
{
    const long n = st->d.n_samples;
    if (n < 3) return 0.0;
    for (long k = 1; k + 1 < n; k++)
        st->scratch[k - 1] = fabs(st->samples[2 * (k + 1) + ch] - 2.0 * st->samples[2 * k + ch] +
                                  st->samples[2 * (k - 1) + ch]);
    const double* d2 = st->scratch;
    /* median in place: sort the scratch itself */
    qsort(st->scratch, (size_t)(n - 2), sizeof(double), cmp_double);
    const long m = n - 2;
    const double med = m % 2 ? d2[m / 2] : 0.5 * (d2[m / 2 - 1] + d2[m / 2]);
    return med / MAD_FACTOR;
}

static double snr_of(DsStartup *st, int ch, double *sigma)
{
    double power = 0.0;
    for (long k = 0; k < st->d.n_samples; k++) power += st->samples[2 * k + ch] * st->samples[2 * k + ch];
    power /= (double)st->d.n_samples;
    *sigma = noise_sigma(st, ch);
    if (!(*sigma > 0.0)) return SNR_CAP_DB;
    return fmin(SNR_CAP_DB, 10.0 * log10(power / (*sigma * *sigma)));
}

static double clip01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }

/* ---------------------------------------------------------------- the scan */

static void restart_copy(DsStartup *st, double mu_s)
{
    ds_observer_state_load(st->copy, st->rest);
    ds_observer_set_estimates(st->copy, mu_s, st->d.mu_k);
    st->d.copy_steps = 0;
    st->d.acc = 0.0;
}

static const double *phase_grid(const DsStartup *st)
{
    return st->d.phase == PHASE_COARSE ? st->coarse : st->fine;
}

static void begin_scan(DsStartup *st)
{
    Dynamic *d = &st->d;
    double sigma_tau, sigma_w;
    const double snr_tau = snr_of(st, 0, &sigma_tau);
    const double snr_w = snr_of(st, 1, &sigma_w);
    d->snr_db = fmin(snr_tau, snr_w);
    d->sigma_w = sigma_w;
    d->mu_k = d->sum_mu_k / (double)d->n_mean;
    d->mu_s_law = d->sum_mu_s / (double)d->n_mean;
    const int from_rest = fabs(st->samples[1]) <= st->omega_c + 3.0 * sigma_w;
    d->snr_weight = from_rest ? clip01((d->snr_db - st->cfg.snr_off) /
                                       (st->cfg.snr_full - st->cfg.snr_off)) : 0.0;
    if (d->snr_weight <= 0.0) {
        d->status = DS_STARTUP_NOT_APPLICABLE;
        return;
    }
    const double top = fmin(st->cfg.ratio_max * d->mu_k, st->mu_max);
    int n = 0;
    for (int i = 1; n < st->coarse_cap; i++) {
        const double m = d->mu_k + i * st->cfg.coarse_step;
        if (m > top) break;
        st->coarse[n++] = m;
    }
    if (n == 0) {
        d->status = DS_STARTUP_NOT_APPLICABLE;
        return;
    }
    d->n_grid = n;
    const double copy_steps = (double)(n + st->fine_cap) * (double)st->window_steps;
    const double run_steps = st->cfg.scan_duration / st->dt;
    d->budget = (long)ceil(copy_steps / run_steps);
    if (d->budget < 1) d->budget = 1;
    d->phase = PHASE_COARSE;
    d->j = 0;
    d->status = DS_STARTUP_SCANNING;
    restart_copy(st, st->coarse[0]);
}

/* The offline stage's plateau, fit factor and weighting on the fine scan. */
static void finish(DsStartup *st)
{
    Dynamic *d = &st->d;
    const double *g = st->fine, *c = st->fine_cost;
    const int n = d->n_fine;
    const double med = median(c, n, st->scratch);
    const int i = argmin(c, n);
    const double tol = c[i] + st->cfg.plateau * fmax(med - c[i], 0.0);
    int lo = i, hi = i;
    while (lo > 0 && c[lo - 1] <= tol) lo--;
    while (hi < n - 1 && c[hi + 1] <= tol) hi++;
    d->mu_s_fit = 0.5 * (g[lo] + g[hi]);
    const double contrast = med - c[i];
    double fit = 0.0;
    if (contrast > 0.0) {
        const double ratio = fmax(c[i] - d->sigma_w * d->sigma_w, 0.0) / contrast;
        fit = clip01((st->cfg.excess_rejected - ratio) /
                     (st->cfg.excess_rejected - st->cfg.excess_trusted));
    }
    d->weight = d->snr_weight * fit;
    d->mu_s_out = d->weight * d->mu_s_fit + (1.0 - d->weight) * d->mu_s_law;
    d->status = d->weight > 0.0 ? DS_STARTUP_REFINED : DS_STARTUP_NOT_APPLICABLE;
}

static void end_phase(DsStartup *st)
{
    Dynamic *d = &st->d;
    if (d->phase == PHASE_FINE) {
        finish(st);
        return;
    }
    const double centre = st->coarse[argmin(st->coarse_cost, d->n_grid)];
    const int k = (st->fine_cap - 1) / 2;
    int n = 0;
    for (int i = -k; i <= k; i++) {
        const double m = centre + st->cfg.step * i;
        if (m > d->mu_k && m <= st->mu_max) st->fine[n++] = m;
    }
    d->n_fine = n;
    d->phase = PHASE_FINE;
    d->n_grid = n;
    d->j = 0;
    restart_copy(st, st->fine[0]);
}

static void advance(DsStartup *st)
{
    Dynamic *d = &st->d;
    const long samples = st->window_steps / st->sync;
    for (long b = 0; b < d->budget && d->status == DS_STARTUP_SCANNING; b++) {
        const double *u = st->inputs + 2 * d->copy_steps;
        ds_observer_step(st->copy, u[0], u[1]);
        d->copy_steps++;
        if (d->copy_steps % st->sync == 0) d->acc += st->copy->ob.e * st->copy->ob.e;
        if (d->copy_steps < st->window_steps) continue;
        double *cost = d->phase == PHASE_COARSE ? st->coarse_cost : st->fine_cost;
        cost[d->j] = d->acc / (double)samples;
        if (++d->j == d->n_grid) end_phase(st);
        else restart_copy(st, phase_grid(st)[d->j]);
    }
}

void ds_startup_step(DsStartup *st, const DsObserver *o, double tau_m, double omega_td)
{
    Dynamic *d = &st->d;
    const long n = ++d->steps; /* this solver step took the inputs from t = (n - 1)*dt */
    if (n <= st->window_steps) {
        st->inputs[2 * (n - 1)] = tau_m;
        st->inputs[2 * (n - 1) + 1] = omega_td;
    }
    if ((n - 1) % st->sync == 0 && d->n_samples < st->n_samples_max) {
        st->samples[2 * d->n_samples] = tau_m;
        st->samples[2 * d->n_samples + 1] = omega_td;
        d->n_samples++;
    }
    if (d->status == DS_STARTUP_WAITING) {
        if (2 * n > st->scan_start_steps) { /* t in (scan_start/2, scan_start] */
            d->sum_mu_s += o->mu_s_hat;
            d->sum_mu_k += o->mu_k_hat;
            d->n_mean++;
        }
        if (n == st->scan_start_steps) begin_scan(st);
    } else if (d->status == DS_STARTUP_SCANNING) {
        advance(st);
    }
}

DsStartupResult ds_startup_result(const DsStartup *st, const DsObserver *o)
{
    const Dynamic *d = &st->d;
    DsStartupResult r;
    r.status = (DsStartupStatus)d->status;
    r.mu_s = d->status == DS_STARTUP_REFINED ? d->mu_s_out : o->mu_s_hat;
    r.mu_k = d->status == DS_STARTUP_WAITING ? 0.0 : d->mu_k;
    r.mu_s_fit = d->mu_s_fit;
    r.weight = d->weight;
    r.snr_db = d->snr_db;
    return r;
}

/* ---------------------------------------------------------------- state */

/* The stage's arrays in the state blob, in order: one list for its size, save and load. */
typedef struct StatePart {
    double *a;
    size_t n;
} StatePart;
#define STATE_PARTS 6

static void state_parts(const DsStartup *st, StatePart parts[STATE_PARTS])
{
    const StatePart list[STATE_PARTS] = {
        {st->inputs, 2 * (size_t)st->window_steps}, {st->samples, 2 * (size_t)st->n_samples_max},
        {st->coarse, (size_t)st->coarse_cap},       {st->coarse_cost, (size_t)st->coarse_cap},
        {st->fine, (size_t)st->fine_cap},           {st->fine_cost, (size_t)st->fine_cap},
    };
    memcpy(parts, list, sizeof list);
}

size_t ds_startup_state_size(const DsStartup *st)
{
    StatePart parts[STATE_PARTS];
    state_parts(st, parts);
    size_t n = 0;
    for (size_t k = 0; k < STATE_PARTS; k++) n += parts[k].n;
    return sizeof(Dynamic) + n * sizeof(double) + ds_observer_state_size(st->copy);
}

void ds_startup_state_save(const DsStartup *st, void *buf)
{
    unsigned char *p = buf;
    memcpy(p, &st->d, sizeof(Dynamic));
    p += sizeof(Dynamic);
    StatePart parts[STATE_PARTS];
    state_parts(st, parts);
    for (size_t k = 0; k < STATE_PARTS; k++) {
        memcpy(p, parts[k].a, parts[k].n * sizeof(double));
        p += parts[k].n * sizeof(double);
    }
    ds_observer_state_save(st->copy, p);
}

void ds_startup_state_load(DsStartup *st, const void *buf)
{
    const unsigned char *p = buf;
    memcpy(&st->d, p, sizeof(Dynamic));
    p += sizeof(Dynamic);
    StatePart parts[STATE_PARTS];
    state_parts(st, parts);
    for (size_t k = 0; k < STATE_PARTS; k++) {
        memcpy(parts[k].a, p, parts[k].n * sizeof(double));
        p += parts[k].n * sizeof(double);
    }
    ds_observer_state_load(st->copy, p);
    Dynamic *d = &st->d;
    const int cap = d->phase == PHASE_COARSE ? st->coarse_cap : st->fine_cap;
    if (d->steps < 0 || d->n_samples < 0 || d->n_samples > st->n_samples_max ||
        d->status < DS_STARTUP_WAITING || d->status > DS_STARTUP_NOT_APPLICABLE ||
        (d->phase != PHASE_COARSE && d->phase != PHASE_FINE) || d->n_grid < 0 ||
        d->n_grid > cap || d->j < 0 || d->j >= (d->n_grid > 0 ? d->n_grid : 1) ||
        d->n_fine < 0 || d->n_fine > st->fine_cap || d->copy_steps < 0 ||
        d->copy_steps >= st->window_steps || d->budget < 0)
        d->status = DS_STARTUP_NOT_APPLICABLE;
}
