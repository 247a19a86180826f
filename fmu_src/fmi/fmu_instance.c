/* The version-neutral FMU instance (fmu_instance.h): state machine, variable access through
 * the model's table, logging, start values and reset, communication steps mapped onto the
 * model's fixed solver step, and FMU state save/restore. No FMI header: the FMI 2 and FMI 3
 * layers translate their calls onto these functions.
 *
 * Communication steps. The model advances in whole solver steps dt. A step to t+h takes the
 * solver to the first grid time at or after t+h; when t+h falls between two grid times the
 * real outputs are interpolated linearly between them, and a later step that ends before the
 * solver time interpolates again without stepping. Inputs are held over each solver step
 * (a solver step that straddles a communication point uses the inputs set before the step in
 * which it was taken); a model may instead interpolate an input over the communication
 * step, told where the step ends (FmuModel.interval). */
#include "fmu_instance.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define MAX_STEP_SIZE 1.0e6      /* [s], so that one call cannot run for days */
/* Most solver steps one communication step may take: about 2.5 s at the plant's default grid
 * (1072 nodes, 2.4 ns per node and step), so that no call blocks for minutes; a longer step
 * within MAX_STEP_SIZE is refused with the step size that fits. */
#define MAX_SOLVER_STEPS_PER_CALL 1.0e6
#define MAX_MESSAGE 2048
/* sizes are printed as %llu: the Windows C runtime (msvcrt) knows no %zu */
#define ULL(x) ((unsigned long long)(x))

struct FmuInstance {
    FmuEnv env;
    const FmuModel *m;
    FmuHost host;
    char *name;
    char *resource_dir;
    int logging_on;
    unsigned category_mask;
    int state;
    unsigned char *vars, *snap_prev, *snap_cur;
    void *model;
    double t_start, time, dt;
    long n_done;                 /* solver steps taken */
    long snap_prev_n, snap_cur_n;
    int init_current;            /* Initialization Mode: the model reflects the variables */
    /* fmu_do_steps' inner points (see there): wanted maps the variable struct's bytes to
     * "read by the loop's get", learnt from its first point (learn_wanted); while
     * inner_point, a snapshot on a grid time asks the model for those outputs only, and
     * snap_cur_partial says snap_cur holds only them */
    unsigned char *wanted;
    int learn_wanted, inner_point, snap_cur_partial;
    size_t *real_out;            /* offsets of the Real outputs, n_real_out of them */
    size_t n_real_out;
};

/* ------------------------------------------------------------------ logging */

static int category_index(const FmuModel *m, const char *category)
{
    for (size_t i = 0; i < m->n_log_categories; i++)
        if (strcmp(m->log_categories[i], category) == 0) return (int)i;
    return -1;
}

static void vlog(const FmuInstance *in, FmuStatus status, const char *category, const char *fmt,
                 va_list ap)
{
    if (!in || !in->host.log) return;
    /* Errors and warnings always reach the importer; the rest only when asked for. */
    if (status == FMU_OK) {
        int k = category_index(in->m, category);
        if (!in->logging_on || k < 0 || !(in->category_mask & (1u << k))) return;
    }
    char msg[MAX_MESSAGE];
    vsnprintf(msg, sizeof msg, fmt, ap);
    in->host.log(in->host.env, in->name ? in->name : "?", status, category, msg);
}

static void env_log(const FmuEnv *env, FmuLogStatus status, const char *category,
                    const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog((const FmuInstance *)env->host, (FmuStatus)status, category, fmt, ap);
    va_end(ap);
}

FmuStatus fmu_fail(FmuInstance *in, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(in, FMU_ERROR, "logStatusError", fmt, ap);
    va_end(ap);
    return FMU_ERROR;
}

void fmu_warn(FmuInstance *in, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(in, FMU_WARNING, "logStatusWarning", fmt, ap);
    va_end(ap);
}

void fmu_log_call(FmuInstance *in, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(in, FMU_OK, "logCalls", fmt, ap);
    va_end(ap);
}

FmuStatus fmu_discard(FmuInstance *in, const char *what)
{
    fmu_log_call(in, "%s: discard", what);
    return FMU_DISCARD;
}

int fmu_allowed(FmuInstance *in, const char *fn, unsigned states)
{
    if (!in) return 0;
    if ((unsigned)in->state & states) return 1;
    static const char *names[] = {"", "instantiated", "initialization mode", "", "step mode",
                                  "", "", "", "terminated"};
    const char *now = in->state == FMU_FAILED ? "error" : names[in->state];
    fmu_fail(in, "%s is not allowed in state '%s'", fn, now);
    if (in->state != FMU_FAILED && in->state != FMU_TERMINATED) in->state = FMU_FAILED;
    return 0;
}

/* ------------------------------------------------------------------ helpers */

static void *mem(const FmuInstance *in, size_t n) { return in->host.calloc_fn(n, 1); }
static void mem_free(const FmuInstance *in, void *p)
{
    if (p) in->host.free_fn(p);
}

