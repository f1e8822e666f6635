/* fmi3.c - the FMI 3.0 co-simulation interface of the model (model.h), written once: every
 * function checks that it is allowed in the instance's state (its MASK_ below, the state machine of
 * the FMI 3.0 standard, sections 2.3 and 4) and its array and pointer arguments, then maps them onto
 * fa_model_* and returns the model's status.  A refused call returns fmi3Error, logs why and
 * changes nothing.  FMI 3.0 has no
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

/* ------------------------------------------------------------------ the allowed states
 * One mask per function (FA_S_* of model.h), the FMI 3.0 co-simulation state machine as far as
 * this FMU has it: Instantiated, Initialization Mode, Step Mode, Terminated, and Error (after a
 * refused ExitInitializationMode).  No Event Mode (hasEventMode="false"), Configuration Mode,
 * clocks or intermediate update: fmi3EnterStepMode and their functions are allowed in no state.
 * fmi3Terminate is allowed in Error too, so that a host that terminates before freeing on every
 * path gets no second Error. */
#define MASK_fmi3SetDebugLogging FA_S_ANY
#define MASK_fmi3Reset FA_S_ANY
#define MASK_fmi3EnterInitializationMode FA_S_INSTANTIATED
#define MASK_fmi3ExitInitializationMode FA_S_INIT
#define MASK_fmi3EnterEventMode FA_S_NONE
#define MASK_fmi3Terminate (FA_S_STEP | FA_S_ERROR)
#define MASK_fmi3GetFloat64 (FA_S_INIT | FA_S_STEP | FA_S_TERMINATED | FA_S_ERROR)
#define MASK_fmi3GetInt32 MASK_fmi3GetFloat64
#define MASK_fmi3GetBoolean MASK_fmi3GetFloat64
#define MASK_fmi3GetBinary MASK_fmi3GetFloat64
#define MASK_fmi3SetFloat64 (FA_S_INSTANTIATED | FA_S_INIT | FA_S_STEP)
#define MASK_fmi3SetInt32 MASK_fmi3SetFloat64
#define MASK_fmi3SetBoolean MASK_fmi3SetFloat64
#define MASK_fmi3SetBinary MASK_fmi3SetFloat64
#define MASK_fmi3GetFloat32 MASK_fmi3GetFloat64
#define MASK_fmi3GetInt8 MASK_fmi3GetFloat64
#define MASK_fmi3GetUInt8 MASK_fmi3GetFloat64
#define MASK_fmi3GetInt16 MASK_fmi3GetFloat64
#define MASK_fmi3GetUInt16 MASK_fmi3GetFloat64
#define MASK_fmi3GetUInt32 MASK_fmi3GetFloat64
#define MASK_fmi3GetInt64 MASK_fmi3GetFloat64
#define MASK_fmi3GetUInt64 MASK_fmi3GetFloat64
#define MASK_fmi3GetString MASK_fmi3GetFloat64
#define MASK_fmi3SetFloat32 MASK_fmi3SetFloat64
#define MASK_fmi3SetInt8 MASK_fmi3SetFloat64
#define MASK_fmi3SetUInt8 MASK_fmi3SetFloat64
#define MASK_fmi3SetInt16 MASK_fmi3SetFloat64
#define MASK_fmi3SetUInt16 MASK_fmi3SetFloat64
#define MASK_fmi3SetUInt32 MASK_fmi3SetFloat64
#define MASK_fmi3SetInt64 MASK_fmi3SetFloat64
#define MASK_fmi3SetUInt64 MASK_fmi3SetFloat64
#define MASK_fmi3SetString MASK_fmi3SetFloat64
#define MASK_fmi3GetClock FA_S_NONE
#define MASK_fmi3SetClock FA_S_NONE
#define MASK_fmi3GetNumberOfVariableDependencies FA_S_ANY
#define MASK_fmi3GetVariableDependencies FA_S_ANY
#define MASK_fmi3GetFMUState FA_S_ANY
#define MASK_fmi3SetFMUState FA_S_ANY
#define MASK_fmi3FreeFMUState FA_S_ANY
#define MASK_fmi3SerializedFMUStateSize FA_S_ANY
#define MASK_fmi3SerializeFMUState FA_S_ANY
#define MASK_fmi3DeserializeFMUState FA_S_ANY
#define MASK_fmi3GetDirectionalDerivative (FA_S_INIT | FA_S_STEP | FA_S_TERMINATED | FA_S_ERROR)
#define MASK_fmi3GetAdjointDerivative MASK_fmi3GetDirectionalDerivative
#define MASK_fmi3EnterConfigurationMode FA_S_NONE      /* no structural parameters */
#define MASK_fmi3ExitConfigurationMode FA_S_NONE
#define MASK_fmi3GetIntervalDecimal FA_S_NONE
#define MASK_fmi3GetIntervalFraction FA_S_NONE
#define MASK_fmi3GetShiftDecimal FA_S_NONE
#define MASK_fmi3GetShiftFraction FA_S_NONE
#define MASK_fmi3SetIntervalDecimal FA_S_NONE
#define MASK_fmi3SetIntervalFraction FA_S_NONE
#define MASK_fmi3SetShiftDecimal FA_S_NONE
#define MASK_fmi3SetShiftFraction FA_S_NONE
#define MASK_fmi3EvaluateDiscreteStates FA_S_NONE
#define MASK_fmi3UpdateDiscreteStates FA_S_NONE
#define MASK_fmi3EnterStepMode FA_S_NONE               /* from Event Mode only: ExitInitializationMode enters Step Mode */
#define MASK_fmi3GetOutputDerivatives (FA_S_STEP | FA_S_TERMINATED | FA_S_ERROR)
#define MASK_fmi3DoStep FA_S_STEP
/* model exchange and scheduled execution: a co-simulation instance never has their states */
#define MASK_fmi3EnterContinuousTimeMode FA_S_NONE
#define MASK_fmi3CompletedIntegratorStep FA_S_NONE
#define MASK_fmi3SetTime FA_S_NONE
#define MASK_fmi3SetContinuousStates FA_S_NONE
#define MASK_fmi3GetContinuousStateDerivatives FA_S_NONE
#define MASK_fmi3GetEventIndicators FA_S_NONE
#define MASK_fmi3GetContinuousStates FA_S_NONE
#define MASK_fmi3GetNominalsOfContinuousStates FA_S_NONE
#define MASK_fmi3GetNumberOfEventIndicators FA_S_ANY    /* answered (0) in any state */
#define MASK_fmi3GetNumberOfContinuousStates FA_S_ANY
#define MASK_fmi3ActivateModelPartition FA_S_NONE

