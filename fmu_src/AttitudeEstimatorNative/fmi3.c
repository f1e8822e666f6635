/* fmi3.c - the FMI 3.0 co-simulation interface of the model (model.h), written once: every
 * function maps its arguments onto fa_model_* and returns the model's status.  FMI 3.0 has no
 * allocation callbacks: the instance is allocated here, once, with calloc, and freed with free.
 * Model exchange and scheduled execution are not offered (their instantiation returns NULL,
 * their functions fmi3Error). */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "model.h"

typedef struct {
    fa_model m;                               /* first: a fa_model * is the instance */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} fmi3_instance;

static void fmi3_log(void *env, fa_status status, const char *category, const char *message)
{
    fmi3_instance *c = (fmi3_instance *)env;
    if (c->log != NULL)
        c->log(c->env, (fmi3Status)status, category, message);
}

#define M(c) (&((fmi3_instance *)(c))->m)
/* FMI 3.0 wants an independent variable: "time", after the model's variables */
#define FA3_VR_TIME FA_NV
#define CHECK(c)                                                                                                 \
    if ((c) == NULL)                                                                                             \
    return fmi3Error
#define UNSUPPORTED(c, what)                                                                                     \
    do {                                                                                                         \
        CHECK(c);                                                                                                \
        fa_model_log(M(c), FA_ERROR, "logStatusError", "%s", what);                                              \
        return fmi3Error;                                                                                        \
    } while (0)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[])
{
    (void)nCategories;
    (void)categories;
    CHECK(c);
    M(c)->logging_on = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage != NULL)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    fmi3_instance *c;
    (void)resourcePath; (void)visible; (void)eventModeUsed; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (instantiationToken == NULL || strcmp(instantiationToken, FA_MODEL_GUID) != 0) {
        if (logMessage != NULL)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "wrong instantiation token: this binary is " FA_MODEL_GUID);
        return NULL;
    }
    c = (fmi3_instance *)calloc(1, sizeof *c);
    if (c == NULL)
        return NULL;
    c->env = instanceEnvironment;
    c->log = logMessage;
    fa_model_init(&c->m, instanceName, fmi3_log, c, loggingOn);
    return c;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage != NULL)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK(c);
    return (fmi3Status)fa_model_enter_init(M(c), startTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    CHECK(c);
    return (fmi3Status)fa_model_exit_init(M(c));
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) { UNSUPPORTED(c, "event mode is not supported"); }
fmi3Status fmi3Terminate(fmi3Instance c)
{
    CHECK(c);
    return (fmi3Status)fa_model_terminate(M(c));
}

fmi3Status fmi3Reset(fmi3Instance c)
{
    CHECK(c);
    fa_model_reset(M(c));
    return fmi3OK;
}

