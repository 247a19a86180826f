#include "drillstring.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The AVX2 variant of the step loop (drillstring.h, DsSimdPath): x86-64 with a compiler
 * that knows the target attribute and <cpuid.h> (GCC, Clang, zig cc, mingw-w64). */
#if defined(__x86_64__) && defined(__GNUC__)
#define DS_HAVE_AVX2 1
#include <cpuid.h>
#else
#define DS_HAVE_AVX2 0
#endif

#define PI 3.14159265358979323846
#define GRAVITY 9.81

typedef struct Interface {
    int node;
    double ZL, ZR;   /* impedances above and below */
} Interface;

struct DsString {
    int n_nodes;             /* N+1, nodes 0..N */
    int n_sec;
    DsSectionGrid grid[DS_MAX_SECTIONS];
    double dx_true[DS_MAX_SECTIONS]; /* true length per grid step L_i/N_i [m] */
    Interface iface[DS_MAX_SECTIONS - 1];
    double dt;
    double mu_s, mu_k, omega_c, damp; /* damp = exp(-k_t*dt) */
    double tau_bit;                   /* torque at the bit tau(t,L) [N*m]; 0 = off bottom */
    DsSimdPath simd;                  /* the step loop's compiled variant (not state) */
    double Z_top, Z_bit;     /* impedances of the top and the bottom section */
    /* parity-split node storage: node i lives at [i & 1][i >> 1] */
    double *a[2], *b[2];     /* alpha leaving the node downwards, beta leaving it upwards */
    double *fric[2];         /* speed lost per step per unit friction factor [rad/s] */
    double coulomb_scale;    /* Coulomb torque of the string per unit friction factor [N*m] */
    double *md;              /* true measured depth per node [m] */
    double *len_w;           /* string length each node stands for [m] */
    double len_total;        /* sum of len_w in ds_string_summary's order (it is constant) */
    /* dynamic scalars */
    long step;               /* solver steps taken */
    double tau_top, beta_top;
    double iface_omega[DS_MAX_SECTIONS - 1];
    void *block;
};

/* ---------------------------------------------------------------- validation */

static const char *name_of(const DsStringConfig *cfg, int k, char *buf, size_t n)
{
    if (cfg->sec_name[k]) return cfg->sec_name[k];
    snprintf(buf, n, "section[%d]", k + 1);
    return buf;
}

static int bad_real(double x) { return !isfinite(x); }

int ds_string_check(const DsStringConfig *cfg, const DsSurvey *survey, char *err, size_t errlen)
{
    char nb[32];
    if (cfg->n_sections < 1 || cfg->n_sections > DS_MAX_SECTIONS) {
        snprintf(err, errlen, "number of sections %d is outside [1, %d]", cfg->n_sections,
                 DS_MAX_SECTIONS);
        return -1;
    }
    double total = 0.0;
    for (int k = 0; k < cfg->n_sections; k++) {
        const DsSection *q = &cfg->sec[k];
        const char *nm = name_of(cfg, k, nb, sizeof nb);
        const double v[5] = {q->length, q->od, q->id, q->G, q->rho};
        static const char *field[5] = {"length", "od", "id", "G", "rho"};
        for (int j = 0; j < 5; j++) {
            if (bad_real(v[j])) {
                snprintf(err, errlen, "%s.%s = %g is not finite", nm, field[j], v[j]);
                return -1;
            }
            if (j == 2 ? v[j] < 0.0 : v[j] <= 0.0) {
                snprintf(err, errlen, "%s.%s = %g must be %s 0", nm, field[j], v[j],
                         j == 2 ? ">=" : ">");
                return -1;
            }
        }
        if (q->id >= q->od) {
            snprintf(err, errlen, "%s.id = %g m must be below %s.od = %g m", nm, q->id, nm, q->od);
            return -1;
        }
        total += q->length;
    }
    const struct { const char *name; double v; double lo; } pos[] = {
        {"mu_s", cfg->mu_s, 0.0}, {"mu_k", cfg->mu_k, 0.0}, {"omega_c", cfg->omega_c, 0.0},
        {"k_t", cfg->k_t, 0.0}, {"mudDensity", cfg->mud_density, 0.0}};
    for (size_t j = 0; j < sizeof pos / sizeof pos[0]; j++) {
        if (bad_real(pos[j].v)) {
            snprintf(err, errlen, "%s = %g is not finite", pos[j].name, pos[j].v);
            return -1;
        }
        if (pos[j].v < pos[j].lo) {
            snprintf(err, errlen, "%s = %g is below the minimum %g", pos[j].name, pos[j].v,
                     pos[j].lo);
            return -1;
        }
    }
    if (!(cfg->omega_c > 0.0)) {
        snprintf(err, errlen, "omega_c = %g rad/s must be > 0", cfg->omega_c);
        return -1;
    }
    if (cfg->mu_k > cfg->mu_s) {
        snprintf(err, errlen, "mu_k = %g must not exceed mu_s = %g", cfg->mu_k, cfg->mu_s);
        return -1;
    }
    if (cfg->normal_force != DS_NF_GRAVITY && cfg->normal_force != DS_NF_SOFT_STRING) {
        snprintf(err, errlen, "normalForceModel = %d is not 0 (gravity) or 1 (softString)",
                 (int)cfg->normal_force);
        return -1;
    }
    if (cfg->normal_force == DS_NF_SOFT_STRING) {
        for (int k = 0; k < cfg->n_sections; k++) {
            if (cfg->mud_density >= cfg->sec[k].rho) {
                snprintf(err, errlen,
                         "mudDensity = %g kg/m3 must be below %s.rho = %g kg/m3 (the string "
                         "would float)",
                         cfg->mud_density, name_of(cfg, k, nb, sizeof nb), cfg->sec[k].rho);
                return -1;
            }
        }
    }
    if (!(cfg->sync_step > 0.0) || bad_real(cfg->sync_step)) {
        snprintf(err, errlen, "synchronisation step %g s must be > 0", cfg->sync_step);
        return -1;
    }
    if (cfg->n_cells < DS_MIN_NODES || cfg->n_cells > DS_MAX_NODES) {
        snprintf(err, errlen, "nCells = %d is outside [%d, %d]", cfg->n_cells, DS_MIN_NODES,
                 DS_MAX_NODES);
        return -1;
    }
    if (survey) {
        double last = survey->md[survey->n - 1];
        if (last < total) {
            snprintf(err, errlen,
                     "surveyFile: the survey ends at MD %g m, above the bit at MD %g m; it must "
                     "reach the bit",
                     last, total);
            return -1;
        }
    }
    return 0;
}