static char *dup_string(const FmuInstance *in, const char *s)
{
    size_t n = strlen(s) + 1;
    char *p = mem(in, n);
    if (p) memcpy(p, s, n);
    return p;
}

static const FmuVar *find_var(const FmuInstance *in, unsigned vr)
{
    const FmuModel *m = in->m;
    /* tables are sorted by value reference */
    size_t lo = 0, hi = m->n_vars;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (m->vars[mid].vr < vr) lo = mid + 1;
        else hi = mid;
    }
    return (lo < m->n_vars && m->vars[lo].vr == vr) ? &m->vars[lo] : NULL;
}

static void set_start_values(FmuInstance *in)
{
    const FmuModel *m = in->m;
    memset(in->vars, 0, m->vars_size);
    for (size_t i = 0; i < m->n_vars; i++) {
        const FmuVar *v = &m->vars[i];
        unsigned char *p = in->vars + v->offset;
        switch (v->type) {
        case FMU_REAL: *(double *)p = v->start; break;
        case FMU_INTEGER: *(int32_t *)p = (int32_t)v->start; break;
        case FMU_ENUMERATION: *(int64_t *)p = (int64_t)v->start; break;
        case FMU_BOOLEAN: *(int *)p = (int)v->start; break;
        case FMU_STRING:
            snprintf((char *)p, m->string_capacity, "%s", v->start_string ? v->start_string : "");
            break;
        }
    }
}

static void free_model(FmuInstance *in)
{
    if (in->model) in->m->destroy(in->model, &in->env);
    in->model = NULL;
}

static void free_buffers(FmuInstance *in)
{
    mem_free(in, in->vars);
    mem_free(in, in->snap_prev);
    mem_free(in, in->snap_cur);
    mem_free(in, in->wanted);
    mem_free(in, in->real_out);
    mem_free(in, in->resource_dir);
    mem_free(in, in->name);
}

static const char *type_name(const FmuInstance *in, FmuVarType t)
{
    static const char *neutral[] = {"Real", "Integer", "Enumeration", "Boolean", "String"};
    return in->host.type_names ? in->host.type_names[t] : neutral[t];
}

/* May variable v be set now? */
static int settable(FmuInstance *in, const FmuVar *v, const char *fn)
{
    if (v->causality == FMU_PARAMETER) {
        if (in->state & (FMU_INSTANTIATED | FMU_INIT)) return 1;
        fmu_fail(in, "%s: %s is a fixed parameter; set it before leaving Initialization Mode",
                 fn, v->name);
        return 0;
    }
    if (v->causality == FMU_INPUT) {
        if (in->state & (FMU_INSTANTIATED | FMU_INIT | FMU_STEPPING)) return 1;
        fmu_fail(in, "%s: input %s cannot be set after terminate", fn, v->name);
        return 0;
    }
    fmu_fail(in, "%s: %s is not settable (it is computed by the FMU)", fn, v->name);
    return 0;
}

static const FmuVar *lookup(FmuInstance *in, unsigned vr, unsigned types, const char *fn)
{
    const FmuVar *v = find_var(in, vr);
    if (!v) {
        fmu_fail(in, "%s: unknown value reference %u", fn, vr);
        return NULL;
    }
    if (!(types & (1u << v->type))) {
        fmu_fail(in, "%s: value reference %u (%s) is of type %s", fn, vr, v->name,
                 type_name(in, v->type));
        return NULL;
    }
    return v;
}

/* ------------------------------------------------------------------ outputs */

/* The outputs at the model's current state into snap (the Real outputs; the calculated
 * parameters stay in vars). partial: only those in the wanted map (fmu_do_steps). */
static void snapshot(FmuInstance *in, unsigned char *snap, int partial)
{
    in->m->outputs(in->model, in->vars, partial ? in->wanted : NULL);
    for (size_t j = 0; j < in->n_real_out; j++) {
        const size_t at = in->real_out[j];
        memcpy(snap + at, in->vars + at, sizeof(double));
    }
}

static const char *real_output_name(const FmuInstance *in, size_t offset)
{
    for (size_t i = 0; i < in->m->n_vars; i++)
        if (in->m->vars[i].type == FMU_REAL && in->m->vars[i].offset == offset)
            return in->m->vars[i].name;
    return "?";
}

static FmuStatus publish_outputs(FmuInstance *in, double w)
{
    /* w = weight of the later snapshot; both snapshots hold real outputs only */
    for (size_t j = 0; j < in->n_real_out; j++) {
        const size_t at = in->real_out[j];
        double a, b;
        memcpy(&a, in->snap_prev + at, sizeof a);
        memcpy(&b, in->snap_cur + at, sizeof b);
        double x = w >= 1.0 ? b : (1.0 - w) * a + w * b;
        if (!isfinite(x)) {
            in->state = FMU_FAILED;
            return fmu_fail(in, "output %s is not finite (%g) at t = %g s; the step is rejected",
                            real_output_name(in, at), x, in->time);
        }
        memcpy(in->vars + at, &x, sizeof x);
    }
    return FMU_OK;
}

/* ------------------------------------------------------------------ life cycle */

