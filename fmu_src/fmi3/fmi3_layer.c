/* The FMI 3.0 Co-Simulation layer: each fmi3* function mapped onto the version-neutral
 * instance (fmu_instance.h). What is FMI 3's own lives here: memory from the C library (FMI 3
 * has no memory callbacks), the logger without variadic arguments, the resource path (a
 * folder, not a URI), the FMI 3 types (Float64, Int32, Int64 for Enumerations, Boolean,
 * String), arrays (one value reference for all elements, from the model's FMI 3 table), the
 * independent variable time, the experiment given with Initialization Mode, no Event Mode, and
 * every function of interfaces the FMU does not have returning fmi3Error with a message. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_instance.h"
#include "fmu_steps.h"

#define T(k) (1u << (k))
#define TIME_VR 0u /* the independent variable (fmu_src/gen_md.py) */

static const char *const TYPE_NAMES[] = {"Float64", "Int32", "Enumeration (Int64)", "Boolean",
                                         "String"};

typedef struct Layer {
    FmuInstance *in;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Layer;

static void host_log(void *env, const char *name, FmuStatus status, const char *category,
                     const char *message)
{
    const Layer *l = env;
    (void)name;
    if (l->log) l->log(l->env, (fmi3Status)status, category, message);
}

#define IN(i) ((i) ? ((Layer *)(i))->in : NULL)

static const FmuVar3 *find_var3(const FmuModel *m, fmi3ValueReference vr)
{
    size_t lo = 0, hi = m->n_vars3;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (m->vars3[mid].vr < vr) lo = mid + 1;
        else hi = mid;
    }
    return (lo < m->n_vars3 && m->vars3[lo].vr == vr) ? &m->vars3[lo] : NULL;
}

/* The scalars behind the FMI 3 value references vr[0..nvr-1], checked against nValues: the
 * number of scalars, or -1 after logging why. */
static long count_values(FmuInstance *in, const char *fn, const fmi3ValueReference vr[],
                         size_t nvr, size_t n_values, int time_ok)
{
    const FmuModel *m = fmu_instance_model(in);
    size_t total = 0;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == TIME_VR && time_ok) {
            total += 1;
            continue;
        }
        const FmuVar3 *v = find_var3(m, vr[i]);
        if (!v) {
            fmu_fail(in, "%s: unknown value reference %u", fn, vr[i]);
            return -1;
        }
        total += v->n;
    }
    if (total != n_values) {
        fmu_fail(in, "%s: nValues = %llu, but the value references hold %llu values", fn,
                 (unsigned long long)n_values, (unsigned long long)total);
        return -1;
    }
    return (long)total;
}

/* get/set: every element of every value reference, in order; TIME is time's getter. */
#define ACCESS(fn, set, types, time_get, body)                                               \
    FmuInstance *in = IN(instance);                                                          \
    if (fmu_access_begin(in, fn, set, nValueReferences, valueReferences, values) != FMU_OK) \
        return fmi3Error;                                                                    \
    if (count_values(in, fn, valueReferences, nValueReferences, nValues, time_get) < 0)      \
        return fmi3Error;                                                                    \
    const FmuModel *m = fmu_instance_model(in);                                              \
    size_t k = 0;                                                                            \
    for (size_t i = 0; i < nValueReferences; i++) {                                          \
        const fmi3ValueReference vr3 = valueReferences[i];                                   \
        if (vr3 == TIME_VR && time_get) {                                                    \
            TIME_VALUE;                                                                      \
            continue;                                                                        \
        }                                                                                    \
        const FmuVar3 *v3 = find_var3(m, vr3);                                               \
        for (unsigned j = 0; j < v3->n; j++, k++) {                                          \
            const unsigned vr = m->elements3[v3->first + j];                                 \
            FmuValue x;                                                                      \
            body                                                                             \
        }                                                                                    \
    }                                                                                        \
    return fmi3OK;

#define GET(fn, types, member, conv)                                                         \
    ACCESS(fn, 0, types, IS_FLOAT,                                                           \
           if (fmu_get(in, fn, vr, types, &x) != FMU_OK) return fmi3Error;                   \
           values[k] = conv(x.member);)

#define SET(fn, types, member, conv)                                                         \
    ACCESS(fn, 1, types, 0,                                                                  \
           x.member = conv(values[k]);                                                       \
           if (fmu_set(in, fn, vr, types, &x) != FMU_OK) return fmi3Error;)

#define AS_IS(x) (x)
#define AS_BOOL(x) ((x) ? true : false)
#define AS_INT(x) ((int)(x))
#define AS_INT32(x) ((fmi3Int32)(x))
#define AS_INT64(x) ((int64_t)(x))