/* ---------------------------------------------------------------- construction */

static double polar_moment(const DsSection *q)
{
    return PI / 32.0 * (pow(q->od, 4) - pow(q->id, 4));
}

static double area(const DsSection *q) { return PI / 4.0 * (q->od * q->od - q->id * q->id); }

static double normal_force(const DsStringConfig *cfg, const DsSection *q, DsSurveyPoint p,
                           double tension)
{
    if (cfg->normal_force == DS_NF_GRAVITY) return GRAVITY * q->rho * area(q) * sin(p.inc);
    /* Johancsik soft string: tension pulls the pipe to the inside of the bend, buoyed weight
     * to the low side. */
    double w = GRAVITY * area(q) * (q->rho - cfg->mud_density);
    double lateral = tension * p.dazi_ds_sin_inc;
    double vertical = tension * p.dinc_ds - w * sin(p.inc);
    return sqrt(lateral * lateral + vertical * vertical);
}

/* The nodes of ds_string_summary, in its order: section k's nodes below its top node, the
 * interface at its bottom excluded (the last section's bottom node included); then the
 * interface nodes (they keep their own omega). */
static int summary_first(const DsString *s, int k) { return s->grid[k].first_node + (k > 0); }
static int summary_last(const DsString *s, int k)
{
    return s->grid[k].first_node + s->grid[k].n_steps - (k < s->n_sec - 1);
}

/* The denominator of stuck_fraction: len_w summed over the summary's nodes in its order,
 * once (len_w is fixed at creation), so the summary at every output point adds only the
 * stuck nodes. */
static double summary_total(const DsString *s)
{
    double total = 0.0;
    for (int k = 0; k < s->n_sec; k++)
        for (int i = summary_first(s, k); i <= summary_last(s, k); i++) total += s->len_w[i];
    for (int m = 0; m < s->n_sec - 1; m++) total += s->len_w[s->iface[m].node];
    return total;
}

