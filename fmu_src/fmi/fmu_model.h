/* The contract between the version-neutral FMU instance (fmu_instance.c, driven by the FMI 2
 * and FMI 3 layers) and one model.
 *
 * The instance knows nothing of what a model computes: it owns the variable buffer described
 * by a table (generated from the model's variable source XML by fmu_src/gen_vars.py), the
 * state machine, logging, start values and reset, and the mapping of communication steps onto
 * the model's fixed solver step. A model supplies the callbacks below. */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include <stddef.h>
#include <stdint.h>

/* Storage: Real double, Integer int32_t, Enumeration int64_t (FMI 3's Int64), Boolean int,
 * String a buffer of string_capacity bytes. */
typedef enum { FMU_REAL, FMU_INTEGER, FMU_ENUMERATION, FMU_BOOLEAN, FMU_STRING } FmuVarType;

typedef enum {
    FMU_PARAMETER,
    FMU_CALCULATED_PARAMETER,
    FMU_INPUT,
    FMU_OUTPUT,
    FMU_LOCAL
} FmuCausality;

typedef struct FmuVar {
    unsigned vr;
    const char *name;
    FmuVarType type;
    FmuCausality causality;
    size_t offset;        /* into the model's variable struct */
    double start;         /* Real/Integer/Enumeration/Boolean start value */
    double min, max;      /* bounds checked on every set (Real/Integer/Enumeration) */
    const char *start_string;
} FmuVar;

/* An FMI 3 variable: a scalar (n = 1) or an array whose n elements are the scalars
 * elements3[first .. first + n - 1] of the FmuVar table, in order. */
typedef struct FmuVar3 {
    unsigned vr;
    const char *name;
    unsigned n;
    unsigned first;
} FmuVar3;

typedef enum { FMU_LOG_OK = 0, FMU_LOG_WARNING = 1, FMU_LOG_ERROR = 3 } FmuLogStatus;

/* What a model may use of its host: logging, memory, the resources folder. */
typedef struct FmuEnv {
    void (*log)(const struct FmuEnv *env, FmuLogStatus status, const char *category,
                const char *fmt, ...)
#if defined(__GNUC__)
        __attribute__((format(printf, 4, 5)))
#endif
        ;
    void *(*calloc_fn)(size_t nobj, size_t size);
    void (*free_fn)(void *p);
    const char *resource_dir; /* local path of the FMU's resources folder, or NULL */
    void *host;               /* the layer's instance, opaque to the model */
} FmuEnv;

typedef struct FmuModel {
    const char *name;
    const char *guid;
    const FmuVar *vars;
    size_t n_vars;
    size_t vars_size;       /* sizeof the model's variable struct */
    size_t string_capacity; /* bytes of each String variable's buffer, with the NUL */
    const char *const *log_categories; /* as declared in the XML */
    size_t n_log_categories;
    const FmuVar3 *vars3;   /* the FMI 3 variables, sorted by value reference */
    size_t n_vars3;
    const unsigned *elements3;

    /* Build the model from the final parameters in vars (at fmi2ExitInitializationMode).
     * Returns NULL after logging an error that names the variable and the limit. */
    void *(*create)(void *vars, const FmuEnv *env);
    void (*destroy)(void *model, const FmuEnv *env);
    /* The fixed internal step [s]. */
    double (*solver_step)(const void *model);
    /* One solver step with the inputs in vars held. */
    void (*step)(void *model, const void *vars);
    /* Optional (NULL: none). Called at the start of each communication step, before its
     * solver steps, with the inputs just set in vars and the number of solver steps from the
     * model's present time to the end of the communication step (a real number: the end may
     * fall between grid times; 0 or less when the solver is already past it). For a model
     * that interpolates an input over the communication step instead of holding it, or that
     * watches the length of the master's steps. */
    void (*interval)(void *model, const void *vars, double steps);
    /* Write outputs and calculated parameters into vars. wanted is NULL (write them all) or
     * a map over the variable struct's bytes: wanted[offsetof(field)] is nonzero for the
     * outputs the caller will read from this evaluation. A model may then leave the others
     * as they were (the instance passes a map only where no one can read the others: the
     * inner points of fmu_do_steps), so an output that costs a pass over the string is
     * computed only when it is read. */
    void (*outputs)(const void *model, void *vars, const unsigned char *wanted);
    /* Flat, pointer-free copy of the dynamic state (FMU state save/restore). */
    size_t (*state_size)(const void *model);
    void (*state_save)(const void *model, void *buf);
    void (*state_load)(void *model, const void *buf);
} FmuModel;

/* In a model's outputs callback: is the field of its variable struct to be written? */
#define FMU_OUTPUT_WANTED(wanted, Struct, field) (!(wanted) || (wanted)[offsetof(Struct, field)])

/* A model file's callbacks, named as above, for its FmuModel initialiser. */
#define FMU_MODEL_CALLBACKS                                                                  \
    .create = create, .destroy = destroy, .solver_step = solver_step, .step = step,          \
    .outputs = outputs, .state_size = state_size, .state_save = state_save,                  \
    .state_load = state_load

/* Each FMU links exactly one model file that defines this. */
const FmuModel *fmu_model(void);

#endif
