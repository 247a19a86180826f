#include "model_common.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int model_string_config(DsStringConfig *cfg, const ModelStringParams *p, char *err,
                        size_t errlen)
{
    static const char *mid_names[6] = {"midSection[1]", "midSection[2]", "midSection[3]",
                                       "midSection[4]", "midSection[5]", "midSection[6]"};
    memset(cfg, 0, sizeof *cfg);
    if (p->n_mid < 0 || p->n_mid > 6) {
        snprintf(err, errlen, "nMidSections = %d is outside [0, 6]", p->n_mid);
        return -1;
    }
    double below = p->bha.length;
    for (int k = 0; k < p->n_mid; k++) below += p->mid[k].length;
    if (!isfinite(p->bit_depth) || !(p->bit_depth > below)) {
        snprintf(err, errlen,
                 "bitDepth = %g m must exceed the sections below the drill pipe (bha.length "
                 "plus intermediate sections = %g m)",
                 p->bit_depth, below);
        return -1;
    }
    int k = 0;
    cfg->sec[k] = p->pipe;
    cfg->sec[k].length = p->bit_depth - below;
    cfg->sec_name[k++] = "pipe";
    for (int j = 0; j < p->n_mid; j++) {
        cfg->sec[k] = p->mid[j];
        cfg->sec_name[k++] = mid_names[j];
    }
    cfg->sec[k] = p->bha;
    cfg->sec_name[k++] = "bha";
    cfg->n_sections = k;
    cfg->omega_c = p->omega_c;
    cfg->k_t = p->k_t;
    cfg->normal_force = (DsNormalForceModel)p->normal_force_model;
    cfg->mud_density = p->mud_density;
    cfg->n_cells = p->n_cells;
    cfg->mu_s = p->mu_s;
    cfg->mu_k = p->mu_k;
    cfg->sync_step = MODEL_SYNC_STEP;
    return 0;
}

static int is_absolute(const char *p)
{
    if (p[0] == '/' || p[0] == '\\') return 1;
    return ((p[0] >= 'A' && p[0] <= 'Z') || (p[0] >= 'a' && p[0] <= 'z')) && p[1] == ':';
}

int model_load_survey(DsSurvey *survey, const char *survey_file, const FmuEnv *env,
                      const DsAllocator *al, char *err, size_t errlen)
{
    if (!survey_file[0]) {
        env->log(env, FMU_LOG_OK, "logEvents", "survey: built-in Well B");
        return ds_survey_builtin_wellb(survey, al, err, errlen);
    }
    if (!is_absolute(survey_file) && env->resource_dir) {
        char path[2200];
        int n = snprintf(path, sizeof path, "%s/%s", env->resource_dir, survey_file);
        if (n > 0 && (size_t)n < sizeof path) {
            FILE *f = fopen(path, "r");
            if (f) {
                fclose(f);
                env->log(env, FMU_LOG_OK, "logEvents", "survey: %s", path);
                return ds_survey_read_csv(survey, path, al, err, errlen);
            }
        }
    }
    env->log(env, FMU_LOG_OK, "logEvents", "survey: %s", survey_file);
    return ds_survey_read_csv(survey, survey_file, al, err, errlen);
}

void model_destroy(void *model, ModelRelease *release)
{
    ModelBase *b = model;
    if (!b) return;
    release(b);
    ds_survey_free(&b->survey, &b->al);
    b->al.free_fn(b);
}

void *model_create(const FmuEnv *env, size_t size, const ModelStringParams *sp,
                   const void *vars, ModelBuild *build, ModelRelease *release)
{
    char err[1200];
    ModelBase *b = env->calloc_fn(1, size);
    if (!b) {
        env->log(env, FMU_LOG_ERROR, "logStatusError", "out of memory");
        return NULL;
    }
    b->al.calloc_fn = env->calloc_fn;
    b->al.free_fn = env->free_fn;
    DsStringConfig cfg;
    if (model_string_config(&cfg, sp, err, sizeof err) != 0 ||
        build(b, &cfg, vars, env, err, sizeof err) != 0) {
        env->log(env, FMU_LOG_ERROR, "logStatusError", "%s", err);
        model_destroy(b, release);
        return NULL;
    }
    return b;
}

void model_log_grid(const DsString *s, const FmuEnv *env)
{
    env->log(env, FMU_LOG_OK, "logEvents", "grid: %d nodes, solver step %.6g s, step loop %s",
             ds_string_n_nodes(s), ds_string_dt(s), ds_simd_name(ds_string_simd(s)));
    for (int k = 0; k < ds_string_n_sections(s); k++) {
        const DsSectionGrid *g = ds_string_section(s, k);
        double true_len = ds_string_node_md(s, g->first_node + g->n_steps) -
                          ds_string_node_md(s, g->first_node);
        env->log(env, FMU_LOG_OK, "logEvents",
                 "section %d: %d steps of %.4g m, waves see %.4f m for %.4f m (error %.3g m, "
                 "below half a step)",
                 k + 1, g->n_steps, g->dx, g->length_model, true_len, g->length_model - true_len);
    }
}

void model_grid_facts(const DsString *s, double *solver_step, int *n_nodes,
                      double *length_model, double *travel_time)
{
    *solver_step = ds_string_dt(s);
    *n_nodes = ds_string_n_nodes(s);
    double len = 0.0;
    for (int k = 0; k < ds_string_n_sections(s); k++) len += ds_string_section(s, k)->length_model;
    *length_model = len;
    *travel_time = (ds_string_n_nodes(s) - 1) * ds_string_dt(s);
}

void model_summary_if(const DsString *s, int wanted, double *min_omega, double *stuck_fraction)
{
    if (!wanted) return;
    const DsStringSummary q = ds_string_summary(s);
    *min_omega = q.min_omega;
    *stuck_fraction = q.stuck_fraction;
}
