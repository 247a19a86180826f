/* The version-neutral FMU instance: what the FMI 2 and FMI 3 co-simulation layers
 * (fmu_src/fmi2/fmi2_layer.c, fmu_src/fmi3/fmi3_layer.c) share, with no FMI header and no
 * FMI type. It holds start values and bounds (the model's table), builds the model lazily
 * (a get of an output or calculated parameter in Initialization Mode builds it from the
 * parameters set so far), steps on the solver grid with interpolated outputs, saves and
 * restores the state as one flat blob, and allocates and logs through the host callbacks the
 * layer gives it (its importer's, or the C library's). A layer maps its FMI calls, types and
 * statuses onto these functions; everything model-specific arrives through fmu_model(). */
#ifndef FMU_INSTANCE_H
#define FMU_INSTANCE_H

#include <stddef.h>
#include <stdint.h>

#include "fmu_model.h"

/* The numeric values of fmi2Status and fmi3Status (OK .. Fatal) */
typedef enum {
    FMU_OK = 0,
    FMU_WARNING = 1,
    FMU_DISCARD = 2,
    FMU_ERROR = 3,
    FMU_FATAL = 4
} FmuStatus;

/* The instance's states, as bit flags for fmu_allowed(). */
enum {
    FMU_INSTANTIATED = 1,
    FMU_INIT = 2,        /* Initialization Mode */
    FMU_STEPPING = 4,    /* FMI 2 stepComplete, FMI 3 Step Mode */
    FMU_TERMINATED = 8,
    FMU_FAILED = 16,     /* after an error */
    FMU_ANY = 31
};

/* What the layer gives the instance: memory and a logger that receives finished messages. */
typedef struct FmuHost {
    void *(*calloc_fn)(size_t nobj, size_t size);
    void (*free_fn)(void *p);
    void (*log)(void *env, const char *instance_name, FmuStatus status, const char *category,
                const char *message);
    void *env;
    const char *const *type_names; /* the layer's name of each FmuVarType, for messages */
} FmuHost;

/* One value of any type, as get/set exchange it. */
typedef union FmuValue {
    double real;
    int64_t integer; /* Integer (int32 range) and Enumeration */
    int boolean;
    const char *string;
} FmuValue;

typedef struct FmuInstance FmuInstance;

/* Check the arguments common to both versions and create an instance at its start values;
 * NULL after logging why (the name and the token are checked against the model's). fn names
 * the caller in messages; resource_dir is a local folder (a trailing separator is dropped) or
 * NULL. */
FmuInstance *fmu_instantiate(const FmuHost *host, const char *fn, const char *instance_name,
                             const char *token, const char *resource_dir, int logging_on);
void fmu_free_instance(FmuInstance *in);

const FmuModel *fmu_instance_model(const FmuInstance *in);
const char *fmu_instance_name(const FmuInstance *in);
double fmu_instance_time(const FmuInstance *in);
int fmu_instance_state(const FmuInstance *in);

/* Messages: an error (returns FMU_ERROR), a warning, a call trace (logCalls, debug only). */
FmuStatus fmu_fail(FmuInstance *in, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void fmu_warn(FmuInstance *in, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void fmu_log_call(FmuInstance *in, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* A status the FMU cannot give: FMU_DISCARD, said under logCalls. */
FmuStatus fmu_discard(FmuInstance *in, const char *what);

/* 1 if the instance is in one of `states`; else 0 after logging that fn is not allowed now
 * (which puts the instance into the error state). NULL instance: 0. */
int fmu_allowed(FmuInstance *in, const char *fn, unsigned states);

FmuStatus fmu_set_debug_logging(FmuInstance *in, const char *fn, int on, size_t n,
                                const char *const categories[]);

FmuStatus fmu_setup(FmuInstance *in, const char *fn, double start_time);
FmuStatus fmu_enter_initialization(FmuInstance *in, const char *fn);
FmuStatus fmu_exit_initialization(FmuInstance *in, const char *fn);
FmuStatus fmu_terminate(FmuInstance *in, const char *fn);
FmuStatus fmu_reset(FmuInstance *in, const char *fn);

/* Variable access by scalar value reference. `types` is a bit mask (1 << FmuVarType) of the
 * kinds the caller's FMI function accepts. Call fmu_access_begin once per get/set call (state,
 * NULL arrays: n > 0 needs both pointers), then one get/set per value. */
FmuStatus fmu_access_begin(FmuInstance *in, const char *fn, int set, size_t n, const void *vr,
                           const void *values);
FmuStatus fmu_get(FmuInstance *in, const char *fn, unsigned vr, unsigned types, FmuValue *out);
FmuStatus fmu_set(FmuInstance *in, const char *fn, unsigned vr, unsigned types,
                  const FmuValue *value);

/* A communication step from the master's time t (within 1e-9 s of the instance's) to t + h. */
FmuStatus fmu_do_step(FmuInstance *in, const char *fn, double t, double h);

/* Non-standard extension (fmu_steps.h): many communication steps in one call.
 *
 * The layer's own Real setter, step and Real getter, as the importer would call them one by
 * one; `layer` is the layer's instance handle, passed back to each. Each returns the status
 * its FMI function returns. */
typedef struct FmuStepCalls {
    void *layer;
    FmuStatus (*set_real)(void *layer, const unsigned vr[], size_t n, const double value[]);
    FmuStatus (*do_step)(void *layer, double t, double h);
    FmuStatus (*get_real)(void *layer, const unsigned vr[], size_t n, double value[]);
} FmuStepCalls;

/* Which of the calls of a step failed (FMU_STEPS_NONE: none did). */
enum { FMU_STEPS_NONE = 0, FMU_STEPS_SET = 1, FMU_STEPS_STEP = 2, FMU_STEPS_GET = 3 };

/* For i = 0 .. n-1: set_real(in_vr[0..k-1], u + i*k) (skipped when k = 0), do_step(t0 + i*h,
 * h), get_real(out_vr[0..m-1], y + i*m) (skipped when m = 0); the same calls an importer
 * makes, so the same statuses and messages. Stops at the first call that returns more than
 * FMU_WARNING and returns its status; else the worst status seen. *done = rows of y written
 * (steps whose three calls all succeeded), *failed = FMU_STEPS_* of the call that failed. */
FmuStatus fmu_do_steps(FmuInstance *in, const char *fn, const FmuStepCalls *calls, double t0,
                       double h, size_t n, size_t k, const unsigned in_vr[], const double u[],
                       size_t m, const unsigned out_vr[], double y[], size_t *done,
                       int *failed);

/* FMU state: opaque handles the layer passes through as fmi2FMUstate / fmi3FMUState. */
FmuStatus fmu_get_state(FmuInstance *in, const char *fn, void **state);
FmuStatus fmu_set_state(FmuInstance *in, const char *fn, const void *state);
FmuStatus fmu_free_state(FmuInstance *in, const char *fn, void **state);
FmuStatus fmu_serialized_state_size(FmuInstance *in, const char *fn, const void *state,
                                    size_t *size);
FmuStatus fmu_serialize_state(FmuInstance *in, const char *fn, const void *state,
                              unsigned char *buf, size_t size);
FmuStatus fmu_deserialize_state(FmuInstance *in, const char *fn, const unsigned char *buf,
                                size_t size, void **state);

#endif
