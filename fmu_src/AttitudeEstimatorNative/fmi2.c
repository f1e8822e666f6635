/* fmi2.c - the FMI 2.0 co-simulation interface of the model (model.h), written once: every
 * function maps its arguments onto fa_model_* and returns the model's status.  The instance is
 * allocated here, once, with the host's allocateMemory, and freed with its freeMemory. */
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
#define CHECK(c)                                                                                                 \
    if ((c) == NULL)                                                                                             \
    return fmi2Error

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    (void)nCategories;
    (void)categories;
    CHECK(c);
    M(c)->logging_on = loggingOn != fmi2False;
    return fmi2OK;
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
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK(c);
    M(c)->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK(c);
    return (fmi2Status)fa_model_enter_init(M(c), M(c)->s.time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK(c);
    return (fmi2Status)fa_model_exit_init(M(c));
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK(c);
    return (fmi2Status)fa_model_terminate(M(c));
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK(c);
    fa_model_reset(M(c));
    return fmi2OK;
}

/* ------------------------------------------------------------------ values */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    CHECK(c);
    return (fmi2Status)fa_model_get_reals(M(c), vr, nvr, value, -1);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    CHECK(c);
    return (fmi2Status)fa_model_get_ints(M(c), vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    size_t i;
    double v;
    CHECK(c);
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
    CHECK(c);
    if (nvr == 0)
        return fmi2OK;
    fa_model_log(M(c), FA_ERROR, "logStatusError", "this model has no String variables");
    return fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    CHECK(c);
    return (fmi2Status)fa_model_set_reals(M(c), vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    CHECK(c);
    return (fmi2Status)fa_model_set_ints(M(c), vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    size_t i;
    CHECK(c);
    for (i = 0; i < nvr; i++)
        if (fa_model_set(M(c), FA_TYPE_B, vr[i], value[i] != fmi2False ? 1.0 : 0.0) != FA_OK)
            return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)vr;
    (void)value;
    CHECK(c);
    if (nvr == 0)
        return fmi2OK;
    fa_model_log(M(c), FA_ERROR, "logStatusError", "this model has no String variables");
    return fmi2Error;
}

/* ------------------------------------------------------------------ FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK(c);
    return (fmi2Status)fa_model_get_state(M(c), (void **)FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    CHECK(c);
    return (fmi2Status)fa_model_set_state(M(c), FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK(c);
    return (fmi2Status)fa_model_free_state(M(c), FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    CHECK(c);
    return (fmi2Status)fa_model_state_image_size(M(c), FMUstate, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    CHECK(c);
    return (fmi2Status)fa_model_serialize(M(c), FMUstate, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    CHECK(c);
    return (fmi2Status)fa_model_deserialize(M(c), (const unsigned char *)serializedState, size, (void **)FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    CHECK(c);
    fa_model_log(M(c), FA_ERROR, "logStatusError", "directional derivatives are not provided");
    return fmi2Error;
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    CHECK(c);
    fa_model_log(M(c), FA_ERROR, "logStatusError", "input derivatives are not supported (canInterpolateInputs=false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    CHECK(c);
    fa_model_log(M(c), FA_ERROR, "logStatusError", "output derivatives are not provided (maxOutputDerivativeOrder=0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c);
    return (fmi2Status)fa_model_do_step(M(c), currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    CHECK(c);
    return fmi2Error; /* doStep never returns fmi2Pending */
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s; (void)value;
    CHECK(c);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK(c);
    if (s == fmi2LastSuccessfulTime) {
        *value = M(c)->s.time;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s; (void)value;
    CHECK(c);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK(c);
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s; (void)value;
    CHECK(c);
    return fmi2Discard;
}