const FmuModel *fmu_instance_model(const FmuInstance *in) { return in->m; }
const char *fmu_instance_name(const FmuInstance *in) { return in->name; }
double fmu_instance_time(const FmuInstance *in) { return in->time; }
int fmu_instance_state(const FmuInstance *in) { return in->state; }

FmuStatus fmu_set_debug_logging(FmuInstance *in, const char *fn, int on, size_t n,
                                const char *const categories[])
{
    if (!fmu_allowed(in, fn, FMU_ANY)) return FMU_ERROR;
    in->logging_on = on ? 1 : 0;
    if (n == 0) {
        in->category_mask = ~0u;
        return FMU_OK;
    }
    if (!categories) return fmu_fail(in, "%s: categories is NULL", fn);
    in->category_mask = 0;
    for (size_t i = 0; i < n; i++) {
        int k = categories[i] ? category_index(in->m, categories[i]) : -1;
        if (k < 0)
            return fmu_fail(in, "%s: unknown log category '%s'", fn,
                            categories[i] ? categories[i] : "(null)");
        in->category_mask |= 1u << k;
    }
    return FMU_OK;
}

FmuInstance *fmu_instantiate(const FmuHost *host, const char *fn, const char *instance_name,
                             const char *token, const char *resource_dir, int logging_on)
{
    if (!host || !host->calloc_fn || !host->free_fn) return NULL;
    const FmuModel *m = fmu_model();
    FmuInstance tmp;
    memset(&tmp, 0, sizeof tmp);
    tmp.m = m;
    tmp.host = *host;
    tmp.name = (char *)(instance_name ? instance_name : "?");
    tmp.env.host = &tmp;
    if (!instance_name || !*instance_name) {
        fmu_fail(&tmp, "%s: instanceName is empty", fn);
        return NULL;
    }
    if (!token || strcmp(token, m->guid) != 0) {
        fmu_fail(&tmp, "%s: GUID '%s' does not match %s's '%s'", fn, token ? token : "(null)",
                 m->name, m->guid);
        return NULL;
    }
    FmuInstance *in = host->calloc_fn(1, sizeof(FmuInstance));
    if (!in) {
        fmu_fail(&tmp, "%s: out of memory", fn);
        return NULL;
    }
    in->m = m;
    in->host = *host;
    in->env.host = in;
    in->env.log = env_log;
    in->env.calloc_fn = host->calloc_fn;
    in->env.free_fn = host->free_fn;
    in->logging_on = logging_on ? 1 : 0;
    in->category_mask = ~0u;
    in->name = dup_string(in, instance_name);
    if (resource_dir) {
        in->resource_dir = dup_string(in, resource_dir);
        if (in->resource_dir) {
            size_t k = strlen(in->resource_dir);
            while (k > 1 && (in->resource_dir[k - 1] == '/' || in->resource_dir[k - 1] == '\\'))
                in->resource_dir[--k] = '\0';
        }
    }
    in->env.resource_dir = in->resource_dir;
    in->vars = mem(in, m->vars_size);
    in->snap_prev = mem(in, m->vars_size);
    in->snap_cur = mem(in, m->vars_size);
    in->wanted = mem(in, m->vars_size);
    for (size_t i = 0; i < m->n_vars; i++)
        in->n_real_out += m->vars[i].type == FMU_REAL && m->vars[i].causality == FMU_OUTPUT;
    in->real_out = mem(in, (in->n_real_out ? in->n_real_out : 1) * sizeof(size_t));
    if (!in->name || (resource_dir && !in->resource_dir) || !in->vars || !in->snap_prev ||
        !in->snap_cur || !in->wanted || !in->real_out) {
        fmu_fail(in, "%s: out of memory", fn);
        free_buffers(in);
        host->free_fn(in);
        return NULL;
    }
    for (size_t i = 0, j = 0; i < m->n_vars; i++)
        if (m->vars[i].type == FMU_REAL && m->vars[i].causality == FMU_OUTPUT)
            in->real_out[j++] = m->vars[i].offset;
    set_start_values(in);
    in->state = FMU_INSTANTIATED;
    fmu_log_call(in, "%s: %s, resources '%s'", fn, m->name,
                 in->resource_dir ? in->resource_dir : "(none)");
    return in;
}

void fmu_free_instance(FmuInstance *in)
{
    if (!in) return;
    fmu_log_call(in, "free instance");
    free_model(in);
    free_buffers(in);
    in->host.free_fn(in);
}

FmuStatus fmu_setup(FmuInstance *in, const char *fn, double start_time)
{
    if (!fmu_allowed(in, fn, FMU_INSTANTIATED)) return FMU_ERROR;
    if (!isfinite(start_time)) return fmu_fail(in, "%s: startTime is not finite", fn);
    in->t_start = start_time;
    in->time = start_time;
    fmu_log_call(in, "%s: startTime = %g", fn, start_time);
    return FMU_OK;
}

FmuStatus fmu_enter_initialization(FmuInstance *in, const char *fn)
{
    if (!fmu_allowed(in, fn, FMU_INSTANTIATED)) return FMU_ERROR;
    in->state = FMU_INIT;
    in->init_current = 0;
    fmu_log_call(in, "%s", fn);
    return FMU_OK;
}