DsString *ds_string_create(const DsStringConfig *cfg, const DsSurvey *survey,
                           const DsAllocator *al, char *err, size_t errlen)
{
    if (ds_string_check(cfg, survey, err, errlen) != 0) return NULL;
    char nb[32];
    const int ns = cfg->n_sections;
    double travel = 0.0, c[DS_MAX_SECTIONS];
    for (int k = 0; k < ns; k++) {
        c[k] = sqrt(cfg->sec[k].G / cfg->sec[k].rho);
        travel += cfg->sec[k].length / c[k];
    }
    /* An even number of solver steps per synchronisation step puts every synchronisation
     * point on the top node's parity, so tau(t,0) is fresh there. */
    double steps_f = cfg->n_cells * cfg->sync_step / travel;
    long per_sync = 2 * (long)floor(steps_f / 2.0 + 0.5);
    if (per_sync < 2) per_sync = 2;
    if (per_sync > 1000000) {
        snprintf(err, errlen,
                 "nCells = %d gives more than 1e6 solver steps per %g s for this short string",
                 cfg->n_cells, cfg->sync_step);
        return NULL;
    }
    double dt = cfg->sync_step / (double)per_sync;
    long n_total = 0;
    int n_steps[DS_MAX_SECTIONS];
    for (int k = 0; k < ns; k++) {
        double steps = cfg->sec[k].length / (c[k] * dt);
        n_steps[k] = (int)floor(steps + 0.5);
        if (n_steps[k] < 1) {
            snprintf(err, errlen,
                     "%s.length = %g m is shorter than half a grid step (%g m at nCells = %d); "
                     "raise nCells",
                     name_of(cfg, k, nb, sizeof nb), cfg->sec[k].length, c[k] * dt / 2,
                     cfg->n_cells);
            return NULL;
        }
        n_total += n_steps[k];
    }
    if (n_total + 1 < DS_MIN_NODES || n_total + 1 > DS_MAX_NODES) {
        snprintf(err, errlen, "nCells = %d gives %ld grid nodes, outside [%d, %d]", cfg->n_cells,
                 n_total + 1, DS_MIN_NODES, DS_MAX_NODES);
        return NULL;
    }

    DsString *s = al->calloc_fn(1, sizeof(DsString));
    if (!s) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    const int nn = (int)n_total + 1;
    const size_t half = (size_t)nn / 2 + 2;
    /* 6 parity-split arrays + md + len_w */
    s->block = al->calloc_fn(6 * half + 2 * (size_t)nn, sizeof(double));
    if (!s->block) {
        al->free_fn(s);
        snprintf(err, errlen, "out of memory for %d grid nodes", nn);
        return NULL;
    }
    double *p = s->block;
    for (int q = 0; q < 2; q++) {
        s->a[q] = p; p += half;
        s->b[q] = p; p += half;
        s->fric[q] = p; p += half;
    }
    s->md = p; p += nn;
    s->len_w = p;

    s->n_nodes = nn;
    s->n_sec = ns;
    s->dt = dt;
    s->mu_s = cfg->mu_s;
    s->mu_k = cfg->mu_k;
    s->omega_c = cfg->omega_c;
    s->damp = exp(-cfg->k_t * dt);

    double md_top = 0.0;
    int first = 0;
    for (int k = 0; k < ns; k++) {
        const DsSection *q = &cfg->sec[k];
        DsSectionGrid *g = &s->grid[k];
        g->first_node = first;
        g->n_steps = n_steps[k];
        g->c = c[k];
        g->dx = c[k] * dt;
        g->length_model = n_steps[k] * g->dx;
        g->Z = polar_moment(q) * sqrt(q->G * q->rho);
        s->dx_true[k] = q->length / n_steps[k];
        for (int j = 0; j <= n_steps[k]; j++) s->md[first + j] = md_top + j * s->dx_true[k];
        md_top += q->length;
        first += n_steps[k];
        if (k > 0) {
            s->iface[k - 1].node = g->first_node;
            s->iface[k - 1].ZL = s->grid[k - 1].Z;
            s->iface[k - 1].ZR = g->Z;
        }
    }
    s->md[nn - 1] = md_top; /* exact bit depth, free of summation rounding */
    s->Z_top = s->grid[0].Z;
    s->Z_bit = s->grid[ns - 1].Z;

    /* Normal force, from the bit up (the soft-string tension is zero at the bit, off bottom).
     * A node stands for half a grid step on each side that lies in the string; an interface
     * node for half a step of each of its two sections. Friction per node is weighted by the
     * true length, so the total Coulomb torque is that of the true string although the waves
     * see section lengths rounded to whole steps. The speed a node loses per step per unit
     * friction factor is its Coulomb torque impulse over its inertia, dt*T/(rho*J*dx/2) =
     * T/(Z/2) per half cell (rho*J*dx = Z*dt). The alpha arrays, still zero, collect that inertia. */
    double tension = 0.0, cos_below = 1.0;
    for (int k = ns - 1; k >= 0; k--) {
        const DsSection *q = &cfg->sec[k];
        const DsSectionGrid *g = &s->grid[k];
        const double w = GRAVITY * area(q) * (q->rho - cfg->mud_density);
        const double r_o = q->od / 2.0;
        for (int j = g->n_steps; j >= 0; j--) {
            const int i = g->first_node + j;
            const DsSurveyPoint sp = ds_survey_eval(survey, s->md[i]);
            const double cosi = cos(sp.inc);
            if (j < g->n_steps) tension += w * s->dx_true[k] * 0.5 * (cosi + cos_below);
            cos_below = cosi;
            const double halves = (j > 0) + (j < g->n_steps);
            const double fN = normal_force(cfg, q, sp, tension);
            s->fric[i & 1][i >> 1] += halves * 0.5 * s->dx_true[k] * r_o * fN;
            s->len_w[i] += halves * 0.5 * s->dx_true[k];
            s->a[i & 1][i >> 1] += halves * 0.5 * g->Z;
        }
    }
    for (int i = 0; i < nn; i++) {
        s->coulomb_scale += s->fric[i & 1][i >> 1];
        s->fric[i & 1][i >> 1] /= s->a[i & 1][i >> 1];
        s->a[i & 1][i >> 1] = 0.0;
    }
    s->len_total = summary_total(s);
    const char *force = getenv("DRILLSTRING_SIMD");
    s->simd = (force && strcmp(force, "baseline") == 0) ? DS_SIMD_BASELINE : ds_simd_best();
    return s;
}