/* ------------------------------------------------------------------ values */
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    CHECK(c);
    if (nValues != nvr)
        UNSUPPORTED(c, "GetFloat64: this model has no arrays (nValues must equal nValueReferences)");
    return (fmi3Status)fa_model_get_reals(M(c), vr, nvr, values, FA3_VR_TIME);
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues)
{
    CHECK(c);
    if (nValues != nvr)
        UNSUPPORTED(c, "GetInt32: this model has no arrays (nValues must equal nValueReferences)");
    return (fmi3Status)fa_model_get_ints(M(c), vr, nvr, values);
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    size_t i;
    double v;
    CHECK(c);
    if (nValues != nvr)
        UNSUPPORTED(c, "GetBoolean: this model has no arrays (nValues must equal nValueReferences)");
    for (i = 0; i < nvr; i++) {
        if (fa_model_get(M(c), FA_TYPE_B, vr[i], &v) != FA_OK)
            return fmi3Error;
        values[i] = v != 0.0;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues)
{
    CHECK(c);
    if (nValues != nvr)
        UNSUPPORTED(c, "SetFloat64: this model has no arrays (nValues must equal nValueReferences)");
    return (fmi3Status)fa_model_set_reals(M(c), vr, nvr, values);
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues)
{
    CHECK(c);
    if (nValues != nvr)
        UNSUPPORTED(c, "SetInt32: this model has no arrays (nValues must equal nValueReferences)");
    return (fmi3Status)fa_model_set_ints(M(c), vr, nvr, values);
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues)
{
    size_t i;
    CHECK(c);
    if (nValues != nvr)
        UNSUPPORTED(c, "SetBoolean: this model has no arrays (nValues must equal nValueReferences)");
    for (i = 0; i < nvr; i++)
        if (fa_model_set(M(c), FA_TYPE_B, vr[i], values[i] ? 1.0 : 0.0) != FA_OK)
            return fmi3Error;
    return fmi3OK;
}

/* the types this model has no variable of: only empty calls succeed */
#define NO_SUCH_TYPE(fn, T, CONST)                                                                               \
    fmi3Status fn(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, CONST T values[], size_t nValues)   \
    {                                                                                                            \
        (void)vr; (void)values; (void)nValues;                                                                   \
        CHECK(c);                                                                                                \
        if (nvr == 0)                                                                                            \
            return fmi3OK;                                                                                       \
        UNSUPPORTED(c, #fn ": this model has no variable of this type");                                         \
    }
NO_SUCH_TYPE(fmi3GetFloat32, fmi3Float32, )
NO_SUCH_TYPE(fmi3GetInt8, fmi3Int8, )
NO_SUCH_TYPE(fmi3GetUInt8, fmi3UInt8, )
NO_SUCH_TYPE(fmi3GetInt16, fmi3Int16, )
NO_SUCH_TYPE(fmi3GetUInt16, fmi3UInt16, )
NO_SUCH_TYPE(fmi3GetUInt32, fmi3UInt32, )
NO_SUCH_TYPE(fmi3GetInt64, fmi3Int64, )
NO_SUCH_TYPE(fmi3GetUInt64, fmi3UInt64, )
NO_SUCH_TYPE(fmi3GetString, fmi3String, )
NO_SUCH_TYPE(fmi3SetFloat32, fmi3Float32, const)
NO_SUCH_TYPE(fmi3SetInt8, fmi3Int8, const)
NO_SUCH_TYPE(fmi3SetUInt8, fmi3UInt8, const)
NO_SUCH_TYPE(fmi3SetInt16, fmi3Int16, const)
NO_SUCH_TYPE(fmi3SetUInt16, fmi3UInt16, const)
NO_SUCH_TYPE(fmi3SetUInt32, fmi3UInt32, const)
NO_SUCH_TYPE(fmi3SetInt64, fmi3Int64, const)
NO_SUCH_TYPE(fmi3SetUInt64, fmi3UInt64, const)
NO_SUCH_TYPE(fmi3SetString, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    CHECK(c);
    if (nvr == 0)
        return fmi3OK;
    UNSUPPORTED(c, "GetBinary: this model has no Binary variables");
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    CHECK(c);
    if (nvr == 0)
        return fmi3OK;
    UNSUPPORTED(c, "SetBinary: this model has no Binary variables");
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    (void)vr; (void)nvr; (void)values;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    (void)vr; (void)nvr; (void)values;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    UNSUPPORTED(c, "variable dependencies are not provided");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    UNSUPPORTED(c, "variable dependencies are not provided");
}

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    CHECK(c);
    return (fmi3Status)fa_model_get_state(M(c), (void **)FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState)
{
    CHECK(c);
    return (fmi3Status)fa_model_set_state(M(c), FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    CHECK(c);
    return (fmi3Status)fa_model_free_state(M(c), FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size)
{
    CHECK(c);
    return (fmi3Status)fa_model_state_image_size(M(c), FMUState, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{
    CHECK(c);
    return (fmi3Status)fa_model_serialize(M(c), FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    CHECK(c);
    return (fmi3Status)fa_model_deserialize(M(c), serializedState, size, (void **)FMUState);
}

/* ------------------------------------------------------------------ not offered */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    UNSUPPORTED(c, "directional derivatives are not provided");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    UNSUPPORTED(c, "adjoint derivatives are not provided");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { UNSUPPORTED(c, "this model has no structural parameters"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { UNSUPPORTED(c, "this model has no structural parameters"); }

fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[])
{
    (void)vr; (void)nvr; (void)intervals;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED(c, "this model has no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) { UNSUPPORTED(c, "event mode is not supported"); }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    UNSUPPORTED(c, "event mode is not supported");
}

/* ------------------------------------------------------------------ co-simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance c)
{
    CHECK(c);
    return fmi3OK; /* exit initialisation already entered step mode (eventModeUsed is not supported) */
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    UNSUPPORTED(c, "output derivatives are not provided (maxOutputDerivativeOrder=0)");
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    fa_status st;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c);
    st = fa_model_do_step(M(c), currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded != NULL)
        *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != NULL)
        *terminateSimulation = fmi3False;
    if (earlyReturn != NULL)
        *earlyReturn = fmi3False;
    if (lastSuccessfulTime != NULL)
        *lastSuccessfulTime = st == FA_OK ? currentCommunicationPoint + communicationStepSize : currentCommunicationPoint;
    return (fmi3Status)st;
}

/* ------------------------------------------------------------------ model exchange and scheduled
 * execution: not offered (instantiation refuses), exported so that hosts that bind every FMI 3.0
 * function (fmpy does) can load the library */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { UNSUPPORTED(c, "model exchange is not supported"); }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    UNSUPPORTED(c, "model exchange is not supported");
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time)
{
    (void)time;
    UNSUPPORTED(c, "model exchange is not supported");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx)
{
    (void)x; (void)nx;
    UNSUPPORTED(c, "model exchange is not supported");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 derivatives[], size_t nx)
{
    (void)derivatives; (void)nx;
    UNSUPPORTED(c, "model exchange is not supported");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 eventIndicators[], size_t ni)
{
    (void)eventIndicators; (void)ni;
    UNSUPPORTED(c, "model exchange is not supported");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx)
{
    (void)x; (void)nx;
    UNSUPPORTED(c, "model exchange is not supported");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t nx)
{
    (void)nominals; (void)nx;
    UNSUPPORTED(c, "model exchange is not supported");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n)
{
    CHECK(c);
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n)
{
    CHECK(c);
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference, fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    UNSUPPORTED(c, "scheduled execution is not supported");
}