/* Build the model from the variables set so far and publish its outputs and calculated
 * parameters at the start time. */
static FmuStatus build_model(FmuInstance *in, const char *fn)
{
    in->init_current = 0;
    free_model(in);
    in->model = in->m->create(in->vars, &in->env);
    if (!in->model)
        return fmu_fail(in, "%s: %s could not be initialised (see the message above)", fn,
                        in->m->name);
    in->dt = in->m->solver_step(in->model);
    in->n_done = 0;
    snapshot(in, in->snap_cur, 0);
    in->snap_cur_partial = 0;
    memcpy(in->snap_prev, in->snap_cur, in->m->vars_size);
    in->snap_prev_n = in->snap_cur_n = 0;
    FmuStatus st = publish_outputs(in, 1.0);
    if (st == FMU_OK) in->init_current = 1;
    return st;
}

FmuStatus fmu_exit_initialization(FmuInstance *in, const char *fn)
{
    if (!fmu_allowed(in, fn, FMU_INIT)) return FMU_ERROR;
    if (!in->init_current || !in->model) {
        FmuStatus st = build_model(in, fn);
        if (st != FMU_OK) {
            in->state = FMU_FAILED;
            return st;
        }
    }
    in->init_current = 0;
    in->state = FMU_STEPPING;
    fmu_log_call(in, "%s: solver step %g s", fn, in->dt);
    return FMU_OK;
}

FmuStatus fmu_terminate(FmuInstance *in, const char *fn)
{
    if (!fmu_allowed(in, fn, FMU_STEPPING)) return FMU_ERROR;
    in->state = FMU_TERMINATED;
    fmu_log_call(in, "%s", fn);
    return FMU_OK;
}

FmuStatus fmu_reset(FmuInstance *in, const char *fn)
{
    if (!fmu_allowed(in, fn, FMU_ANY)) return FMU_ERROR;
    free_model(in);
    set_start_values(in);
    memset(in->snap_prev, 0, in->m->vars_size);
    memset(in->snap_cur, 0, in->m->vars_size);
    in->t_start = in->time = in->dt = 0.0;
    in->n_done = in->snap_prev_n = in->snap_cur_n = 0;
    in->snap_cur_partial = 0;
    in->init_current = 0;
    in->state = FMU_INSTANTIATED;
    fmu_log_call(in, "%s", fn);
    return FMU_OK;
}

/* ------------------------------------------------------------------ get / set */

FmuStatus fmu_access_begin(FmuInstance *in, const char *fn, int set, size_t n, const void *vr,
                           const void *values)
{
    /* Gets only from Initialization Mode on (FMI 2 and 3 state machines): before it the
     * outputs and calculated parameters are not computed and would read as 0. */
    const unsigned states = set ? (FMU_INSTANTIATED | FMU_INIT | FMU_STEPPING | FMU_TERMINATED)
                                : (FMU_INIT | FMU_STEPPING | FMU_TERMINATED | FMU_FAILED);
    if (!set && in && in->state == FMU_INSTANTIATED) {
        fmu_fail(in, "%s is not allowed in state 'instantiated': the values are computed from "
                     "Initialization Mode on (call EnterInitializationMode first)", fn);
        in->state = FMU_FAILED;
        return FMU_ERROR;
    }
    if (!fmu_allowed(in, fn, states)) return FMU_ERROR;
    if (n > 0 && (!vr || !values)) return fmu_fail(in, "%s: NULL array", fn);
    if (set) in->init_current = 0;
    return FMU_OK;
}

FmuStatus fmu_get(FmuInstance *in, const char *fn, unsigned vr, unsigned types, FmuValue *out)
{
    const FmuVar *v = lookup(in, vr, types, fn);
    if (!v) return FMU_ERROR;
    /* In Initialization Mode the outputs and calculated parameters (the XML's initial
     * unknowns) are computed on demand from the parameters set so far, as leaving the mode
     * will compute them: a get of one of them builds the model (once until the next set). */
    if (in->state == FMU_INIT && !in->init_current &&
        (v->causality == FMU_OUTPUT || v->causality == FMU_CALCULATED_PARAMETER)) {
        if (build_model(in, fn) != FMU_OK) return FMU_ERROR;
    }
    const unsigned char *p = in->vars + v->offset;
    if (in->learn_wanted) in->wanted[v->offset] = 1;
    switch (v->type) {
    case FMU_REAL: out->real = *(const double *)p; break;
    case FMU_INTEGER: out->integer = *(const int32_t *)p; break;
    case FMU_ENUMERATION: out->integer = *(const int64_t *)p; break;
    case FMU_BOOLEAN: out->boolean = *(const int *)p; break;
    case FMU_STRING: out->string = (const char *)p; break;
    }
    return FMU_OK;
}

