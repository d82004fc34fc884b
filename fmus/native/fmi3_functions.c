/* The FMI 3.0 co-simulation entry points over instance.c. Every function of the FMI 3.0
 * API is defined (a host may bind them all); those of interfaces or types this FMU does
 * not have return fmi3Error with a log message. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "instance.h"
#include "model_variables.h"

typedef struct {
    Instance *instance;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
} Component;

static void log3(void *host, const char *name, Status status, const char *category,
                 const char *message)
{
    const Component *component = host;
    component->log_message(component->environment, (fmi3Status)status, category, message);
}

#define CHECK(c, call)                                                        \
    Instance *instance = (c) != NULL ? ((Component *)(c))->instance : NULL;  \
    if (instance_check(instance, call) != STATUS_OK)                          \
        return fmi3Error

/* FMI 3.0 passes arrays' value counts apart; scalars only here, so they must agree. */
#define CHECK_COUNTS(call, nvr, nValues)                                              \
    if ((nvr) != (nValues))                                                          \
        return (fmi3Status)instance_log(instance, STATUS_ERROR, call,                 \
                                        "%lu values for %lu value references (this "  \
                                        "FMU has scalar variables only)",             \
                                        (unsigned long)(nValues), (unsigned long)(nvr))

#define UNSUPPORTED(name, ...)                                           \
    fmi3Status name(fmi3Instance c, __VA_ARGS__)                         \
    {                                                                    \
        CHECK(c, #name);                                                 \
        return (fmi3Status)instance_unsupported(instance, #name);        \
    }
#define UNSUPPORTED0(name)                                               \
    fmi3Status name(fmi3Instance c)                                      \
    {                                                                    \
        CHECK(c, #name);                                                 \
        return (fmi3Status)instance_unsupported(instance, #name);        \
    }
/* Getters and setters of the types no variable has. */
#define NO_VARIABLES(name, type_name, values_type)                                     \
    fmi3Status name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,       \
                    values_type values[], size_t nValues)                             \
    {                                                                                \
        CHECK(c, #name);                                                             \
        return (fmi3Status)instance_no_variables(instance, #name, vr, nvr, type_name); \
    }

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    CHECK(c, "fmi3SetDebugLogging");
    instance->debug_logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName,
                                         fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Component *component;
    const char *problem = NULL;
    if (instanceName == NULL)
        problem = "fmi3InstantiateCoSimulation: no instance name";
    else if (instantiationToken == NULL
             || strcmp(instantiationToken, MODEL_INSTANTIATION_TOKEN) != 0)
        problem = "fmi3InstantiateCoSimulation: the instantiation token is not this FMU's ("
                  MODEL_INSTANTIATION_TOKEN ")";
    else if (eventModeUsed)
        problem = "fmi3InstantiateCoSimulation: this FMU has no event mode";
    if (problem != NULL) {
        if (logMessage != NULL)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError", problem);
        return NULL;
    }
    component = calloc(1, sizeof *component);
    if (component == NULL)
        return NULL;
    component->environment = instanceEnvironment;
    component->log_message = logMessage;
    component->instance = instance_new(instanceName, logMessage != NULL ? log3 : NULL,
                                       component, loggingOn, calloc, free);
    if (component->instance == NULL) {
        free(component);
        return NULL;
    }
    component->instance->time_reference = MODEL_N_VARIABLES;
    return component;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    if (logMessage != NULL)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: this FMU implements co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
                                               fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    if (logMessage != NULL)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU implements co-simulation "
                   "only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c)
{
    Component *component = c;
    if (component == NULL || instance_check(component->instance, "fmi3FreeInstance"))
        return;
    instance_free(component->instance);
    component->instance = NULL;
    free(component);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    CHECK(c, "fmi3EnterInitializationMode");
    if (instance_setup(instance, "fmi3EnterInitializationMode", startTime) != STATUS_OK)
        return fmi3Error;
    return (fmi3Status)instance_enter_initialization(instance, "fmi3EnterInitializationMode");
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    CHECK(c, "fmi3ExitInitializationMode");
    return (fmi3Status)instance_exit_initialization(instance, "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance c)
{
    CHECK(c, "fmi3Terminate");
    return (fmi3Status)instance_terminate(instance, "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance c)
{
    CHECK(c, "fmi3Reset");
    return (fmi3Status)instance_reset(instance, "fmi3Reset");
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    CHECK(c, "fmi3GetFloat64");
    CHECK_COUNTS("fmi3GetFloat64", nvr, nValues);
    return (fmi3Status)instance_get_real(instance, "fmi3GetFloat64", vr, nvr, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    CHECK(c, "fmi3SetFloat64");
    CHECK_COUNTS("fmi3SetFloat64", nvr, nValues);
    return (fmi3Status)instance_set_real(instance, "fmi3SetFloat64", vr, nvr, values);
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues)
{
    CHECK(c, "fmi3GetInt32");
    CHECK_COUNTS("fmi3GetInt32", nvr, nValues);
    return (fmi3Status)instance_get_integer(instance, "fmi3GetInt32", vr, nvr, values);
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues)
{
    CHECK(c, "fmi3SetInt32");
    CHECK_COUNTS("fmi3SetInt32", nvr, nValues);
    return (fmi3Status)instance_set_integer(instance, "fmi3SetInt32", vr, nvr, values);
}

NO_VARIABLES(fmi3GetFloat32, "Float32", fmi3Float32)
NO_VARIABLES(fmi3GetInt8, "Int8", fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, "UInt8", fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, "Int16", fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, "UInt16", fmi3UInt16)
NO_VARIABLES(fmi3GetUInt32, "UInt32", fmi3UInt32)
NO_VARIABLES(fmi3GetInt64, "Int64", fmi3Int64)
NO_VARIABLES(fmi3GetUInt64, "UInt64", fmi3UInt64)
NO_VARIABLES(fmi3GetBoolean, "Boolean", fmi3Boolean)
NO_VARIABLES(fmi3GetString, "String", fmi3String)
NO_VARIABLES(fmi3SetFloat32, "Float32", const fmi3Float32)
NO_VARIABLES(fmi3SetInt8, "Int8", const fmi3Int8)
NO_VARIABLES(fmi3SetUInt8, "UInt8", const fmi3UInt8)
NO_VARIABLES(fmi3SetInt16, "Int16", const fmi3Int16)
NO_VARIABLES(fmi3SetUInt16, "UInt16", const fmi3UInt16)
NO_VARIABLES(fmi3SetUInt32, "UInt32", const fmi3UInt32)
NO_VARIABLES(fmi3SetInt64, "Int64", const fmi3Int64)
NO_VARIABLES(fmi3SetUInt64, "UInt64", const fmi3UInt64)
NO_VARIABLES(fmi3SetBoolean, "Boolean", const fmi3Boolean)
NO_VARIABLES(fmi3SetString, "String", const fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    CHECK(c, "fmi3GetBinary");
    return (fmi3Status)instance_no_variables(instance, "fmi3GetBinary", vr, nvr, "Binary");
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    CHECK(c, "fmi3SetBinary");
    return (fmi3Status)instance_no_variables(instance, "fmi3SetBinary", vr, nvr, "Binary");
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    CHECK(c, "fmi3GetClock");
    return (fmi3Status)instance_no_variables(instance, "fmi3GetClock", vr, nvr, "Clock");
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    CHECK(c, "fmi3SetClock");
    return (fmi3Status)instance_no_variables(instance, "fmi3SetClock", vr, nvr, "Clock");
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    CHECK(c, "fmi3GetFMUState");
    return (fmi3Status)instance_get_state(instance, "fmi3GetFMUState", FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState)
{
    CHECK(c, "fmi3SetFMUState");
    return (fmi3Status)instance_set_state(instance, "fmi3SetFMUState", FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    CHECK(c, "fmi3FreeFMUState");
    return (fmi3Status)instance_free_state(instance, "fmi3FreeFMUState", FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size)
{
    CHECK(c, "fmi3SerializedFMUStateSize");
    if (size == NULL)
        return (fmi3Status)instance_log(instance, STATUS_ERROR, "fmi3SerializedFMUStateSize",
                                        "NULL size pointer");
    *size = instance_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    CHECK(c, "fmi3SerializeFMUState");
    return (fmi3Status)instance_serialize_state(instance, "fmi3SerializeFMUState", FMUState,
                                                serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    CHECK(c, "fmi3DeserializeFMUState");
    return (fmi3Status)instance_deserialize_state(instance, "fmi3DeserializeFMUState",
                                                  serializedState, size, FMUState);
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Status status;
    CHECK(c, "fmi3DoStep");
    status = instance_do_step(instance, "fmi3DoStep", currentCommunicationPoint,
                              communicationStepSize);
    if (eventHandlingNeeded != NULL)
        *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != NULL)
        *terminateSimulation = fmi3False;
    if (earlyReturn != NULL)
        *earlyReturn = fmi3False;
    if (lastSuccessfulTime != NULL)
        *lastSuccessfulTime = instance->time;
    return (fmi3Status)status;
}

UNSUPPORTED0(fmi3EnterEventMode)
UNSUPPORTED0(fmi3EnterStepMode)
UNSUPPORTED0(fmi3EnterConfigurationMode)
UNSUPPORTED0(fmi3ExitConfigurationMode)
UNSUPPORTED0(fmi3EvaluateDiscreteStates)
UNSUPPORTED0(fmi3EnterContinuousTimeMode)
UNSUPPORTED(fmi3GetNumberOfVariableDependencies, fmi3ValueReference valueReference,
            size_t *nDependencies)
UNSUPPORTED(fmi3GetVariableDependencies, fmi3ValueReference dependent,
            size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
            size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
            size_t nDependencies)
UNSUPPORTED(fmi3GetDirectionalDerivative, const fmi3ValueReference unknowns[],
            size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
            const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
            size_t nSensitivity)
UNSUPPORTED(fmi3GetAdjointDerivative, const fmi3ValueReference unknowns[], size_t nUnknowns,
            const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
            size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
UNSUPPORTED(fmi3GetIntervalDecimal, const fmi3ValueReference valueReferences[],
            size_t nValueReferences, fmi3Float64 intervals[],
            fmi3IntervalQualifier qualifiers[])
UNSUPPORTED(fmi3GetIntervalFraction, const fmi3ValueReference valueReferences[],
            size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
            fmi3IntervalQualifier qualifiers[])
UNSUPPORTED(fmi3GetShiftDecimal, const fmi3ValueReference valueReferences[],
            size_t nValueReferences, fmi3Float64 shifts[])
UNSUPPORTED(fmi3GetShiftFraction, const fmi3ValueReference valueReferences[],
            size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
UNSUPPORTED(fmi3SetIntervalDecimal, const fmi3ValueReference valueReferences[],
            size_t nValueReferences, const fmi3Float64 intervals[])
UNSUPPORTED(fmi3SetIntervalFraction, const fmi3ValueReference valueReferences[],
            size_t nValueReferences, const fmi3UInt64 counters[],
            const fmi3UInt64 resolutions[])
UNSUPPORTED(fmi3SetShiftDecimal, const fmi3ValueReference valueReferences[],
            size_t nValueReferences, const fmi3Float64 shifts[])
UNSUPPORTED(fmi3SetShiftFraction, const fmi3ValueReference valueReferences[],
            size_t nValueReferences, const fmi3UInt64 counters[],
            const fmi3UInt64 resolutions[])
UNSUPPORTED(fmi3UpdateDiscreteStates, fmi3Boolean *discreteStatesNeedUpdate,
            fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
            fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
            fmi3Float64 *nextEventTime)
UNSUPPORTED(fmi3CompletedIntegratorStep, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
            fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
UNSUPPORTED(fmi3SetTime, fmi3Float64 time)
UNSUPPORTED(fmi3SetContinuousStates, const fmi3Float64 continuousStates[],
            size_t nContinuousStates)
UNSUPPORTED(fmi3GetContinuousStateDerivatives, fmi3Float64 derivatives[],
            size_t nContinuousStates)
UNSUPPORTED(fmi3GetEventIndicators, fmi3Float64 eventIndicators[], size_t nEventIndicators)
UNSUPPORTED(fmi3GetContinuousStates, fmi3Float64 continuousStates[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetNominalsOfContinuousStates, fmi3Float64 nominals[],
            size_t nContinuousStates)
UNSUPPORTED(fmi3GetNumberOfEventIndicators, size_t *nEventIndicators)
UNSUPPORTED(fmi3GetNumberOfContinuousStates, size_t *nContinuousStates)
UNSUPPORTED(fmi3GetOutputDerivatives, const fmi3ValueReference valueReferences[],
            size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
            size_t nValues)
UNSUPPORTED(fmi3ActivateModelPartition, fmi3ValueReference clockReference,
            fmi3Float64 activationTime)