/* the checks at the top of every function F: an instance, the state, then its arguments */
#define ASSERT_STATE(c, F)                                                                                       \
    do {                                                                                                         \
        if ((c) == NULL)                                                                                         \
            return fmi3Error;                                                                                    \
        if (fa_model_allowed(M(c), #F, MASK_##F) != FA_OK)                                                       \
            return fmi3Error;                                                                                    \
    } while (0)
#define ASSERT_ARRAY(c, F, p, n)                                                                                 \
    do {                                                                                                         \
        if (fa_model_array(M(c), #F, #p, (p), (n)) != FA_OK)                                                     \
            return fmi3Error;                                                                                    \
    } while (0)
#define ASSERT_POINTER(c, F, p)                                                                                  \
    do {                                                                                                         \
        if (fa_model_pointer(M(c), #F, #p, (p)) != FA_OK)                                                        \
            return fmi3Error;                                                                                    \
    } while (0)
/* the arrays of a get or set: this model has no array variables, one value per value reference */
#define ASSERT_VALUES(c, F, vr, nvr, values, nValues)                                                            \
    do {                                                                                                         \
        ASSERT_ARRAY(c, F, vr, nvr);                                                                             \
        ASSERT_ARRAY(c, F, values, nValues);                                                                     \
        if ((nValues) != (nvr)) {                                                                                \
            fa_model_log(M(c), FA_ERROR, "logStatusError", "%s: this model has no arrays (nValues %lu must "     \
                         "equal nValueReferences %lu)", #F, (unsigned long)(nValues), (unsigned long)(nvr));     \
            return fmi3Error;                                                                                    \
        }                                                                                                        \
    } while (0)
/* a function this FMU does not offer: Error, saying why (after the state check, unless it is
 * allowed in no state) */
#define UNSUPPORTED(c, F, what)                                                                                  \
    do {                                                                                                         \
        if ((c) == NULL)                                                                                         \
            return fmi3Error;                                                                                    \
        if (MASK_##F != FA_S_NONE && fa_model_allowed(M(c), #F, MASK_##F) != FA_OK)                              \
            return fmi3Error;                                                                                    \
        fa_model_log(M(c), FA_ERROR, "logStatusError", "%s: %s; nothing was changed", #F, what);                \
        return fmi3Error;                                                                                        \
    } while (0)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[])
{
    ASSERT_STATE(c, fmi3SetDebugLogging);
    return (fmi3Status)fa_model_set_logging(M(c), "fmi3SetDebugLogging", loggingOn, nCategories, categories);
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

/* instantiation refuses what this FMU cannot keep: an event mode (hasEventMode="false") and
 * intermediate variables (none has intermediateUpdate="true") */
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
    const char *why = NULL;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (instantiationToken == NULL || strcmp(instantiationToken, FA_MODEL_GUID) != 0)
        why = "wrong instantiation token: this binary is " FA_MODEL_GUID;
    else if (eventModeUsed)
        why = "eventModeUsed = true, but this FMU has no Event Mode (hasEventMode=\"false\")";
    else if (nRequiredIntermediateVariables > 0)
        why = "requiredIntermediateVariables given, but no variable of this FMU has intermediateUpdate=\"true\"";
    if (why != NULL) {
        if (logMessage != NULL)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError", why);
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
    (void)toleranceDefined; (void)tolerance;
    ASSERT_STATE(c, fmi3EnterInitializationMode);
    if (fa_model_setup(M(c), "fmi3EnterInitializationMode", startTime, stopTimeDefined, stopTime) != FA_OK)
        return fmi3Error;
    return (fmi3Status)fa_model_enter_init(M(c), startTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    ASSERT_STATE(c, fmi3ExitInitializationMode);
    return (fmi3Status)fa_model_exit_init(M(c));
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) { UNSUPPORTED(c, fmi3EnterEventMode, "event mode is not supported"); }

fmi3Status fmi3Terminate(fmi3Instance c)
{
    ASSERT_STATE(c, fmi3Terminate);
    return (fmi3Status)fa_model_terminate(M(c));
}

fmi3Status fmi3Reset(fmi3Instance c)
{
    ASSERT_STATE(c, fmi3Reset);
    fa_model_reset(M(c));
    return fmi3OK;
}

/* ------------------------------------------------------------------ values */
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    ASSERT_STATE(c, fmi3GetFloat64);
    ASSERT_VALUES(c, fmi3GetFloat64, vr, nvr, values, nValues);
    return (fmi3Status)fa_model_get_reals(M(c), vr, nvr, values, FA3_VR_TIME);
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues)
{
    ASSERT_STATE(c, fmi3GetInt32);
    ASSERT_VALUES(c, fmi3GetInt32, vr, nvr, values, nValues);
    return (fmi3Status)fa_model_get_ints(M(c), vr, nvr, values);
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    size_t i;
    double v;
    ASSERT_STATE(c, fmi3GetBoolean);
    ASSERT_VALUES(c, fmi3GetBoolean, vr, nvr, values, nValues);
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
    ASSERT_STATE(c, fmi3SetFloat64);
    ASSERT_VALUES(c, fmi3SetFloat64, vr, nvr, values, nValues);
    return (fmi3Status)fa_model_set_reals(M(c), "fmi3SetFloat64", vr, nvr, values);
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues)
{
    ASSERT_STATE(c, fmi3SetInt32);
    ASSERT_VALUES(c, fmi3SetInt32, vr, nvr, values, nValues);
    return (fmi3Status)fa_model_set_ints(M(c), vr, nvr, values);
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues)
{
    size_t i;
    ASSERT_STATE(c, fmi3SetBoolean);
    ASSERT_VALUES(c, fmi3SetBoolean, vr, nvr, values, nValues);
    for (i = 0; i < nvr; i++)               /* every value reference first: a refused call sets nothing */
        if (fa_model_check_set(M(c), FA_TYPE_B, vr[i]) != FA_OK)
            return fmi3Error;
    for (i = 0; i < nvr; i++)
        fa_model_set(M(c), FA_TYPE_B, vr[i], values[i] ? 1.0 : 0.0);
    return fmi3OK;
}

/* the Enumeration variables (the model description's <Enumeration>, FMI 3.0's Int64 API): `method`.
 * Their values are the model's Integer values; fmi3GetInt32/fmi3SetInt32 take them too, as the
 * FMI 2.0 glue's fmi2GetInteger does. */
static fa_status fmi3_enumeration(fa_model *m, const char *fn, fmi3ValueReference vr)
{
    if (vr == FA_V_method)
        return FA_OK;
    fa_model_log(m, FA_ERROR, "logStatusError", "%s: value reference %u (%s) is not an Enumeration variable (Int64 "
                 "API: method only); nothing was changed", fn, (unsigned)vr, vr < FA_NV ? fa_var_name(vr) :
                 vr == FA3_VR_TIME ? "time" : "unknown");
    return FA_ERROR;
}

fmi3Status fmi3GetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int64 values[], size_t nValues)
{
    size_t i;
    double v;
    ASSERT_STATE(c, fmi3GetInt64);
    ASSERT_VALUES(c, fmi3GetInt64, vr, nvr, values, nValues);
    for (i = 0; i < nvr; i++) {
        if (fmi3_enumeration(M(c), "fmi3GetInt64", vr[i]) != FA_OK || fa_model_get(M(c), FA_TYPE_I, vr[i], &v) != FA_OK)
            return fmi3Error;
        values[i] = (fmi3Int64)v;
    }
    return fmi3OK;
}

/* a value beyond the Int32 range is stored as it is (a double holds every Int64 that could name a
 * method exactly) and refused at ExitInitializationMode, as every value that is not a method */
fmi3Status fmi3SetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int64 values[],
                        size_t nValues)
{
    size_t i;
    ASSERT_STATE(c, fmi3SetInt64);
    ASSERT_VALUES(c, fmi3SetInt64, vr, nvr, values, nValues);
    for (i = 0; i < nvr; i++)               /* every value reference first: a refused call sets nothing */
        if (fmi3_enumeration(M(c), "fmi3SetInt64", vr[i]) != FA_OK || fa_model_check_set(M(c), FA_TYPE_I, vr[i]) != FA_OK)
            return fmi3Error;
    for (i = 0; i < nvr; i++)
        fa_model_set(M(c), FA_TYPE_I, vr[i], (double)values[i]);
    return fmi3OK;
}

/* the types this model has no variable of: only empty calls succeed */
#define NO_SUCH_TYPE(fn, T, CONST)                                                                               \
    fmi3Status fn(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, CONST T values[], size_t nValues)   \
    {                                                                                                            \
        (void)vr; (void)values; (void)nValues;                                                                   \
        ASSERT_STATE(c, fn);                                                                                     \
        if (nvr == 0)                                                                                            \
            return fmi3OK;                                                                                       \
        fa_model_log(M(c), FA_ERROR, "logStatusError", "%s", #fn ": this model has no variable of this type");  \
        return fmi3Error;                                                                                        \
    }
NO_SUCH_TYPE(fmi3GetFloat32, fmi3Float32, )
NO_SUCH_TYPE(fmi3GetInt8, fmi3Int8, )
NO_SUCH_TYPE(fmi3GetUInt8, fmi3UInt8, )
NO_SUCH_TYPE(fmi3GetInt16, fmi3Int16, )
NO_SUCH_TYPE(fmi3GetUInt16, fmi3UInt16, )
NO_SUCH_TYPE(fmi3GetUInt32, fmi3UInt32, )
NO_SUCH_TYPE(fmi3GetUInt64, fmi3UInt64, )
NO_SUCH_TYPE(fmi3GetString, fmi3String, )
NO_SUCH_TYPE(fmi3SetFloat32, fmi3Float32, const)
NO_SUCH_TYPE(fmi3SetInt8, fmi3Int8, const)
NO_SUCH_TYPE(fmi3SetUInt8, fmi3UInt8, const)
NO_SUCH_TYPE(fmi3SetInt16, fmi3Int16, const)
NO_SUCH_TYPE(fmi3SetUInt16, fmi3UInt16, const)
NO_SUCH_TYPE(fmi3SetUInt32, fmi3UInt32, const)
NO_SUCH_TYPE(fmi3SetUInt64, fmi3UInt64, const)
NO_SUCH_TYPE(fmi3SetString, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    ASSERT_STATE(c, fmi3GetBinary);
    if (nvr == 0)
        return fmi3OK;
    UNSUPPORTED(c, fmi3GetBinary, "this model has no Binary variables");
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    ASSERT_STATE(c, fmi3SetBinary);
    if (nvr == 0)
        return fmi3OK;
    UNSUPPORTED(c, fmi3SetBinary, "this model has no Binary variables");
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    (void)vr; (void)nvr; (void)values;
    UNSUPPORTED(c, fmi3GetClock, "this model has no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    (void)vr; (void)nvr; (void)values;
    UNSUPPORTED(c, fmi3SetClock, "this model has no clocks");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    UNSUPPORTED(c, fmi3GetNumberOfVariableDependencies, "variable dependencies are not provided");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    UNSUPPORTED(c, fmi3GetVariableDependencies, "variable dependencies are not provided");
}

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    ASSERT_STATE(c, fmi3GetFMUState);
    ASSERT_POINTER(c, fmi3GetFMUState, FMUState);
    return (fmi3Status)fa_model_get_state(M(c), (void **)FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState)
{
    ASSERT_STATE(c, fmi3SetFMUState);
    return (fmi3Status)fa_model_set_state(M(c), FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    ASSERT_STATE(c, fmi3FreeFMUState);
    return (fmi3Status)fa_model_free_state(M(c), FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size)
{
    ASSERT_STATE(c, fmi3SerializedFMUStateSize);
    ASSERT_POINTER(c, fmi3SerializedFMUStateSize, size);
    return (fmi3Status)fa_model_state_image_size(M(c), FMUState, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{
    ASSERT_STATE(c, fmi3SerializeFMUState);
    return (fmi3Status)fa_model_serialize(M(c), FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    ASSERT_STATE(c, fmi3DeserializeFMUState);
    ASSERT_POINTER(c, fmi3DeserializeFMUState, FMUState);
    return (fmi3Status)fa_model_deserialize(M(c), serializedState, size, (void **)FMUState);
}

/* ------------------------------------------------------------------ not offered */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    UNSUPPORTED(c, fmi3GetDirectionalDerivative, "directional derivatives are not provided");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    UNSUPPORTED(c, fmi3GetAdjointDerivative, "adjoint derivatives are not provided");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c)
{
    UNSUPPORTED(c, fmi3EnterConfigurationMode, "this model has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance c)
{
    UNSUPPORTED(c, fmi3ExitConfigurationMode, "this model has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    UNSUPPORTED(c, fmi3GetIntervalDecimal, "this model has no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    UNSUPPORTED(c, fmi3GetIntervalFraction, "this model has no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    UNSUPPORTED(c, fmi3GetShiftDecimal, "this model has no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED(c, fmi3GetShiftFraction, "this model has no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[])
{
    (void)vr; (void)nvr; (void)intervals;
    UNSUPPORTED(c, fmi3SetIntervalDecimal, "this model has no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED(c, fmi3SetIntervalFraction, "this model has no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    UNSUPPORTED(c, fmi3SetShiftDecimal, "this model has no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED(c, fmi3SetShiftFraction, "this model has no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c)
{
    UNSUPPORTED(c, fmi3EvaluateDiscreteStates, "event mode is not supported");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    UNSUPPORTED(c, fmi3UpdateDiscreteStates, "event mode is not supported");
}

/* ------------------------------------------------------------------ co-simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance c)
{
    UNSUPPORTED(c, fmi3EnterStepMode, "this FMU has no Event Mode to leave: fmi3ExitInitializationMode enters Step "
                                      "Mode");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    UNSUPPORTED(c, fmi3GetOutputDerivatives, "output derivatives are not provided (maxOutputDerivativeOrder=0)");
}

/* the output flags are written on every return (none raised); lastSuccessfulTime is the FMU's time:
 * t + h after a step, the unchanged time after a refused call */
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    fa_status st = FA_ERROR;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c == NULL)
        return fmi3Error;
    if (fa_model_allowed(M(c), "fmi3DoStep", MASK_fmi3DoStep) == FA_OK &&
        fa_model_check_step(M(c), "fmi3DoStep", currentCommunicationPoint, communicationStepSize) == FA_OK &&
        fa_model_check_dt_max(M(c), "fmi3DoStep", communicationStepSize) == FA_OK)
        st = fa_model_do_step(M(c), currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded != NULL)
        *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != NULL)
        *terminateSimulation = fmi3False;
    if (earlyReturn != NULL)
        *earlyReturn = fmi3False;
    if (lastSuccessfulTime != NULL)
        *lastSuccessfulTime = M(c)->s.time;
    return (fmi3Status)st;
}

/* ------------------------------------------------------------------ model exchange and scheduled
 * execution: not offered (instantiation refuses), exported so that hosts that bind every FMI 3.0
 * function (fmpy does) can load the library */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c)
{
    UNSUPPORTED(c, fmi3EnterContinuousTimeMode, "model exchange is not supported");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    UNSUPPORTED(c, fmi3CompletedIntegratorStep, "model exchange is not supported");
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time)
{
    (void)time;
    UNSUPPORTED(c, fmi3SetTime, "model exchange is not supported");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx)
{
    (void)x; (void)nx;
    UNSUPPORTED(c, fmi3SetContinuousStates, "model exchange is not supported");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 derivatives[], size_t nx)
{
    (void)derivatives; (void)nx;
    UNSUPPORTED(c, fmi3GetContinuousStateDerivatives, "model exchange is not supported");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 eventIndicators[], size_t ni)
{
    (void)eventIndicators; (void)ni;
    UNSUPPORTED(c, fmi3GetEventIndicators, "model exchange is not supported");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx)
{
    (void)x; (void)nx;
    UNSUPPORTED(c, fmi3GetContinuousStates, "model exchange is not supported");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t nx)
{
    (void)nominals; (void)nx;
    UNSUPPORTED(c, fmi3GetNominalsOfContinuousStates, "model exchange is not supported");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n)
{
    ASSERT_STATE(c, fmi3GetNumberOfEventIndicators);
    ASSERT_POINTER(c, fmi3GetNumberOfEventIndicators, n);
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n)
{
    ASSERT_STATE(c, fmi3GetNumberOfContinuousStates);
    ASSERT_POINTER(c, fmi3GetNumberOfContinuousStates, n);
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference, fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    UNSUPPORTED(c, fmi3ActivateModelPartition, "scheduled execution is not supported");
}