FmuStatus fmu_set(FmuInstance *in, const char *fn, unsigned vr, unsigned types,
                  const FmuValue *value)
{
    const FmuVar *v = lookup(in, vr, types, fn);
    if (!v || !settable(in, v, fn)) return FMU_ERROR;
    unsigned char *p = in->vars + v->offset;
    switch (v->type) {
    case FMU_REAL: {
        const double x = value->real;
        if (!isfinite(x)) return fmu_fail(in, "%s: %s = %g is not finite", fn, v->name, x);
        if (x < v->min)
            return fmu_fail(in, "%s: %s = %g is below its minimum %g", fn, v->name, x, v->min);
        if (x > v->max)
            return fmu_fail(in, "%s: %s = %g is above its maximum %g", fn, v->name, x, v->max);
        *(double *)p = x;
        break;
    }
    case FMU_INTEGER:
    case FMU_ENUMERATION: {
        const int64_t x = value->integer;
        if ((double)x < v->min)
            return fmu_fail(in, "%s: %s = %lld is below its minimum %g", fn, v->name,
                            (long long)x, v->min);
        if ((double)x > v->max)
            return fmu_fail(in, "%s: %s = %lld is above its maximum %g", fn, v->name,
                            (long long)x, v->max);
        if (v->type == FMU_INTEGER) *(int32_t *)p = (int32_t)x;
        else *(int64_t *)p = x;
        break;
    }
    case FMU_BOOLEAN: *(int *)p = value->boolean ? 1 : 0; break;
    case FMU_STRING: {
        if (!value->string) return fmu_fail(in, "%s: %s is NULL", fn, v->name);
        size_t n = strlen(value->string);
        if (n >= in->m->string_capacity)
            return fmu_fail(in, "%s: %s is %llu characters long, above the limit %llu", fn,
                            v->name, ULL(n), ULL(in->m->string_capacity - 1));
        memcpy(p, value->string, n + 1);
        break;
    }
    }
    return FMU_OK;
}

/* ------------------------------------------------------------------ stepping */

FmuStatus fmu_do_step(FmuInstance *in, const char *fn, double t, double h)
{
    if (!fmu_allowed(in, fn, FMU_STEPPING)) return FMU_ERROR;
    if (!isfinite(t) || !isfinite(h))
        return fmu_fail(in, "%s: currentCommunicationPoint and communicationStepSize must be "
                            "finite", fn);
    if (!(h > 0.0)) return fmu_fail(in, "%s: communicationStepSize = %g s must be > 0", fn, h);
    if (h > MAX_STEP_SIZE)
        return fmu_fail(in, "%s: communicationStepSize = %g s is above the limit %g s", fn, h,
                        MAX_STEP_SIZE);
    const double tol = 1e-9 * fmax(1.0, fabs(in->time));
    if (fabs(t - in->time) > tol)
        return fmu_fail(in, "%s: currentCommunicationPoint = %.17g s does not match the FMU "
                            "time %.17g s",
                        fn, t, in->time);
    /* from the master's time, not the sum of the steps: a long run at a fixed step (the master
     * computing k*h) would otherwise drift past the tolerance above */
    const double t_end = t + h;
    const double steps = (t_end - in->t_start) / in->dt;
    /* checked in double before the counts become longs (32 bits on Windows) */
    if (steps - (double)in->n_done > MAX_SOLVER_STEPS_PER_CALL)
        return fmu_fail(in,
                        "%s: communicationStepSize = %g s needs %.3g solver steps of %g s; one "
                        "call takes at most %.0f (give steps of at most %g s)",
                        fn, h, steps - (double)in->n_done, in->dt, MAX_SOLVER_STEPS_PER_CALL,
                        MAX_SOLVER_STEPS_PER_CALL * in->dt);
    /* a target within 1e-6 of a grid time is on the grid: no interpolation, no extra step */
    long n_target = (long)ceil(steps - 1e-6);
    double frac = steps - (double)(n_target - 1); /* weight of grid time n_target */
    const int on_grid = fabs(steps - (double)n_target) <= 1e-6;
    if (on_grid) frac = 1.0;
    if (in->m->interval)
        in->m->interval(in->model, in->vars,
                        on_grid ? (double)(n_target - in->n_done) : steps - (double)in->n_done);
    while (in->n_done < n_target) {
        if (in->n_done == n_target - 1 && !on_grid) {
            snapshot(in, in->snap_prev, 0);
            in->snap_prev_n = in->n_done;
        }
        in->m->step(in->model, in->vars);
        in->n_done++;
    }
    /* partial only on a grid time: the point's outputs are then snap_cur's alone, and
     * snap_cur (the model's current state) can be completed later; snap_prev is never
     * partial */
    const int partial = in->inner_point && on_grid;
    if (in->snap_cur_n != in->n_done || (in->snap_cur_partial && !partial)) {
        snapshot(in, in->snap_cur, partial);
        in->snap_cur_n = in->n_done;
        in->snap_cur_partial = partial;
    }
    if (!on_grid && in->snap_prev_n != n_target - 1) {
        /* cannot happen: a target off the grid always has its previous grid time saved */
        in->state = FMU_FAILED;
        return fmu_fail(in, "%s: internal error, no output snapshot at step %ld", fn,
                        n_target - 1);
    }
    in->time = t_end;
    return publish_outputs(in, frac);
}

