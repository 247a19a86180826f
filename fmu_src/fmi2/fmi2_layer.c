/* The FMI 2.0 Co-Simulation layer: each fmi2* function mapped onto the version-neutral
 * instance (fmu_instance.h). What is FMI 2's own lives here: the importer's memory and logger
 * callbacks, the resource URI, Integer for both Integer and Enumeration variables, the
 * experiment set up before Initialization Mode, the asynchronous-step and status functions. */
#include <ctype.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_instance.h"
#include "fmu_steps.h"

#define T(k) (1u << (k))

static const char *const TYPE_NAMES[] = {"Real", "Integer", "Integer", "Boolean", "String"};

typedef struct Layer {
    FmuInstance *in; /* first: an fmi2Component is a Layer */
    fmi2CallbackFunctions cb;
} Layer;

static void host_log(void *env, const char *name, FmuStatus status, const char *category,
                     const char *message)
{
    const Layer *l = env;
    if (!l->cb.logger) return;
    /* The logger formats its message like printf: pass ours as an argument. */
    l->cb.logger(l->cb.componentEnvironment, name, (fmi2Status)status, category, "%s", message);
}

#define IN(c) ((c) ? ((Layer *)(c))->in : NULL)

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    c = tolower(c);
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

/* file:///path, file:/path or file://localhost/path, percent-decoded into out (its size is
 * at least strlen(uri) + 1); 0 if not a local file URI. */
static int uri_to_path(const char *uri, char *out)
{
    if (!uri || strncmp(uri, "file:", 5) != 0) return 0;
    const char *p = uri + 5;
    if (strncmp(p, "//localhost/", 12) == 0) p += 11;
    else if (strncmp(p, "///", 3) == 0) p += 2;
    else if (strncmp(p, "//", 2) == 0) return 0; /* a remote host */
    size_t k = 0;
    for (; *p; p++) {
        if (*p == '%' && hexval(p[1]) >= 0 && hexval(p[2]) >= 0) {
            out[k++] = (char)(hexval(p[1]) * 16 + hexval(p[2]));
            p += 2;
        } else {
            out[k++] = *p;
        }
    }
    out[k] = '\0';
#ifdef _WIN32
    if (out[0] == '/' && isalpha((unsigned char)out[1]) && out[2] == ':') memmove(out, out + 1, k);
#endif
    return 1;
}

/* ------------------------------------------------------------------ life cycle */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    return (fmi2Status)fmu_set_debug_logging(IN(c), "fmi2SetDebugLogging", loggingOn,
                                             nCategories, categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    Layer tmp = {NULL, *functions};
    FmuHost host = {functions->allocateMemory, functions->freeMemory, host_log, &tmp,
                    TYPE_NAMES};
    const char *name = instanceName && *instanceName ? instanceName : "?";
    char msg[256];
    if (instanceName && *instanceName && fmuType != fmi2CoSimulation) {
        snprintf(msg, sizeof msg, "fmi2Instantiate: %s supports Co-Simulation only",
                 fmu_model()->name);
        host_log(&tmp, name, FMU_ERROR, "logStatusError", msg);
        return NULL;
    }
    Layer *l = functions->allocateMemory(1, sizeof(Layer));
    if (!l) {
        host_log(&tmp, name, FMU_ERROR, "logStatusError", "fmi2Instantiate: out of memory");
        return NULL;
    }
    *l = tmp;
    host.env = l;
    char *dir = NULL;
    if (fmuResourceLocation) {
        dir = functions->allocateMemory(strlen(fmuResourceLocation) + 1, 1);
        if (!dir) {
            host_log(l, name, FMU_ERROR, "logStatusError", "fmi2Instantiate: out of memory");
            functions->freeMemory(l);
            return NULL;
        }
        if (!uri_to_path(fmuResourceLocation, dir)) {
            functions->freeMemory(dir);
            dir = NULL;
        }
    }
    l->in = fmu_instantiate(&host, "fmi2Instantiate", instanceName, fmuGUID, dir, loggingOn);
    if (dir) functions->freeMemory(dir);
    if (!l->in) {
        functions->freeMemory(l);
        return NULL;
    }
    if (fmuResourceLocation && !dir)
        fmu_warn(l->in, "fmuResourceLocation '%s' is not a local file URI; relative survey "
                        "files are resolved from the working directory",
                 fmuResourceLocation);
    return l;
}