DsSimdPath ds_simd_best(void)
{
#if DS_HAVE_AVX2
    /* AVX2 in the CPU (leaf 7 EBX bit 5) and the AVX state enabled by the OS (OSXSAVE, and
     * XCR0 bits 1-2: SSE and AVX registers saved) */
    unsigned int a, b, c, d;
    if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & bit_OSXSAVE) || !(c & bit_AVX))
        return DS_SIMD_BASELINE;
    unsigned int xcr0_lo, xcr0_hi;
    __asm__ volatile("xgetbv" : "=a"(xcr0_lo), "=d"(xcr0_hi) : "c"(0));
    (void)xcr0_hi;
    if ((xcr0_lo & 6u) != 6u) return DS_SIMD_BASELINE;
    if (!__get_cpuid_count(7, 0, &a, &b, &c, &d) || !(b & bit_AVX2)) return DS_SIMD_BASELINE;
    return DS_SIMD_AVX2;
#else
    return DS_SIMD_BASELINE;
#endif
}

DsSimdPath ds_string_simd(const DsString *s) { return s->simd; }

int ds_string_set_simd(DsString *s, DsSimdPath path)
{
    if (path != DS_SIMD_BASELINE && (path != DS_SIMD_AVX2 || ds_simd_best() != DS_SIMD_AVX2))
        return -1;
    s->simd = path;
    return 0;
}

const char *ds_simd_name(DsSimdPath path) { return path == DS_SIMD_AVX2 ? "avx2" : "baseline"; }

void ds_string_free(DsString *s, const DsAllocator *al)
{
    if (!s) return;
    if (s->block) al->free_fn(s->block);
    al->free_fn(s);
}

/* ---------------------------------------------------------------- stepping */

/* The Coulomb inclusion on a damped speed w: outside the band the kinetic force; inside, the
 * force that stops the node this step, clipped to the static bound. It never reverses the
 * speed. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline double apply_friction(double w, double fric, double mu_s, double mu_k,
                                    double omega_c)
{
    double aw = fabs(w);
    double mu = aw > omega_c ? mu_k : mu_s;
    double lim = mu * fric;
    double dec = aw < lim ? aw : lim;
    return w - copysign(dec, w);
}

/* Damping, then the Coulomb inclusion. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline double apply_source(double w, double fric, double mu_s, double mu_k,
                                  double omega_c, double damp)
{
    return apply_friction(w * damp, fric, mu_s, mu_k, omega_c);
}

/* The step's tests of one node's speed wd after damping, before friction
 * (ds_string_step_flags): the same expressions as apply_friction's, so the compiler computes
 * them once; a NaN passes neither test. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline void flag_node(double wd, double omega_c, int which, long *in_band, long *below)
{
    /* as conditional assignments, which GCC vectorises on SSE2 too (an |= of the comparison
     * it vectorises on AVX2 only) */
    if (which & DS_STEP_IN_BAND) *in_band = fabs(wd) <= omega_c ? 1 : *in_band;
    if (which & DS_STEP_BELOW) *below = wd <= omega_c ? 1 : *below;
}

