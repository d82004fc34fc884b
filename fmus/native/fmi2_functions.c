/* The FMI 2.0 co-simulation entry points over instance.c. */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"
#include "model_variables.h"

/* FMI 2.0's logger takes a format string: every '%' of a finished message is doubled. */
static void log_escaped(const fmi2CallbackFunctions *callbacks, const char *name,
                        fmi2Status status, const char *category, const char *message)
{
    char escaped[2048];
    size_t i, j = 0;
    for (i = 0; message[i] != '\0' && j + 2 < sizeof escaped; i++) {
        if (message[i] == '%')
            escaped[j++] = '%';
        escaped[j++] = message[i];
    }
    escaped[j] = '\0';
    callbacks->logger(callbacks->componentEnvironment, name, status, category, escaped);
}

static void log_fmi2(void *host, const char *name, Status status, const char *category,
                 const char *message)
{
    log_escaped(host, name, (fmi2Status)status, category, message);
}

/* Allocated with the host's memory functions when it gives them, else the C library's. */
typedef struct {
    Instance *instance;
    fmi2CallbackFunctions callbacks;
} Component;

#define CHECK(c, call)                                                   \
    Instance *instance = (c) != NULL ? ((Component *)(c))->instance : NULL; \
    if (instance_check(instance, call) != STATUS_OK)                     \
        return fmi2Error

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Allocate allocate = calloc;
    Release release = free;
    Component *component;
    const char *problem = NULL;
    if (functions != NULL && functions->allocateMemory != NULL && functions->freeMemory != NULL) {
        allocate = functions->allocateMemory;
        release = functions->freeMemory;
    }
    if (instanceName == NULL)
        problem = "fmi2Instantiate: no instance name";
    else if (fmuType != fmi2CoSimulation)
        problem = "fmi2Instantiate: this FMU implements co-simulation only";
    else if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_INSTANTIATION_TOKEN) != 0)
        problem = "fmi2Instantiate: the GUID is not this FMU's (" MODEL_INSTANTIATION_TOKEN ")";
    if (problem != NULL) {
        if (functions != NULL && functions->logger != NULL)
            log_escaped(functions, instanceName ? instanceName : "?", fmi2Error,
                        "logStatusError", problem);
        return NULL;
    }
    component = allocate(1, sizeof *component);
    if (component == NULL)
        return NULL;
    if (functions != NULL)
        component->callbacks = *functions;
    component->instance = instance_new(instanceName,
                                       functions != NULL && functions->logger != NULL ? log_fmi2
                                                                                      : NULL,
                                       &component->callbacks, loggingOn, allocate, release);
    if (component->instance == NULL) {
        release(component);
        return NULL;
    }
    return component;
}

void fmi2FreeInstance(fmi2Component c)
{
    Component *component = c;
    Release release;
    if (component == NULL || instance_check(component->instance, "fmi2FreeInstance"))
        return;
    release = component->instance->release;
    instance_free(component->instance);
    component->instance = NULL;
    release(component);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    CHECK(c, "fmi2SetDebugLogging");
    instance->debug_logging = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    CHECK(c, "fmi2SetupExperiment");
    return (fmi2Status)instance_setup(instance, "fmi2SetupExperiment", startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK(c, "fmi2EnterInitializationMode");
    return (fmi2Status)instance_enter_initialization(instance, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK(c, "fmi2ExitInitializationMode");
    return (fmi2Status)instance_exit_initialization(instance, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK(c, "fmi2Terminate");
    return (fmi2Status)instance_terminate(instance, "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK(c, "fmi2Reset");
    return (fmi2Status)instance_reset(instance, "fmi2Reset");
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    CHECK(c, "fmi2GetReal");
    return (fmi2Status)instance_get_real(instance, "fmi2GetReal", vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    CHECK(c, "fmi2GetInteger");
    return (fmi2Status)instance_get_integer(instance, "fmi2GetInteger", vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    CHECK(c, "fmi2GetBoolean");
    return (fmi2Status)instance_no_variables(instance, "fmi2GetBoolean", vr, nvr, "Boolean");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    CHECK(c, "fmi2GetString");
    return (fmi2Status)instance_no_variables(instance, "fmi2GetString", vr, nvr, "String");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    CHECK(c, "fmi2SetReal");
    return (fmi2Status)instance_set_real(instance, "fmi2SetReal", vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    CHECK(c, "fmi2SetInteger");
    return (fmi2Status)instance_set_integer(instance, "fmi2SetInteger", vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    CHECK(c, "fmi2SetBoolean");
    return (fmi2Status)instance_no_variables(instance, "fmi2SetBoolean", vr, nvr, "Boolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    CHECK(c, "fmi2SetString");
    return (fmi2Status)instance_no_variables(instance, "fmi2SetString", vr, nvr, "String");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK(c, "fmi2GetFMUstate");
    return (fmi2Status)instance_get_state(instance, "fmi2GetFMUstate", FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    CHECK(c, "fmi2SetFMUstate");
    return (fmi2Status)instance_set_state(instance, "fmi2SetFMUstate", FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK(c, "fmi2FreeFMUstate");
    return (fmi2Status)instance_free_state(instance, "fmi2FreeFMUstate", FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    CHECK(c, "fmi2SerializedFMUstateSize");
    if (size == NULL)
        return (fmi2Status)instance_log(instance, STATUS_ERROR, "fmi2SerializedFMUstateSize",
                                        "NULL size pointer");
    *size = instance_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    CHECK(c, "fmi2SerializeFMUstate");
    return (fmi2Status)instance_serialize_state(instance, "fmi2SerializeFMUstate", FMUstate,
                                                (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    CHECK(c, "fmi2DeSerializeFMUstate");
    return (fmi2Status)instance_deserialize_state(instance, "fmi2DeSerializeFMUstate",
                                                  (const unsigned char *)serializedState, size,
                                                  FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    CHECK(c, "fmi2GetDirectionalDerivative");
    return (fmi2Status)instance_unsupported(instance, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    CHECK(c, "fmi2SetRealInputDerivatives");
    return (fmi2Status)instance_unsupported(instance, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    CHECK(c, "fmi2GetRealOutputDerivatives");
    return (fmi2Status)instance_unsupported(instance, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    CHECK(c, "fmi2DoStep");
    return (fmi2Status)instance_do_step(instance, "fmi2DoStep", currentCommunicationPoint,
                                        communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    CHECK(c, "fmi2CancelStep");
    return (fmi2Status)instance_unsupported(instance, "fmi2CancelStep");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    CHECK(c, "fmi2GetStatus");
    return (fmi2Status)instance_unsupported(instance, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK(c, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime || value == NULL)
        return (fmi2Status)instance_unsupported(instance, "fmi2GetRealStatus");
    *value = instance->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    CHECK(c, "fmi2GetIntegerStatus");
    return (fmi2Status)instance_unsupported(instance, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK(c, "fmi2GetBooleanStatus");
    return (fmi2Status)instance_unsupported(instance, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    CHECK(c, "fmi2GetStringStatus");
    return (fmi2Status)instance_unsupported(instance, "fmi2GetStringStatus");
}
