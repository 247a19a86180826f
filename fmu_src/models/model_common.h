/* Mapping shared by the models that carry a drill string (DrillString, FrictionObserver):
 * the string layout from bitDepth and the section parameters, the survey, grid facts. */
#ifndef MODEL_COMMON_H
#define MODEL_COMMON_H

#include <stddef.h>

#include "drillstring.h"
#include "fmu_model.h"
#include "survey.h"

/* The solver step divides this, the DefaultExperiment step (and a 100 Hz sample). */
#define MODEL_SYNC_STEP 0.01

/* The string and friction-model parameters as both models' XML name them (a test checks that
 * the two XML blocks agree), so one macro reads them from either generated variable struct;
 * the friction factors, named differently in each, are the macro's mu_s and mu_k. */
typedef struct ModelStringParams {
    double bit_depth;     /* bitDepth [m] */
    DsSection pipe;       /* its length is ignored: the drill pipe fills bitDepth */
    DsSection mid[6];
    int n_mid;
    DsSection bha;
    double omega_c, k_t, mud_density;
    int normal_force_model, n_cells;
    double mu_s, mu_k;
} ModelStringParams;

#define MODEL_SECTION_(v, p) {(v)->p##_length, (v)->p##_od, (v)->p##_id, (v)->p##_G, (v)->p##_rho}
#define MODEL_STRING_PARAMS(v, mu_s, mu_k)                                                         \
    ((ModelStringParams){(v)->bitDepth,                                                      \
                         {0.0, (v)->pipe_od, (v)->pipe_id, (v)->pipe_G, (v)->pipe_rho},      \
                         {MODEL_SECTION_(v, midSection_1), MODEL_SECTION_(v, midSection_2),  \
                          MODEL_SECTION_(v, midSection_3), MODEL_SECTION_(v, midSection_4),  \
                          MODEL_SECTION_(v, midSection_5), MODEL_SECTION_(v, midSection_6)}, \
                         (v)->nMidSections,                                                  \
                         MODEL_SECTION_(v, bha),                                             \
                         (v)->omega_c,                                                       \
                         (v)->k_t,                                                           \
                         (v)->mudDensity,                                                    \
                         (v)->normalForceModel,                                              \
                         (v)->nCells,                                                        \
                         (v)->mu_s,                                                          \
                         (v)->mu_k})

/* Lay out the sections top to bottom: drill pipe (bitDepth minus the lower sections),
 * n_mid intermediate sections, the BHA; set omega_c, damping, normal force, grid and the
 * friction factors. Returns 0 or -1 with a message naming the variable and the limit. */
int model_string_config(DsStringConfig *cfg, const ModelStringParams *p, char *err,
                        size_t errlen);

/* Empty name: the built-in Well B survey. A relative path is looked up in the FMU's
 * resources folder first, then from the working directory. */
int model_load_survey(DsSurvey *survey, const char *survey_file, const FmuEnv *env,
                      const DsAllocator *al, char *err, size_t errlen);

/* The first member of each string model's instance: the allocator the core allocates with
 * (the importer's functions) and the survey. */
typedef struct ModelBase {
    DsAllocator al;
    DsSurvey survey;
} ModelBase;

/* A model's own part of create(), on the zeroed instance model_create made, with cfg the
 * string laid out from the parameters. 0, or -1 with a message in err. */
typedef int ModelBuild(void *model, DsStringConfig *cfg, const void *vars, const FmuEnv *env,
                       char *err, size_t errlen);
/* What a model frees of its own (any part may still be NULL) before the base goes. */
typedef void ModelRelease(void *model);

/* A string model's create(): an instance of `size` bytes (ModelBase first) from the importer's
 * calloc, the string layout from sp, then build. NULL, with the message logged and what was
 * built freed, on failure. */
void *model_create(const FmuEnv *env, size_t size, const ModelStringParams *sp,
                   const void *vars, ModelBuild *build, ModelRelease *release);
/* A string model's destroy(): release, then the survey and the instance itself. NULL: none. */
void model_destroy(void *model, ModelRelease *release);

/* The end of a string model's file, over its Model type (ModelBase first) and its build() and
 * release(): the FmuModel callbacks create() and destroy() (fmu_model.h names them), the table
 * and fmu_model(). mu_s, mu_k: the members of vars_type the string's friction factors are;
 * interval_fn: the model's FmuModel.interval, or NULL. */
#define MODEL_DEFINE(vars_type, tables, mu_s, mu_k, interval_fn)                             \
    static void destroy(void *mp, const FmuEnv *env)                                         \
    {                                                                                        \
        (void)env;                                                                           \
        model_destroy(mp, release);                                                          \
    }                                                                                        \
    static void *create(void *vp, const FmuEnv *env)                                         \
    {                                                                                        \
        const ModelStringParams sp = MODEL_STRING_PARAMS((const vars_type *)vp, mu_s, mu_k); \
        return model_create(env, sizeof(Model), &sp, vp, build, release);                    \
    }                                                                                        \
    static const FmuModel MODEL = {tables, FMU_MODEL_CALLBACKS, .interval = interval_fn};    \
    const FmuModel *fmu_model(void) { return &MODEL; }

void model_log_grid(const DsString *s, const FmuEnv *env);

void model_grid_facts(const DsString *s, double *solver_step, int *n_nodes,
                      double *length_model, double *travel_time);

/* The string's min_omega and stuck_fraction into two fields of a model's variable struct
 * Vars, with ds_string_summary's one pass over the string only when either is wanted
 * (fmu_model.h); else the fields are left as they are. */
void model_summary_if(const DsString *s, int wanted, double *min_omega, double *stuck_fraction);
#define MODEL_STRING_SUMMARY(s, wanted, Vars, v, min_field, stuck_field)                     \
    model_summary_if((s),                                                                   \
                     FMU_OUTPUT_WANTED(wanted, Vars, min_field) ||                          \
                         FMU_OUTPUT_WANTED(wanted, Vars, stuck_field),                      \
                     &(v)->min_field, &(v)->stuck_field)

#endif