/* Inlined into each caller so that which is a constant: the plant's loop (which = 0) carries
 * no test. Returns the flags of the nodes updated (ds_string_step_flags). */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline int step_impl(DsString *s, double omega_top, const DsInjection *inj,
                            const int which)
{
    static const DsInjection none = {0.0, 0.0, 0.0, 0.0};
    if (!inj) inj = &none;
    const long n = s->step + 1;
    const int par = (int)(n & 1); /* nodes with i+n even have i of the same parity as n */
    const int N = s->n_nodes - 1;
    const double mu_s = s->mu_s, mu_k = s->mu_k, wc = s->omega_c, damp = s->damp;
    const double ia = inj->alpha, ib = inj->beta;
    double *restrict A = s->a[par];
    double *restrict B = s->b[par];
    const double *restrict F = s->fric[par];
    const double *restrict Ao = s->a[par ^ 1];
    const double *restrict Bo = s->b[par ^ 1];
    /* damp*0.5 is exact, so (alpha + beta)*half_damp is 0.5*(alpha + beta)*damp to the bit
     * (but for a subnormal alpha + beta): one product less per node */
    const double half_damp = 0.5 * damp;
    /* the nodes' tests: any node sets a flag, a reduction without order, so the loop still
     * vectorises (a minimum of doubles would not, without -ffast-math); in locals
     * (registers), not through a pointer the compiler must assume may alias the node arrays */
    long in_band = 0, below = 0;

    /* interior nodes 1..N-1 of this parity (interfaces are overwritten below) */
#define DS_NODE_UPDATE(AS, BS)                                                               \
    do {                                                                                     \
        const double as = (AS), bs = (BS);                                                   \
        const double wd = (as + bs) * half_damp;                                             \
        flag_node(wd, wc, which, &in_band, &below);                                          \
        const double w = apply_friction(wd, F[k], mu_s, mu_k, wc);                           \
        const double d = 0.5 * (as - bs);                                                    \
        A[k] = w + d + ia;                                                                   \
        B[k] = w - d + ib;                                                                   \
    } while (0)
    if (par == 0) {
        /* i = 2k reads alpha of 2k-1 = Ao[k-1] and beta of 2k+1 = Bo[k] */
        const int k1 = (N - 1) / 2;
        for (int k = 1; k <= k1; k++) DS_NODE_UPDATE(Ao[k - 1], Bo[k]);
    } else {
        /* i = 2k+1 reads alpha of 2k = Ao[k] and beta of 2k+2 = Bo[k+1] */
        const int k1 = (N - 2) / 2;
        for (int k = 0; k <= k1; k++) DS_NODE_UPDATE(Ao[k], Bo[k + 1]);
    }
#undef DS_NODE_UPDATE

    /* section interfaces: continuity of omega and tau */
    for (int m = 0; m < s->n_sec - 1; m++) {
        const Interface *f = &s->iface[m];
        const int i = f->node;
        if ((i & 1) != par) continue;
        double aL = Ao[(i - 1) >> 1];
        double bR = Bo[(i + 1) >> 1];
        double zs = f->ZL + f->ZR;
        double w = (f->ZL * aL + f->ZR * bR) / zs;
        double tau = f->ZL * f->ZR * (aL - bR) / zs;
        flag_node(w * damp, wc, which, &in_band, &below);
        w = apply_source(w, F[i >> 1], mu_s, mu_k, wc, damp);
        s->iface_omega[m] = w;
        A[i >> 1] = w + tau / f->ZR + ia;                   /* alpha below */
        B[i >> 1] = w - tau / f->ZL + ib + inj->iface_beta; /* beta above */
    }

    /* bit: tau(t,L) = tau_bit, so omega = alpha_in - tau_bit/Z, then the source, then
     * alpha, beta = omega +- tau_bit/Z. Off bottom (tau_bit = 0) beta = alpha: the terms
     * +-0.0 change no number (omega is never -0.0 after apply_friction), so the off-bottom
     * results do not depend on them. The observer's injection adds alpha's term to both
     * (the observer's bit is off bottom). */
    if ((N & 1) == par) {
        const double d_bit = s->tau_bit / s->Z_bit;
        double w0 = Ao[(N - 1) >> 1] - d_bit;
        flag_node(w0 * damp, wc, which, &in_band, &below);
        double w = apply_source(w0, F[N >> 1], mu_s, mu_k, wc, damp);
        A[N >> 1] = w + d_bit + ia;
        B[N >> 1] = w - d_bit + ia;
    }

    /* top: the node moves with the top drive; alpha(t,0) = 2*omega_td - beta(t,0) */
    if (par == 0) {
        flag_node(omega_top * damp, wc, which, &in_band, &below);
        double w = apply_source(omega_top, F[0], mu_s, mu_k, wc, damp);
        double beta0 = Bo[0] + (w - omega_top) + ib;
        double alpha0 = 2.0 * omega_top - beta0 + inj->top_alpha;
        A[0] = alpha0;
        B[0] = beta0;
        s->beta_top = beta0;
        s->tau_top = 0.5 * s->Z_top * (alpha0 - beta0);
    }
    s->step = n;
    return (in_band ? DS_STEP_IN_BAND : 0) | (below ? DS_STEP_BELOW : 0);
}