/* One call's status into the loop's worst; 1 when it ends the loop (above Warning), naming
 * the call in *failed. */
static int steps_status(FmuStatus st, int which, FmuStatus *worst, int *failed)
{
    if (st > FMU_WARNING) {
        if (failed) *failed = which;
        *worst = st;
        return 1;
    }
    if (st > *worst) *worst = st;
    return 0;
}

static FmuStatus steps_loop(FmuInstance *in, const FmuStepCalls *calls, double t0, double h,
                            size_t n, size_t k, const unsigned in_vr[], const double u[],
                            size_t m, const unsigned out_vr[], double y[], size_t *done,
                            int *failed)
{
    FmuStatus worst = FMU_OK;
    memset(in->wanted, 0, in->m->vars_size);
    for (size_t i = 0; i < n; i++) {
        if (k > 0 && steps_status(calls->set_real(calls->layer, in_vr, k, u + i * k),
                                  FMU_STEPS_SET, &worst, failed))
            return worst;
        in->inner_point = i > 0 && i + 1 < n;
        /* t0 + i*h, as a master computes it: no sum of steps that drifts */
        if (steps_status(calls->do_step(calls->layer, t0 + (double)i * h, h), FMU_STEPS_STEP,
                         &worst, failed))
            return worst;
        in->learn_wanted = i == 0;
        if (m > 0 && steps_status(calls->get_real(calls->layer, out_vr, m, y + i * m),
                                  FMU_STEPS_GET, &worst, failed))
            return worst;
        in->learn_wanted = 0;
        if (done) *done = i + 1;
    }
    return worst;
}

/* The loop of fmu_do_steps: through the layer's calls, not fmu_set/fmu_do_step/fmu_get
 * directly, so that each step is exactly the importer's fmiXSetReal/DoStep/GetReal sequence of
 * that FMI version (its value references, its argument checks, its messages).
 *
 * Its inner points (all but the first and the last) cannot be read by anyone but the loop's
 * own get: so there the model computes only the outputs that get reads (learnt at the first
 * point), on a grid time (fmu_do_step). An output that costs a pass over the whole string
 * (energy, stuck_fraction, min_omega) is then not computed at the points where it is not
 * read. The last point is complete, and so is the point the loop stops at when it fails:
 * what an importer can read after the call is what the standard calls would have given. */
FmuStatus fmu_do_steps(FmuInstance *in, const char *fn, const FmuStepCalls *calls, double t0,
                       double h, size_t n, size_t k, const unsigned in_vr[], const double u[],
                       size_t m, const unsigned out_vr[], double y[], size_t *done,
                       int *failed)
{
    if (done) *done = 0;
    if (failed) *failed = FMU_STEPS_NONE;
    if (!in || !calls || !calls->set_real || !calls->do_step || !calls->get_real)
        return FMU_ERROR;
    /* checked before the first step: a NULL array would otherwise fail only after steps */
    if ((k > 0 && (!in_vr || !u)) || (m > 0 && (!out_vr || !y)))
        return fmu_fail(in, "%s: NULL array (k = %llu inputs, m = %llu outputs)", fn, ULL(k),
                        ULL(m));
    const FmuStatus worst =
        steps_loop(in, calls, t0, h, n, k, in_vr, u, m, out_vr, y, done, failed);
    in->inner_point = in->learn_wanted = 0;
    if (in->snap_cur_partial) {
        /* stopped after an inner point (a refused input): complete it. It was on a grid
         * time, so snap_cur alone is the published point. */
        snapshot(in, in->snap_cur, 0);
        in->snap_cur_partial = 0;
        if (in->state != FMU_FAILED) (void)publish_outputs(in, 1.0);
    }
    if (worst <= FMU_WARNING)
        fmu_log_call(in, "%s: %llu steps of %g s from t = %g s", fn, ULL(n), h, t0);
    return worst;
}

/* ------------------------------------------------------------------ FMU state
 *
 * A state is one flat, pointer-free blob, the same in memory and serialised:
 *   header (magic, format version, total size, GUID) | instance scalars | variables |
 *   two output snapshots | the model's dynamic state.
 * Its layout depends on the model's grid, so a blob is only accepted by an instance whose
 * initialised model has the same state size (same parameters). */

#define STATE_MAGIC 0x53554D46u /* "FMUS" */
#define STATE_VERSION 2u         /* 2: Enumerations stored as Int64 */
#define GUID_BYTES 64

typedef struct StateHeader {
    uint32_t magic, version;
    uint64_t total_size;
    char guid[GUID_BYTES];
    int32_t layer_state, pad;
    double t_start, time, dt;
    int64_t n_done, snap_prev_n, snap_cur_n;
    uint64_t model_size;
    uint64_t checksum; /* 64-bit FNV-1a of the whole blob with this field zero */
} StateHeader;

typedef struct StateBox {
    size_t size;
    unsigned char data[];
} StateBox;