void fmi2FreeInstance(fmi2Component c)
{
    Layer *l = c;
    if (!l) return;
    fmu_free_instance(l->in);
    l->cb.freeMemory(l);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    return (fmi2Status)fmu_setup(IN(c), "fmi2SetupExperiment", startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    return (fmi2Status)fmu_enter_initialization(IN(c), "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    return (fmi2Status)fmu_exit_initialization(IN(c), "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    return (fmi2Status)fmu_terminate(IN(c), "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c) { return (fmi2Status)fmu_reset(IN(c), "fmi2Reset"); }

/* ------------------------------------------------------------------ get / set */

#define GET(fn, ctype, types, member, conv)                                                  \
    FmuInstance *in = IN(c);                                                                 \
    if (fmu_access_begin(in, fn, 0, nvr, vr, value) != FMU_OK) return fmi2Error;            \
    for (size_t i = 0; i < nvr; i++) {                                                       \
        FmuValue x;                                                                          \
        if (fmu_get(in, fn, vr[i], types, &x) != FMU_OK) return fmi2Error;                   \
        value[i] = (ctype)(conv(x.member));                                                  \
    }                                                                                        \
    return fmi2OK;

#define SET(fn, types, member, conv)                                                         \
    FmuInstance *in = IN(c);                                                                 \
    if (fmu_access_begin(in, fn, 1, nvr, vr, value) != FMU_OK) return fmi2Error;            \
    for (size_t i = 0; i < nvr; i++) {                                                       \
        FmuValue x;                                                                          \
        x.member = conv(value[i]);                                                           \
        if (fmu_set(in, fn, vr[i], types, &x) != FMU_OK) return fmi2Error;                   \
    }                                                                                        \
    return fmi2OK;

#define AS_IS(x) (x)
#define AS_BOOL(x) ((x) ? 1 : 0)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    GET("fmi2GetReal", fmi2Real, T(FMU_REAL), real, AS_IS)
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    /* Enumerations are FMI 2 Integers (their values are in the Integer range: the XML's
     * bounds are checked on every set) */
    GET("fmi2GetInteger", fmi2Integer, T(FMU_INTEGER) | T(FMU_ENUMERATION), integer, AS_IS)
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    GET("fmi2GetBoolean", fmi2Boolean, T(FMU_BOOLEAN), boolean, AS_BOOL)
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    GET("fmi2GetString", fmi2String, T(FMU_STRING), string, AS_IS)
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    SET("fmi2SetReal", T(FMU_REAL), real, AS_IS)
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    SET("fmi2SetInteger", T(FMU_INTEGER) | T(FMU_ENUMERATION), integer, (int64_t))
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    SET("fmi2SetBoolean", T(FMU_BOOLEAN), boolean, AS_BOOL)
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    SET("fmi2SetString", T(FMU_STRING), string, AS_IS)
}

/* ------------------------------------------------------------------ stepping */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)fmu_do_step(IN(c), "fmi2DoStep", currentCommunicationPoint,
                                   communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    FmuInstance *in = IN(c);
    if (!fmu_allowed(in, "fmi2CancelStep", FMU_ANY)) return fmi2Error;
    return (fmi2Status)fmu_fail(in, "fmi2CancelStep: steps are synchronous; there is nothing "
                                    "to cancel");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    FmuInstance *in = IN(c);
    (void)vr; (void)nvr; (void)order; (void)value;
    if (!fmu_allowed(in, "fmi2SetRealInputDerivatives", FMU_ANY)) return fmi2Error;
    return (fmi2Status)fmu_fail(in, "fmi2SetRealInputDerivatives is not supported "
                                    "(canInterpolateInputs = false): inputs are held over "
                                    "each step");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[])
{
    FmuInstance *in = IN(c);
    (void)vr; (void)nvr; (void)order; (void)value;
    if (!fmu_allowed(in, "fmi2GetRealOutputDerivatives", FMU_ANY)) return fmi2Error;
    return (fmi2Status)fmu_fail(in, "fmi2GetRealOutputDerivatives is not supported "
                                    "(maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    FmuInstance *in = IN(c);
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    if (!fmu_allowed(in, "fmi2GetDirectionalDerivative", FMU_ANY)) return fmi2Error;
    return (fmi2Status)fmu_fail(in, "fmi2GetDirectionalDerivative is not supported "
                                    "(providesDirectionalDerivative = false)");
}

/* A status the FMU cannot give is fmi2Discard (FMI 2.0 section 4.2.3). */
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    FmuInstance *in = IN(c);
    (void)s; (void)value;
    if (!fmu_allowed(in, "fmi2GetStatus", FMU_ANY)) return fmi2Error;
    return (fmi2Status)fmu_discard(in, "fmi2GetStatus: steps are synchronous; no status is "
                                       "pending");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    FmuInstance *in = IN(c);
    if (!fmu_allowed(in, "fmi2GetRealStatus", FMU_ANY)) return fmi2Error;
    if (s == fmi2LastSuccessfulTime && value) {
        *value = fmu_instance_time(in);
        return fmi2OK;
    }
    return (fmi2Status)fmu_discard(in, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is "
                                       "available");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    FmuInstance *in = IN(c);
    (void)s; (void)value;
    if (!fmu_allowed(in, "fmi2GetIntegerStatus", FMU_ANY)) return fmi2Error;
    return (fmi2Status)fmu_discard(in, "fmi2GetIntegerStatus: no integer status is defined");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    FmuInstance *in = IN(c);
    if (!fmu_allowed(in, "fmi2GetBooleanStatus", FMU_ANY)) return fmi2Error;
    if (s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    return (fmi2Status)fmu_discard(in, "fmi2GetBooleanStatus: only fmi2Terminated is "
                                       "available");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    FmuInstance *in = IN(c);
    (void)s; (void)value;
    if (!fmu_allowed(in, "fmi2GetStringStatus", FMU_ANY)) return fmi2Error;
    return (fmi2Status)fmu_discard(in, "fmi2GetStringStatus: no string status is defined");
}

/* ------------------------------------------------------------------ FMU state */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    return (fmi2Status)fmu_get_state(IN(c), "fmi2GetFMUstate", FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    /* also from the error state (FMI 2.0 section 2.1.3) */
    return (fmi2Status)fmu_set_state(IN(c), "fmi2SetFMUstate", FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    return (fmi2Status)fmu_free_state(IN(c), "fmi2FreeFMUstate", FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    return (fmi2Status)fmu_serialized_state_size(IN(c), "fmi2SerializedFMUstateSize", FMUstate,
                                                 size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    return (fmi2Status)fmu_serialize_state(IN(c), "fmi2SerializeFMUstate", FMUstate,
                                           (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    return (fmi2Status)fmu_deserialize_state(IN(c), "fmi2DeSerializeFMUstate",
                                             (const unsigned char *)serializedState, size,
                                             FMUstate);
}

/* ------------------------------------------------------------------ extension (fmu_steps.h)
 * Non-standard and optional: many steps in one call, each exactly this layer's
 * fmi2SetReal / fmi2DoStep / fmi2GetReal. */

static FmuStatus steps_set(void *c, const unsigned vr[], size_t n, const double v[])
{
    return (FmuStatus)fmi2SetReal(c, vr, n, v);
}

static FmuStatus steps_step(void *c, double t, double h)
{
    return (FmuStatus)fmi2DoStep(c, t, h, fmi2True);
}

static FmuStatus steps_get(void *c, const unsigned vr[], size_t n, double v[])
{
    return (FmuStatus)fmi2GetReal(c, vr, n, v);
}

int drillstringDoSteps(void *instance, double t0, double h, size_t n, const unsigned int in_vr[],
                       size_t k, const double u[], const unsigned int out_vr[], size_t m,
                       double y[], size_t *done, int *failed)
{
    const FmuStepCalls calls = {instance, steps_set, steps_step, steps_get};
    return (int)fmu_do_steps(IN(instance), FMU_STEPS_SYMBOL, &calls, t0, h, n, k, in_vr, u, m,
                             out_vr, y, done, failed);
}