/* The compiled variants (drillstring.h, DsSimdPath): the same step_impl inlined into a
 * function for each target and each set of flags asked for. */
#define DS_STEP_VARIANTS(ATTR, SUFFIX)                                                          \
    ATTR static void step_##SUFFIX(DsString *s, double omega_top, const DsInjection *inj)      \
    {                                                                                          \
        (void)step_impl(s, omega_top, inj, 0);                                                 \
    }                                                                                          \
    ATTR static int step_flags_##SUFFIX(DsString *s, double omega_top, const DsInjection *inj, \
                                        int which)                                             \
    {                                                                                          \
        switch (which) {                                                                       \
        case DS_STEP_IN_BAND: return step_impl(s, omega_top, inj, DS_STEP_IN_BAND);            \
        case DS_STEP_BELOW: return step_impl(s, omega_top, inj, DS_STEP_BELOW);                \
        case DS_STEP_IN_BAND | DS_STEP_BELOW:                                                  \
            return step_impl(s, omega_top, inj, DS_STEP_IN_BAND | DS_STEP_BELOW);              \
        default: return step_impl(s, omega_top, inj, 0);                                       \
        }                                                                                      \
    }

DS_STEP_VARIANTS(, baseline)
#if DS_HAVE_AVX2
DS_STEP_VARIANTS(__attribute__((target("avx2"))), avx2)
#endif
#undef DS_STEP_VARIANTS

void ds_string_step(DsString *s, double omega_top, const DsInjection *inj)
{
#if DS_HAVE_AVX2
    if (s->simd == DS_SIMD_AVX2) {
        step_avx2(s, omega_top, inj);
        return;
    }
#endif
    step_baseline(s, omega_top, inj);
}

int ds_string_step_flags(DsString *s, double omega_top, const DsInjection *inj, int which)
{
#if DS_HAVE_AVX2
    if (s->simd == DS_SIMD_AVX2) return step_flags_avx2(s, omega_top, inj, which);
#endif
    return step_flags_baseline(s, omega_top, inj, which);
}

double ds_string_coulomb_scale(const DsString *s) { return s->coulomb_scale; }

void ds_string_set_friction(DsString *s, double mu_s, double mu_k)
{
    s->mu_s = mu_s;
    s->mu_k = mu_k;
}

void ds_string_set_bit_torque(DsString *s, double tau_bit) { s->tau_bit = tau_bit; }
double ds_string_bit_torque(const DsString *s) { return s->tau_bit; }

/* ---------------------------------------------------------------- queries */

double ds_string_dt(const DsString *s) { return s->dt; }
double ds_string_omega_c(const DsString *s) { return s->omega_c; }
long ds_string_steps_taken(const DsString *s) { return s->step; }
int ds_string_n_nodes(const DsString *s) { return s->n_nodes; }
int ds_string_n_sections(const DsString *s) { return s->n_sec; }
const DsSectionGrid *ds_string_section(const DsString *s, int k)
{
    return (k >= 0 && k < s->n_sec) ? &s->grid[k] : NULL;
}
double ds_string_tau_top(const DsString *s) { return s->tau_top; }
double ds_string_beta_top(const DsString *s) { return s->beta_top; }
double ds_string_node_md(const DsString *s, int i) { return s->md[i]; }

static int iface_index(const DsString *s, int i)
{
    for (int m = 0; m < s->n_sec - 1; m++)
        if (s->iface[m].node == i) return m;
    return -1;
}

static double section_Z_of_node(const DsString *s, int i)
{
    for (int k = s->n_sec - 1; k >= 0; k--)
        if (i >= s->grid[k].first_node) return s->grid[k].Z;
    return s->grid[0].Z;
}

double ds_string_node_omega(const DsString *s, int i)
{
    int m = iface_index(s, i);
    if (m >= 0) return s->iface_omega[m];
    return 0.5 * (s->a[i & 1][i >> 1] + s->b[i & 1][i >> 1]);
}