static uint64_t blob_checksum(const unsigned char *buf, size_t size)
{
    /* hash with the checksum field taken as zero */
    const size_t at = offsetof(StateHeader, checksum);
    static const unsigned char zero[sizeof(uint64_t)] = {0};
    uint64_t h = 1469598103934665603ull;
    const unsigned char *parts[3] = {buf, zero, buf + at + sizeof(uint64_t)};
    const size_t lens[3] = {at, sizeof(uint64_t), size - at - sizeof(uint64_t)};
    for (int k = 0; k < 3; k++) {
        for (size_t i = 0; i < lens[k]; i++) {
            h ^= parts[k][i];
            h *= 1099511628211ull;
        }
    }
    return h;
}

static size_t state_bytes(const FmuInstance *in, size_t *model_size)
{
    size_t ms = in->model ? in->m->state_size(in->model) : 0;
    if (model_size) *model_size = ms;
    return sizeof(StateHeader) + 3 * in->m->vars_size + ms;
}

static void state_write(const FmuInstance *in, unsigned char *buf)
{
    size_t ms;
    StateHeader h;
    memset(&h, 0, sizeof h);
    h.magic = STATE_MAGIC;
    h.version = STATE_VERSION;
    h.total_size = state_bytes(in, &ms);
    snprintf(h.guid, sizeof h.guid, "%s", in->m->guid);
    h.layer_state = (int32_t)in->state;
    h.t_start = in->t_start;
    h.time = in->time;
    h.dt = in->dt;
    h.n_done = in->n_done;
    h.snap_prev_n = in->snap_prev_n;
    h.snap_cur_n = in->snap_cur_n;
    h.model_size = ms;
    unsigned char *p = buf;
    memcpy(p, &h, sizeof h); p += sizeof h;
    memcpy(p, in->vars, in->m->vars_size); p += in->m->vars_size;
    memcpy(p, in->snap_prev, in->m->vars_size); p += in->m->vars_size;
    memcpy(p, in->snap_cur, in->m->vars_size); p += in->m->vars_size;
    if (ms) in->m->state_save(in->model, p);
    h.checksum = blob_checksum(buf, (size_t)h.total_size);
    memcpy(buf + offsetof(StateHeader, checksum), &h.checksum, sizeof h.checksum);
}

static FmuStatus state_read(FmuInstance *in, const unsigned char *buf, size_t size, const char *fn)
{
    StateHeader h;
    if (size < sizeof h) return fmu_fail(in, "%s: state of %llu bytes is too short", fn, ULL(size));
    memcpy(&h, buf, sizeof h);
    if (h.magic != STATE_MAGIC) return fmu_fail(in, "%s: not an FMU state of this model", fn);
    if (h.version != STATE_VERSION)
        return fmu_fail(in, "%s: state format version %u, this FMU reads version %u", fn,
                        (unsigned)h.version, STATE_VERSION);
    h.guid[GUID_BYTES - 1] = '\0';
    if (strcmp(h.guid, in->m->guid) != 0)
        return fmu_fail(in, "%s: state of model GUID '%s', this is '%s'", fn, h.guid, in->m->guid);
    if (h.total_size != size)
        return fmu_fail(in, "%s: state declares %llu bytes but has %llu", fn,
                        ULL(h.total_size), ULL(size));
    if (blob_checksum(buf, size) != h.checksum)
        return fmu_fail(in, "%s: state checksum does not match: the state is corrupted", fn);
    if (h.layer_state != FMU_STEPPING && h.layer_state != FMU_INSTANTIATED &&
        h.layer_state != FMU_INIT && h.layer_state != FMU_TERMINATED)
        return fmu_fail(in, "%s: state holds an invalid instance state %d", fn, (int)h.layer_state);
    const unsigned char *p = buf + sizeof h;
    const size_t vs = in->m->vars_size;
    if (h.model_size > 0) {
        /* rebuild the model from the saved parameters, then check its state size */
        if (size != sizeof h + 3 * vs + h.model_size)
            return fmu_fail(in, "%s: state size does not add up", fn);
        unsigned char *saved_vars = mem(in, vs);
        if (!saved_vars) return fmu_fail(in, "%s: out of memory", fn);
        memcpy(saved_vars, p, vs);
        void *model = in->m->create(saved_vars, &in->env);
        if (!model) {
            mem_free(in, saved_vars);
            return fmu_fail(in, "%s: the state's parameters do not build a model", fn);
        }
        if (in->m->state_size(model) != h.model_size) {
            in->m->destroy(model, &in->env);
            mem_free(in, saved_vars);
            return fmu_fail(in, "%s: state holds %llu model bytes, its parameters need %llu", fn,
                            ULL(h.model_size), ULL(in->m->state_size(model)));
        }
        const double dt = in->m->solver_step(model);
        const double tol = 1e-9 * fmax(1.0, fabs(h.time));
        if (h.dt != dt || h.n_done < 0 || h.snap_prev_n < 0 || h.snap_cur_n != h.n_done ||
            h.snap_prev_n > h.n_done || h.t_start + h.n_done * dt < h.time - tol ||
            (h.n_done > 0 && h.t_start + (h.n_done - 1) * dt >= h.time + tol)) {
            in->m->destroy(model, &in->env);
            mem_free(in, saved_vars);
            return fmu_fail(in, "%s: the state's time %g s, step %g s and step count %lld do "
                                "not agree",
                            fn, h.time, h.dt, (long long)h.n_done);
        }
        in->m->state_load(model, p + 3 * vs);
        free_model(in);
        in->model = model;
        mem_free(in, saved_vars);
    } else {
        if (size != sizeof h + 3 * vs) return fmu_fail(in, "%s: state size does not add up", fn);
        free_model(in);
    }
    memcpy(in->vars, p, vs);
    memcpy(in->snap_prev, p + vs, vs);
    memcpy(in->snap_cur, p + 2 * vs, vs);
    in->state = (int)h.layer_state;
    in->t_start = h.t_start;
    in->time = h.time;
    in->dt = h.dt;
    in->n_done = (long)h.n_done;
    in->snap_prev_n = (long)h.snap_prev_n;
    in->snap_cur_n = (long)h.snap_cur_n;
    in->init_current = 0;
    return FMU_OK;
}