/* ------------------------------------------------------------------ life cycle */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    return (fmi3Status)fmu_set_debug_logging(IN(instance), "fmi3SetDebugLogging", loggingOn,
                                             nCategories, categories);
}

static void refuse(const char *what, fmi3String name, fmi3InstanceEnvironment env,
                   fmi3LogMessageCallback log)
{
    char msg[256];
    snprintf(msg, sizeof msg, "%s: %s supports Co-Simulation only", what, fmu_model()->name);
    (void)name;
    if (log) log(env, fmi3Error, "logStatusError", msg);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    refuse("fmi3InstantiateModelExchange", instanceName, instanceEnvironment, logMessage);
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    refuse("fmi3InstantiateScheduledExecution", instanceName, instanceEnvironment, logMessage);
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    Layer tmp = {NULL, instanceEnvironment, logMessage};
    if (eventModeUsed) {
        host_log(&tmp, instanceName, FMU_ERROR, "logStatusError",
                 "fmi3InstantiateCoSimulation: eventModeUsed = true, but the FMU has no Event "
                 "Mode (hasEventMode = false)");
        return NULL;
    }
    Layer *l = calloc(1, sizeof(Layer));
    if (!l) {
        host_log(&tmp, instanceName, FMU_ERROR, "logStatusError",
                 "fmi3InstantiateCoSimulation: out of memory");
        return NULL;
    }
    *l = tmp;
    const FmuHost host = {calloc, free, host_log, l, TYPE_NAMES};
    l->in = fmu_instantiate(&host, "fmi3InstantiateCoSimulation", instanceName,
                            instantiationToken, resourcePath, loggingOn);
    if (!l->in) {
        free(l);
        return NULL;
    }
    return l;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Layer *l = instance;
    if (!l) return;
    fmu_free_instance(l->in);
    free(l);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    FmuInstance *in = IN(instance);
    const char *fn = "fmi3EnterInitializationMode";
    if (fmu_setup(in, fn, startTime) != FMU_OK) return fmi3Error;
    return (fmi3Status)fmu_enter_initialization(in, fn);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    /* no Event Mode: straight into Step Mode */
    return (fmi3Status)fmu_exit_initialization(IN(instance), "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    return (fmi3Status)fmu_terminate(IN(instance), "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    return (fmi3Status)fmu_reset(IN(instance), "fmi3Reset");
}

/* A function of an interface or capability the FMU does not have. */
static fmi3Status unsupported(fmi3Instance instance, const char *fn, const char *why)
{
    FmuInstance *in = IN(instance);
    if (!fmu_allowed(in, fn, FMU_ANY)) return fmi3Error;
    return (fmi3Status)fmu_fail(in, "%s is not supported: %s", fn, why);
}

#define NO_EVENT_MODE "the FMU has no Event Mode (hasEventMode = false)"
#define CS_ONLY "the FMU is Co-Simulation only"
#define NO_CLOCKS "the FMU has no clocks"

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterEventMode", NO_EVENT_MODE);
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterStepMode", NO_EVENT_MODE);
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterConfigurationMode", "the FMU has no structural "
                                                               "parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3ExitConfigurationMode", "the FMU has no structural "
                                                              "parameters");
}

/* ------------------------------------------------------------------ get / set */