double ds_string_node_tau(const DsString *s, int i)
{
    int m = iface_index(s, i);
    if (m >= 0) return s->iface[m].ZL * (s->iface_omega[m] - s->b[i & 1][i >> 1]);
    /* the bit too: its invariants hold the torque of its last update (off bottom alpha =
     * beta, so +0.0) */
    return 0.5 * section_Z_of_node(s, i) * (s->a[i & 1][i >> 1] - s->b[i & 1][i >> 1]);
}

int ds_string_node_at_md(const DsString *s, double md)
{
    int lo = 0, hi = s->n_nodes - 1;
    if (md <= s->md[0]) return 0;
    if (md >= s->md[hi]) return hi;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (s->md[mid] <= md) lo = mid;
        else hi = mid;
    }
    return (md - s->md[lo] <= s->md[hi] - md) ? lo : hi;
}

static double node_w(const DsString *s, int i)
{
    return 0.5 * (s->a[i & 1][i >> 1] + s->b[i & 1][i >> 1]);
}

static double min_keep(double w, double wmin) { return w < wmin ? w : wmin; }

DsStringSummary ds_string_summary(const DsString *s)
{
    /* Evaluated at every output point, so it avoids a dependent operation per node:
     * - stuck: the sum of len_w is precomputed and only stuck nodes are added (adding +0.0
     *   for the others left the sum's bits as they are: the same sum in the same order);
     * - min_omega: four running minima, taken together at the end. A minimum does not depend
     *   on the order, except which of +0.0 and -0.0 it keeps: one pass in order keeps the
     *   first of equal values, and with a zero minimum every value before the first zero is
     *   positive, so it is the first zero in order (zero, found on the way). */
    const double wc = s->omega_c;
    const double *len_w = s->len_w;
    double m0 = INFINITY, m1 = INFINITY, m2 = INFINITY, m3 = INFINITY, stuck = 0.0;
    double zero = 0.0;
    int found = 0;
    for (int k = 0; k < s->n_sec; k++) {
        const int i1 = summary_last(s, k);
        int i = summary_first(s, k);
        for (; i + 3 <= i1; i += 4) {
            const double w0 = node_w(s, i), w1 = node_w(s, i + 1);
            const double w2 = node_w(s, i + 2), w3 = node_w(s, i + 3);
            m0 = min_keep(w0, m0);
            m1 = min_keep(w1, m1);
            m2 = min_keep(w2, m2);
            m3 = min_keep(w3, m3);
            if (fabs(w0) < wc) stuck += len_w[i];
            if (fabs(w1) < wc) stuck += len_w[i + 1];
            if (fabs(w2) < wc) stuck += len_w[i + 2];
            if (fabs(w3) < wc) stuck += len_w[i + 3];
            if (!found) {
                found = 1;
                if (w0 == 0.0) zero = w0;
                else if (w1 == 0.0) zero = w1;
                else if (w2 == 0.0) zero = w2;
                else if (w3 == 0.0) zero = w3;
                else found = 0;
            }
        }
        for (; i <= i1; i++) {
            const double w = node_w(s, i);
            m0 = min_keep(w, m0);
            if (fabs(w) < wc) stuck += len_w[i];
            if (!found && w == 0.0) {
                found = 1;
                zero = w;
            }
        }
    }
    for (int m = 0; m < s->n_sec - 1; m++) {
        const double w = s->iface_omega[m];
        m0 = min_keep(w, m0);
        if (fabs(w) < wc) stuck += len_w[s->iface[m].node];
        if (!found && w == 0.0) {
            found = 1;
            zero = w;
        }
    }
    double wmin = min_keep(min_keep(m0, m1), min_keep(m2, m3));
    if (wmin == 0.0) wmin = zero;
    DsStringSummary r;
    r.omega_bit = ds_string_omega_bit(s);
    r.min_omega = wmin;
    r.stuck_fraction = s->len_total > 0.0 ? stuck / s->len_total : 0.0;
    return r;
}

double ds_string_omega_bit(const DsString *s)
{
    const int N = s->n_nodes - 1;
    /* off bottom alpha = beta, and the mean of two equal numbers is each of them */
    return 0.5 * (s->a[N & 1][N >> 1] + s->b[N & 1][N >> 1]);
}