FmuStatus fmu_get_state(FmuInstance *in, const char *fn, void **state)
{
    if (!fmu_allowed(in, fn, FMU_INSTANTIATED | FMU_INIT | FMU_STEPPING | FMU_TERMINATED))
        return FMU_ERROR;
    if (!state) return fmu_fail(in, "%s: FMUstate is NULL", fn);
    size_t n = state_bytes(in, NULL);
    StateBox *box = *state;
    if (box && box->size != n) {
        mem_free(in, box);
        box = NULL;
    }
    if (!box) box = mem(in, sizeof(StateBox) + n);
    if (!box) return fmu_fail(in, "%s: out of memory for %llu bytes", fn, ULL(n));
    box->size = n;
    state_write(in, box->data);
    *state = box;
    return FMU_OK;
}

FmuStatus fmu_set_state(FmuInstance *in, const char *fn, const void *state)
{
    /* also from the error state: restarting from a stored state is the way out of an error */
    if (!fmu_allowed(in, fn, FMU_ANY)) return FMU_ERROR;
    if (!state) return fmu_fail(in, "%s: FMUstate is NULL", fn);
    const StateBox *box = state;
    return state_read(in, box->data, box->size, fn);
}

FmuStatus fmu_free_state(FmuInstance *in, const char *fn, void **state)
{
    if (!fmu_allowed(in, fn, FMU_ANY)) return FMU_ERROR;
    if (state && *state) {
        mem_free(in, *state);
        *state = NULL;
    }
    return FMU_OK;
}

FmuStatus fmu_serialized_state_size(FmuInstance *in, const char *fn, const void *state,
                                    size_t *size)
{
    if (!fmu_allowed(in, fn, FMU_ANY)) return FMU_ERROR;
    if (!state || !size) return fmu_fail(in, "%s: NULL argument", fn);
    *size = ((const StateBox *)state)->size;
    return FMU_OK;
}

FmuStatus fmu_serialize_state(FmuInstance *in, const char *fn, const void *state,
                              unsigned char *buf, size_t size)
{
    if (!fmu_allowed(in, fn, FMU_ANY)) return FMU_ERROR;
    if (!state || !buf) return fmu_fail(in, "%s: NULL argument", fn);
    const StateBox *box = state;
    if (size < box->size)
        return fmu_fail(in, "%s: buffer of %llu bytes, the state needs %llu", fn, ULL(size),
                        ULL(box->size));
    memcpy(buf, box->data, box->size);
    return FMU_OK;
}

FmuStatus fmu_deserialize_state(FmuInstance *in, const char *fn, const unsigned char *buf,
                                size_t size, void **state)
{
    if (!fmu_allowed(in, fn, FMU_ANY)) return FMU_ERROR;
    if (!buf || !state) return fmu_fail(in, "%s: NULL argument", fn);
    StateHeader h;
    if (size < sizeof h) return fmu_fail(in, "%s: %llu bytes is too short", fn, ULL(size));
    memcpy(&h, buf, sizeof h);
    if (h.magic != STATE_MAGIC || h.version != STATE_VERSION || h.total_size != size)
        return fmu_fail(in, "%s: not a version-%u state of %llu bytes", fn, STATE_VERSION,
                        ULL(size));
    if (blob_checksum(buf, size) != h.checksum)
        return fmu_fail(in, "%s: state checksum does not match: the state is corrupted", fn);
    h.guid[GUID_BYTES - 1] = '\0';
    if (strcmp(h.guid, in->m->guid) != 0)
        return fmu_fail(in, "%s: state of model GUID '%s', this is '%s'", fn, h.guid,
                        in->m->guid);
    StateBox *box = mem(in, sizeof(StateBox) + size);
    if (!box) return fmu_fail(in, "%s: out of memory", fn);
    box->size = size;
    memcpy(box->data, buf, size);
    if (*state) mem_free(in, *state);
    *state = box;
    return FMU_OK;
}
