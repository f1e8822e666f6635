/* fmi2.c - the FMI 2.0 co-simulation interface of the model (model.h), written once: every
 * function checks that it is allowed in the instance's state (its MASK_ below, the calling
 * sequence of the FMI 2.0 standard, section 4.2.4) and its array and pointer arguments, then maps
 * them onto fa_model_* and returns the model's status.  A refused call returns fmi2Error, logs why
 * and changes nothing.  The instance is allocated here, once, with the host's allocateMemory, and
 * freed with its freeMemory. */
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

typedef struct {
    fa_model m;                               /* first: a fa_model * is the component */
    fmi2CallbackFunctions cb;
    char name[64];
} fmi2_instance;

/* the message is passed as the format string with every '%' doubled (hosts that print it
 * unformatted, as fmpy's ctypes callback must, still show the text; formatting hosts too) */
static void fmi2_log(void *env, fa_status status, const char *category, const char *message)
{
    fmi2_instance *c = (fmi2_instance *)env;
    char buf[1024];
    size_t i, j = 0;
    if (c->cb.logger == NULL)
        return;
    for (i = 0; message[i] != '\0' && j + 2 < sizeof buf; i++) {
        if (message[i] == '%')
            buf[j++] = '%';
        buf[j++] = message[i];
    }
    buf[j] = '\0';
    c->cb.logger(c->cb.componentEnvironment, c->name, (fmi2Status)status, category, buf);
}

#define M(c) (&((fmi2_instance *)(c))->m)

/* ------------------------------------------------------------------ the allowed states
 * One mask per function (FA_S_* of model.h), the FMI 2.0 co-simulation table: Instantiated,
 * Initialization Mode, Step Mode (stepComplete; this FMU has no asynchronous step), Terminated and
 * Error (after a refused ExitInitializationMode).  fmi2Terminate is allowed in Error too, so that a
 * host that terminates before freeing on every path gets no second Error. */
#define MASK_fmi2SetDebugLogging FA_S_ANY
#define MASK_fmi2SetupExperiment FA_S_INSTANTIATED
#define MASK_fmi2EnterInitializationMode FA_S_INSTANTIATED
#define MASK_fmi2ExitInitializationMode FA_S_INIT
#define MASK_fmi2Terminate (FA_S_STEP | FA_S_ERROR)
#define MASK_fmi2Reset FA_S_ANY
#define MASK_fmi2GetReal (FA_S_INIT | FA_S_STEP | FA_S_TERMINATED | FA_S_ERROR)
#define MASK_fmi2GetInteger MASK_fmi2GetReal
#define MASK_fmi2GetBoolean MASK_fmi2GetReal
#define MASK_fmi2GetString MASK_fmi2GetReal
#define MASK_fmi2SetReal (FA_S_INSTANTIATED | FA_S_INIT | FA_S_STEP)
#define MASK_fmi2SetInteger MASK_fmi2SetReal
#define MASK_fmi2SetBoolean MASK_fmi2SetReal
#define MASK_fmi2SetString MASK_fmi2SetReal
#define MASK_fmi2GetFMUstate FA_S_ANY
#define MASK_fmi2SetFMUstate FA_S_ANY
#define MASK_fmi2FreeFMUstate FA_S_ANY
#define MASK_fmi2SerializedFMUstateSize FA_S_ANY
#define MASK_fmi2SerializeFMUstate FA_S_ANY
#define MASK_fmi2DeSerializeFMUstate FA_S_ANY
#define MASK_fmi2GetDirectionalDerivative (FA_S_INIT | FA_S_STEP | FA_S_TERMINATED | FA_S_ERROR)
#define MASK_fmi2SetRealInputDerivatives (FA_S_INSTANTIATED | FA_S_INIT | FA_S_STEP)
#define MASK_fmi2GetRealOutputDerivatives (FA_S_STEP | FA_S_TERMINATED | FA_S_ERROR)
#define MASK_fmi2DoStep FA_S_STEP
#define MASK_fmi2CancelStep FA_S_NONE       /* only while a step is pending: doStep never returns fmi2Pending */
#define MASK_fmi2GetStatus (FA_S_STEP | FA_S_TERMINATED)
#define MASK_fmi2GetRealStatus MASK_fmi2GetStatus
#define MASK_fmi2GetIntegerStatus MASK_fmi2GetStatus
#define MASK_fmi2GetBooleanStatus MASK_fmi2GetStatus
#define MASK_fmi2GetStringStatus MASK_fmi2GetStatus