/* One typed getter or setter: fmi3Get<type> / fmi3Set<type> over values of fmi3<type>. */
#define GETTER(type, kinds, member, conv)                                                    \
    fmi3Status fmi3Get##type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, fmi3##type values[], size_t nValues)      \
    {                                                                                        \
        GET("fmi3Get" #type, kinds, member, conv)                                            \
    }
#define SETTER(type, kinds, member, conv)                                                    \
    fmi3Status fmi3Set##type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, const fmi3##type values[],                \
                             size_t nValues)                                                    \
    {                                                                                        \
        SET("fmi3Set" #type, kinds, member, conv)                                            \
    }

/* Float64 alone carries the independent variable time (value reference 0). */
#define IS_FLOAT 1
#define TIME_VALUE values[k++] = fmu_instance_time(in)
GETTER(Float64, T(FMU_REAL), real, AS_IS)
#undef IS_FLOAT
#define IS_FLOAT 0
#undef TIME_VALUE
#define TIME_VALUE (void)0

GETTER(Int32, T(FMU_INTEGER), integer, AS_INT32)
GETTER(Int64, T(FMU_ENUMERATION), integer, AS_INT64) /* the Enumerations (Int64 in FMI 3) */
GETTER(Boolean, T(FMU_BOOLEAN), boolean, AS_BOOL)
GETTER(String, T(FMU_STRING), string, AS_IS)
SETTER(Float64, T(FMU_REAL), real, AS_IS)
SETTER(Int32, T(FMU_INTEGER), integer, AS_INT64)
SETTER(Int64, T(FMU_ENUMERATION), integer, AS_INT64)
SETTER(Boolean, T(FMU_BOOLEAN), boolean, AS_INT)
SETTER(String, T(FMU_STRING), string, AS_IS)

/* Types the FMU has no variable of: an empty call is fine, any value reference an error that
 * names the variable's real type (or says it is unknown). */
static fmi3Status no_variable_of_type(fmi3Instance instance, const char *fn,
                                      const fmi3ValueReference vr[], size_t nvr, int set)
{
    FmuInstance *in = IN(instance);
    if (fmu_access_begin(in, fn, set, nvr, vr, vr) != FMU_OK) return fmi3Error;
    if (nvr == 0) return fmi3OK;
    if (vr[0] == TIME_VR) return (fmi3Status)fmu_fail(in, "%s: value reference 0 (time) is "
                                                          "Float64", fn);
    const FmuModel *m = fmu_instance_model(in);
    const FmuVar3 *v3 = find_var3(m, vr[0]);
    FmuValue x;
    if (!v3) return (fmi3Status)fmu_fail(in, "%s: unknown value reference %u", fn, vr[0]);
    fmu_get(in, fn, m->elements3[v3->first], 0u, &x); /* no type accepted: names the type */
    return fmi3Error;
}

#define NO_TYPE(name, ctype, set, cq)                                                        \
    fmi3Status fmi3##name(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                          size_t nValueReferences, cq ctype values[], size_t nValues)        \
    {                                                                                        \
        (void)values; (void)nValues;                                                         \
        return no_variable_of_type(instance, "fmi3" #name, valueReferences,                 \
                                   nValueReferences, set);                                   \
    }

NO_TYPE(GetFloat32, fmi3Float32, 0, )
NO_TYPE(GetInt8, fmi3Int8, 0, )
NO_TYPE(GetUInt8, fmi3UInt8, 0, )
NO_TYPE(GetInt16, fmi3Int16, 0, )
NO_TYPE(GetUInt16, fmi3UInt16, 0, )
NO_TYPE(GetUInt32, fmi3UInt32, 0, )
NO_TYPE(GetUInt64, fmi3UInt64, 0, )
NO_TYPE(SetFloat32, fmi3Float32, 1, const)
NO_TYPE(SetInt8, fmi3Int8, 1, const)
NO_TYPE(SetUInt8, fmi3UInt8, 1, const)
NO_TYPE(SetInt16, fmi3Int16, 1, const)
NO_TYPE(SetUInt16, fmi3UInt16, 1, const)
NO_TYPE(SetUInt32, fmi3UInt32, 1, const)
NO_TYPE(SetUInt64, fmi3UInt64, 1, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return no_variable_of_type(instance, "fmi3GetBinary", valueReferences, nValueReferences, 0);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return no_variable_of_type(instance, "fmi3SetBinary", valueReferences, nValueReferences, 1);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[])
{
    (void)valueReferences; (void)nValueReferences; (void)values;
    return unsupported(instance, "fmi3GetClock", NO_CLOCKS);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[])
{
    (void)valueReferences; (void)nValueReferences; (void)values;
    return unsupported(instance, "fmi3SetClock", NO_CLOCKS);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies",
                       "the dependencies are in the model description's ModelStructure "
                       "(providesPerElementDependencies = false)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies",
                       "the dependencies are in the model description's ModelStructure "
                       "(providesPerElementDependencies = false)");
}