double ds_string_energy(const DsString *s)
{
    const int N = s->n_nodes - 1;
    const int par = (int)(s->step & 1);
    const double dt = s->dt;
    double e = 0.0;
    /* the interior nodes of this step's parity, every second node: the same terms in the
     * same order as a loop over all nodes that skips the other parity (this is evaluated at
     * every output point); c is 0.5 * Z * dt as the term's left-to-right product forms it */
    const double *ap = s->a[par], *bp = s->b[par];
    for (int k = 0; k < s->n_sec; k++) {
        const DsSectionGrid *g = &s->grid[k];
        const double c = 0.5 * g->Z * dt;
        const int j0 = ((g->first_node + 1) & 1) == par ? 1 : 2;
        for (int j = j0; j < g->n_steps; j += 2) {
            const int i = (g->first_node + j) >> 1;
            e += c * (ap[i] * ap[i] + bp[i] * bp[i]);
        }
    }
    if (par == 0) {
        double a = s->a[0][0], b = s->b[0][0];
        e += 0.25 * s->Z_top * dt * (a * a + b * b);
    }
    if ((N & 1) == par) {
        /* (alpha^2 + beta^2)/2 = omega^2 + (tau/Z)^2; off bottom alpha = beta, so omega is
         * alpha, the torque term +0.0 and the sum the same number as 2*alpha^2 gave */
        const double a = s->a[par][N >> 1], b = s->b[par][N >> 1];
        const double w = 0.5 * (a + b), d = 0.5 * (a - b);
        const double c = 0.25 * s->grid[s->n_sec - 1].Z * dt * 2.0;
        e += c * w * w + c * d * d;
    }
    for (int m = 0; m < s->n_sec - 1; m++) {
        const Interface *f = &s->iface[m];
        const int i = f->node;
        if ((i & 1) != par) continue;
        double aL = s->a[par ^ 1][(i - 1) >> 1], bR = s->b[par ^ 1][(i + 1) >> 1];
        double aR = s->a[par][i >> 1], bL = s->b[par][i >> 1];
        e += 0.25 * dt * (f->ZL * (aL * aL + bL * bL) + f->ZR * (aR * aR + bR * bR));
    }
    return e;
}

void ds_string_set_state(DsString *s, const double *omega, const double *tau)
{
    const int N = s->n_nodes - 1;
    for (int i = 0; i <= N; i++) {
        double Z = section_Z_of_node(s, i);
        int m = iface_index(s, i);
        if (m >= 0) {
            s->iface_omega[m] = omega[i];
            s->a[i & 1][i >> 1] = omega[i] + tau[i] / s->iface[m].ZR;
            s->b[i & 1][i >> 1] = omega[i] - tau[i] / s->iface[m].ZL;
        } else {
            s->a[i & 1][i >> 1] = omega[i] + tau[i] / Z;
            s->b[i & 1][i >> 1] = omega[i] - tau[i] / Z;
        }
    }
    s->beta_top = s->b[0][0];
    s->tau_top = tau[0];
}

/* ---------------------------------------------------------------- state */

static size_t half_len(const DsString *s) { return (size_t)s->n_nodes / 2 + 2; }

size_t ds_string_state_size(const DsString *s)
{
    return (4 * half_len(s) + 6 + (DS_MAX_SECTIONS - 1)) * sizeof(double);
}

void ds_string_state_save(const DsString *s, void *buf)
{
    const size_t h = half_len(s);
    double *p = buf;
    memcpy(p, s->a[0], h * sizeof(double)); p += h;
    memcpy(p, s->a[1], h * sizeof(double)); p += h;
    memcpy(p, s->b[0], h * sizeof(double)); p += h;
    memcpy(p, s->b[1], h * sizeof(double)); p += h;
    *p++ = (double)s->step;
    *p++ = s->tau_top;
    *p++ = s->beta_top;
    *p++ = s->mu_s;
    *p++ = s->mu_k;
    *p++ = s->tau_bit;
    memcpy(p, s->iface_omega, sizeof s->iface_omega);
}

void ds_string_state_load(DsString *s, const void *buf)
{
    const size_t h = half_len(s);
    const double *p = buf;
    memcpy(s->a[0], p, h * sizeof(double)); p += h;
    memcpy(s->a[1], p, h * sizeof(double)); p += h;
    memcpy(s->b[0], p, h * sizeof(double)); p += h;
    memcpy(s->b[1], p, h * sizeof(double)); p += h;
    s->step = (long)*p++;
    s->tau_top = *p++;
    s->beta_top = *p++;
    s->mu_s = *p++;
    s->mu_k = *p++;
    s->tau_bit = *p++;
    memcpy(s->iface_omega, p, sizeof s->iface_omega);
}