/* the checks at the top of every function F: an instance, the state, then its arguments */
#define ASSERT_STATE(c, F)                                                                                       \
    do {                                                                                                         \
        if ((c) == NULL)                                                                                         \
            return fmi2Error;                                                                                    \
        if (fa_model_allowed(M(c), #F, MASK_##F) != FA_OK)                                                       \
            return fmi2Error;                                                                                    \
    } while (0)
#define ASSERT_ARRAY(c, F, p, n)                                                                                 \
    do {                                                                                                         \
        if (fa_model_array(M(c), #F, #p, (p), (n)) != FA_OK)                                                     \
            return fmi2Error;                                                                                    \
    } while (0)
#define ASSERT_POINTER(c, F, p)                                                                                  \
    do {                                                                                                         \
        if (fa_model_pointer(M(c), #F, #p, (p)) != FA_OK)                                                        \
            return fmi2Error;                                                                                    \
    } while (0)
/* a function this FMU does not offer: Error, saying why (after the state check, unless it is
 * allowed in no state) */
#define UNSUPPORTED(c, F, what)                                                                                  \
    do {                                                                                                         \
        if ((c) == NULL)                                                                                         \
            return fmi2Error;                                                                                    \
        if (MASK_##F != FA_S_NONE && fa_model_allowed(M(c), #F, MASK_##F) != FA_OK)                              \
            return fmi2Error;                                                                                    \
        fa_model_log(M(c), FA_ERROR, "logStatusError", "%s: %s; nothing was changed", #F, what);                \
        return fmi2Error;                                                                                        \
    } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    ASSERT_STATE(c, fmi2SetDebugLogging);
    return (fmi2Status)fa_model_set_logging(M(c), "fmi2SetDebugLogging", loggingOn != fmi2False, nCategories,
                                            categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    fmi2_instance *c;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL)
        return NULL;
    if (fmuType != fmi2CoSimulation || fmuGUID == NULL || strcmp(fmuGUID, FA_MODEL_GUID) != 0) {
        if (functions->logger != NULL)
            functions->logger(functions->componentEnvironment, instanceName ? instanceName : "", fmi2Error,
                              "logStatusError", "%s",
                              fmuType != fmi2CoSimulation ? "this FMU supports co-simulation only"
                                                          : "wrong GUID: this binary is " FA_MODEL_GUID);
        return NULL;
    }
    c = (fmi2_instance *)functions->allocateMemory(1, sizeof *c);
    if (c == NULL)
        return NULL;
    memset(c, 0, sizeof *c);
    c->cb = *functions;
    if (instanceName != NULL) {
        strncpy(c->name, instanceName, sizeof c->name - 1);
    }
    fa_model_init(&c->m, instanceName, fmi2_log, c, loggingOn != fmi2False);
    return c;
}

void fmi2FreeInstance(fmi2Component c)
{
    fmi2_instance *i = (fmi2_instance *)c;
    if (i != NULL)
        i->cb.freeMemory(i);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined;
    (void)tolerance;
    ASSERT_STATE(c, fmi2SetupExperiment);
    return (fmi2Status)fa_model_setup(M(c), "fmi2SetupExperiment", startTime, stopTimeDefined != fmi2False,
                                      stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ASSERT_STATE(c, fmi2EnterInitializationMode);
    return (fmi2Status)fa_model_enter_init(M(c), M(c)->s.time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    ASSERT_STATE(c, fmi2ExitInitializationMode);
    return (fmi2Status)fa_model_exit_init(M(c));
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ASSERT_STATE(c, fmi2Terminate);
    return (fmi2Status)fa_model_terminate(M(c));
}

fmi2Status fmi2Reset(fmi2Component c)
{
    ASSERT_STATE(c, fmi2Reset);
    fa_model_reset(M(c));
    return fmi2OK;
}

/* ------------------------------------------------------------------ values */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    ASSERT_STATE(c, fmi2GetReal);
    ASSERT_ARRAY(c, fmi2GetReal, vr, nvr);
    ASSERT_ARRAY(c, fmi2GetReal, value, nvr);
    return (fmi2Status)fa_model_get_reals(M(c), vr, nvr, value, -1);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    ASSERT_STATE(c, fmi2GetInteger);
    ASSERT_ARRAY(c, fmi2GetInteger, vr, nvr);
    ASSERT_ARRAY(c, fmi2GetInteger, value, nvr);
    return (fmi2Status)fa_model_get_ints(M(c), vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    size_t i;
    double v;
    ASSERT_STATE(c, fmi2GetBoolean);
    ASSERT_ARRAY(c, fmi2GetBoolean, vr, nvr);
    ASSERT_ARRAY(c, fmi2GetBoolean, value, nvr);
    for (i = 0; i < nvr; i++) {
        if (fa_model_get(M(c), FA_TYPE_B, vr[i], &v) != FA_OK)
            return fmi2Error;
        value[i] = v != 0.0 ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)vr;
    (void)value;
    ASSERT_STATE(c, fmi2GetString);
    if (nvr == 0)
        return fmi2OK;
    fa_model_log(M(c), FA_ERROR, "logStatusError", "fmi2GetString: this model has no String variables");
    return fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    ASSERT_STATE(c, fmi2SetReal);
    ASSERT_ARRAY(c, fmi2SetReal, vr, nvr);
    ASSERT_ARRAY(c, fmi2SetReal, value, nvr);
    return (fmi2Status)fa_model_set_reals(M(c), "fmi2SetReal", vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    ASSERT_STATE(c, fmi2SetInteger);
    ASSERT_ARRAY(c, fmi2SetInteger, vr, nvr);
    ASSERT_ARRAY(c, fmi2SetInteger, value, nvr);
    return (fmi2Status)fa_model_set_ints(M(c), vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    size_t i;
    ASSERT_STATE(c, fmi2SetBoolean);
    ASSERT_ARRAY(c, fmi2SetBoolean, vr, nvr);
    ASSERT_ARRAY(c, fmi2SetBoolean, value, nvr);
    for (i = 0; i < nvr; i++)               /* every value reference first: a refused call sets nothing */
        if (fa_model_check_set(M(c), FA_TYPE_B, vr[i]) != FA_OK)
            return fmi2Error;
    for (i = 0; i < nvr; i++)
        fa_model_set(M(c), FA_TYPE_B, vr[i], value[i] != fmi2False ? 1.0 : 0.0);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)vr;
    (void)value;
    ASSERT_STATE(c, fmi2SetString);
    if (nvr == 0)
        return fmi2OK;
    fa_model_log(M(c), FA_ERROR, "logStatusError", "fmi2SetString: this model has no String variables");
    return fmi2Error;
}

/* ------------------------------------------------------------------ FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ASSERT_STATE(c, fmi2GetFMUstate);
    ASSERT_POINTER(c, fmi2GetFMUstate, FMUstate);
    return (fmi2Status)fa_model_get_state(M(c), (void **)FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    ASSERT_STATE(c, fmi2SetFMUstate);
    return (fmi2Status)fa_model_set_state(M(c), FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ASSERT_STATE(c, fmi2FreeFMUstate);
    return (fmi2Status)fa_model_free_state(M(c), FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    ASSERT_STATE(c, fmi2SerializedFMUstateSize);
    ASSERT_POINTER(c, fmi2SerializedFMUstateSize, size);
    return (fmi2Status)fa_model_state_image_size(M(c), FMUstate, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    ASSERT_STATE(c, fmi2SerializeFMUstate);
    return (fmi2Status)fa_model_serialize(M(c), FMUstate, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    ASSERT_STATE(c, fmi2DeSerializeFMUstate);
    ASSERT_POINTER(c, fmi2DeSerializeFMUstate, FMUstate);
    return (fmi2Status)fa_model_deserialize(M(c), (const unsigned char *)serializedState, size, (void **)FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    UNSUPPORTED(c, fmi2GetDirectionalDerivative, "directional derivatives are not provided");
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    UNSUPPORTED(c, fmi2SetRealInputDerivatives, "input derivatives are not supported (canInterpolateInputs=false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    UNSUPPORTED(c, fmi2GetRealOutputDerivatives, "output derivatives are not provided (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    ASSERT_STATE(c, fmi2DoStep);
    if (fa_model_check_step(M(c), "fmi2DoStep", currentCommunicationPoint, communicationStepSize) != FA_OK ||
        fa_model_check_dt_max(M(c), "fmi2DoStep", communicationStepSize) != FA_OK)
        return fmi2Error;
    return (fmi2Status)fa_model_do_step(M(c), currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    UNSUPPORTED(c, fmi2CancelStep, "no step is pending (fmi2DoStep never returns fmi2Pending)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    ASSERT_STATE(c, fmi2GetStatus);
    ASSERT_POINTER(c, fmi2GetStatus, value);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    ASSERT_STATE(c, fmi2GetRealStatus);
    ASSERT_POINTER(c, fmi2GetRealStatus, value);
    if (s == fmi2LastSuccessfulTime) {
        *value = M(c)->s.time;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    ASSERT_STATE(c, fmi2GetIntegerStatus);
    ASSERT_POINTER(c, fmi2GetIntegerStatus, value);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    ASSERT_STATE(c, fmi2GetBooleanStatus);
    ASSERT_POINTER(c, fmi2GetBooleanStatus, value);
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    ASSERT_STATE(c, fmi2GetStringStatus);
    ASSERT_POINTER(c, fmi2GetStringStatus, value);
    return fmi2Discard;
}