/* ------------------------------------------------------------------ FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    return (fmi3Status)fmu_get_state(IN(instance), "fmi3GetFMUState", FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    return (fmi3Status)fmu_set_state(IN(instance), "fmi3SetFMUState", FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    return (fmi3Status)fmu_free_state(IN(instance), "fmi3FreeFMUState", FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    return (fmi3Status)fmu_serialized_state_size(IN(instance), "fmi3SerializedFMUStateSize",
                                                 FMUState, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    return (fmi3Status)fmu_serialize_state(IN(instance), "fmi3SerializeFMUState", FMUState,
                                           serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    return (fmi3Status)fmu_deserialize_state(IN(instance), "fmi3DeserializeFMUState",
                                             serializedState, size, FMUState);
}

/* ------------------------------------------------------------------ derivatives */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return unsupported(instance, "fmi3GetDirectionalDerivative",
                       "providesDirectionalDerivatives = false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative", "providesAdjointDerivatives = false");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues)
{
    (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
    return unsupported(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder = 0");
}

/* ------------------------------------------------------------------ clocks */

#define CLOCK_FN(name, ...)                                                                  \
    fmi3Status fmi3##name(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                          size_t nValueReferences, __VA_ARGS__)

CLOCK_FN(GetIntervalDecimal, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal", NO_CLOCKS);
}

CLOCK_FN(GetIntervalFraction, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
         fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction", NO_CLOCKS);
}

CLOCK_FN(GetShiftDecimal, fmi3Float64 shifts[])
{
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal", NO_CLOCKS);
}

CLOCK_FN(GetShiftFraction, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction", NO_CLOCKS);
}

CLOCK_FN(SetIntervalDecimal, const fmi3Float64 intervals[])
{
    (void)valueReferences; (void)nValueReferences; (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal", NO_CLOCKS);
}

CLOCK_FN(SetIntervalFraction, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction", NO_CLOCKS);
}

CLOCK_FN(SetShiftDecimal, const fmi3Float64 shifts[])
{
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal", NO_CLOCKS);
}

CLOCK_FN(SetShiftFraction, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EvaluateDiscreteStates", NO_EVENT_MODE);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged; (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined; (void)nextEventTime;
    return unsupported(instance, "fmi3UpdateDiscreteStates", NO_EVENT_MODE);
}

/* ------------------------------------------------------------------ Model Exchange */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterContinuousTimeMode", CS_ONLY);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep", CS_ONLY);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return unsupported(instance, "fmi3SetTime", CS_ONLY);
}

#define ME_ARRAY_FN(name, cq)                                                                \
    fmi3Status fmi3##name(fmi3Instance instance, cq fmi3Float64 x[], size_t n)               \
    {                                                                                        \
        (void)x; (void)n;                                                                    \
        return unsupported(instance, "fmi3" #name, CS_ONLY);                                 \
    }

ME_ARRAY_FN(SetContinuousStates, const)
ME_ARRAY_FN(GetContinuousStateDerivatives, )
ME_ARRAY_FN(GetEventIndicators, )
ME_ARRAY_FN(GetContinuousStates, )
ME_ARRAY_FN(GetNominalsOfContinuousStates, )

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetNumberOfEventIndicators", CS_ONLY);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNumberOfContinuousStates", CS_ONLY);
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    FmuInstance *in = IN(instance);
    FmuStatus st = fmu_do_step(in, "fmi3DoStep", currentCommunicationPoint,
                               communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = false;
    if (terminateSimulation) *terminateSimulation = false;
    if (earlyReturn) *earlyReturn = false;
    if (lastSuccessfulTime && in) *lastSuccessfulTime = fmu_instance_time(in);
    return (fmi3Status)st;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition", CS_ONLY);
}

/* ------------------------------------------------------------------ extension (fmu_steps.h)
 * Non-standard and optional: many steps in one call, each exactly this layer's
 * fmi3SetFloat64 / fmi3DoStep / fmi3GetFloat64 over scalar value references (nValues = the
 * number of value references: an array variable is refused, as fmi3GetFloat64 refuses it). */

static FmuStatus steps_set(void *instance, const unsigned vr[], size_t n, const double v[])
{
    return (FmuStatus)fmi3SetFloat64(instance, (const fmi3ValueReference *)vr, n, v, n);
}

static FmuStatus steps_step(void *instance, double t, double h)
{
    fmi3Boolean event, terminate, early;
    fmi3Float64 last;
    return (FmuStatus)fmi3DoStep(instance, t, h, fmi3True, &event, &terminate, &early, &last);
}

static FmuStatus steps_get(void *instance, const unsigned vr[], size_t n, double v[])
{
    return (FmuStatus)fmi3GetFloat64(instance, (const fmi3ValueReference *)vr, n, v, n);
}

int drillstringDoSteps(void *instance, double t0, double h, size_t n, const unsigned int in_vr[],
                       size_t k, const double u[], const unsigned int out_vr[], size_t m,
                       double y[], size_t *done, int *failed)
{
    const FmuStepCalls calls = {instance, steps_set, steps_step, steps_get};
    return (int)fmu_do_steps(IN(instance), FMU_STEPS_SYMBOL, &calls, t0, h, n, k, in_vr, u, m,
                             out_vr, y, done, failed);
}
