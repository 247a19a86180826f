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
 * the two XML blocks agree), so one macro reads them from either generated variable struct. */
typedef struct ModelStringParams {
    double bit_depth;     /* bitDepth [m] */
    DsSection pipe;       /* its length is ignored: the drill pipe fills bitDepth */
    DsSection mid[6];
    int n_mid;
    DsSection bha;
    double omega_c, k_t, mud_density;
    int normal_force_model, n_cells;
} ModelStringParams;

#define MODEL_SECTION_(v, p) {(v)->p##_length, (v)->p##_od, (v)->p##_id, (v)->p##_G, (v)->p##_rho}
#define MODEL_STRING_PARAMS(v)                                                               \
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
                         (v)->nCells})

/* Lay out the sections top to bottom: drill pipe (bitDepth minus the lower sections),
 * n_mid intermediate sections, the BHA; set omega_c, damping, normal force and grid. The
 * friction factors mu_s, mu_k are left to the caller. Returns 0 or -1 with a message naming
 * the variable and the limit. */
int model_string_config(DsStringConfig *cfg, const ModelStringParams *p, char *err,
                        size_t errlen);

/* Empty name: the built-in Well B survey. A relative path is looked up in the FMU's
 * resources folder first, then from the working directory. */
int model_load_survey(DsSurvey *survey, const char *survey_file, const FmuEnv *env,
                      const DsAllocator *al, char *err, size_t errlen);

/* A model's instance data: a zeroed block of `size` bytes from the importer's calloc whose
 * first member is the DsAllocator the core allocates with, set to the importer's functions.
 * NULL, with the message logged, when out of memory. */
void *model_alloc(const FmuEnv *env, size_t size);

void model_log_grid(const DsString *s, const FmuEnv *env);

void model_grid_facts(const DsString *s, double *solver_step, int *n_nodes,
                      double *length_model, double *travel_time);

#endif
