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

/* Lay out the sections top to bottom: drill pipe (bitDepth minus the lower sections),
 * n_mid intermediate sections, the BHA. Friction, grid and model choices are left to the
 * caller. Returns 0 or -1 with a message naming the variable and the limit. */
int model_string_config(DsStringConfig *cfg, double bit_depth, const DsSection *pipe,
                        const DsSection mids[6], const char *const mid_names[6], int n_mid,
                        const DsSection *bha, char *err, size_t errlen);

/* Empty name: the built-in Well B survey. A relative path is looked up in the FMU's
 * resources folder first, then from the working directory. */
int model_load_survey(DsSurvey *survey, const char *survey_file, const FmuEnv *env,
                      const DsAllocator *al, char *err, size_t errlen);

void model_log_grid(const DsString *s, const FmuEnv *env);

void model_grid_facts(const DsString *s, double *solver_step, int *n_nodes,
                      double *length_model, double *travel_time);

#endif
