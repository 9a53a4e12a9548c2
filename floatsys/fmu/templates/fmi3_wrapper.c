/* FMI 3.0 Co-Simulation and Model Exchange entry points around the floatsys core. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fsys_core.h"

typedef struct {
    fsys_core core;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log_message;
    char name[256];
} Instance;

static void forward_log(void *env, int status, const char *category, const char *message) {
    Instance *inst = (Instance *)env;
    if (inst->log_message != NULL)
        inst->log_message(inst->env, (fmi3Status)status, category, message);
}

#define CORE(inst) (&((Instance *)(inst))->core)
/* a NULL, freed or foreign instance: an error without a message (there is no logger) */
#define CHECK_NULL(inst) \
    if ((inst) == NULL || !fsys_is_live(CORE(inst))) return fmi3Error
#define FAIL(inst, ...) ((fmi3Status)fsys_fail(CORE(inst), __VA_ARGS__))
#define CHECK_OUT(inst, p, fn) \
    if ((p) == NULL) return FAIL(inst, fn ": NULL argument")

static const char *categories[] = {"logStatusWarning", "logStatusError", "logSolver"};

FMI3_Export const char *fmi3GetVersion(void) { return fmi3Version; }

FMI3_Export fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                                           size_t nCategories, const fmi3String categories_[]) {
    CHECK_NULL(instance);
    if (categories_ == NULL && nCategories > 0)
        return FAIL(instance, "fmi3SetDebugLogging: NULL categories");
    for (size_t i = 0; i < nCategories; ++i) {
        int known = 0;
        for (size_t k = 0; k < sizeof categories / sizeof *categories; ++k)
            if (categories_[i] != NULL && strcmp(categories_[i], categories[k]) == 0) known = 1;
        if (!known)
            return FAIL(instance, "fmi3SetDebugLogging: unknown log category '%s'",
                        categories_[i] ? categories_[i] : "(null)");
    }
    CORE(instance)->debug_logging = loggingOn ? 1 : 0;
    return fmi3OK;
}

static fmi3Instance instantiate(fmi3String name, fmi3String token, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                int is_me) {
    if (name == NULL) return NULL;
    if (token == NULL || strcmp(token, FSYS_GUID) != 0) {
        if (log)
            log(env, fmi3Error, "logStatusError",
                "fmi3Instantiate: instantiationToken does not match this FMU's modelDescription");
        return NULL;
    }
    Instance *inst = calloc(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    inst->env = env;
    inst->log_message = log;
    strncpy(inst->name, name, sizeof inst->name - 1);
    fsys_init(&inst->core, forward_log, inst, is_me);
    inst->core.debug_logging = loggingOn ? 1 : 0;
    fsys_register(&inst->core);
    return inst;
}

FMI3_Export fmi3Instance fmi3InstantiateModelExchange(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage) {
    (void)resourcePath; (void)visible;
    return instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment,
                       logMessage, 1);
}

FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode=false)");
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: intermediate update is not provided");
        return NULL;
    }
    return instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment,
                       logMessage, 0);
}

FMI3_Export fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "Scheduled Execution is not supported by this FMU");
    return NULL;
}

FMI3_Export void fmi3FreeInstance(fmi3Instance instance) {
    /* an instance freed already (or not made by this library) is not on the live list */
    if (instance == NULL || !fsys_unregister(CORE(instance))) return;
    free(instance);
}

FMI3_Export fmi3Status fmi3EnterInitializationMode(fmi3Instance instance,
                                                   fmi3Boolean toleranceDefined,
                                                   fmi3Float64 tolerance, fmi3Float64 startTime,
                                                   fmi3Boolean stopTimeDefined,
                                                   fmi3Float64 stopTime) {
    (void)stopTimeDefined; (void)stopTime;
    CHECK_NULL(instance);
    return (fmi3Status)fsys_enter_initialization(CORE(instance), startTime, toleranceDefined,
                                                 tolerance);
}

FMI3_Export fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK_NULL(instance);
    return (fmi3Status)fsys_exit_initialization(CORE(instance));
}

FMI3_Export fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    CHECK_NULL(instance);
    if (!CORE(instance)->d.is_me) return FAIL(instance, "fmi3EnterEventMode: no event mode in CS");
    if (fsys_require_mode(CORE(instance), "fmi3EnterEventMode",
                          FSYS_MASK(FSYS_STEP) | FSYS_MASK(FSYS_CONTINUOUS)) != FSYS_OK)
        return fmi3Error;
    CORE(instance)->d.mode = FSYS_STEP;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK_NULL(instance);
    return (fmi3Status)fsys_terminate(CORE(instance));
}

FMI3_Export fmi3Status fmi3Reset(fmi3Instance instance) {
    CHECK_NULL(instance);
    return (fmi3Status)fsys_reset(CORE(instance));
}

#define CHECK_ARRAYS(inst, fn)                                                           \
    CHECK_NULL(inst);                                                                    \
    if (nValueReferences > 0 && (valueReferences == NULL || values == NULL))             \
        return FAIL(inst, fn ": NULL array argument");                                   \
    if (nValues != nValueReferences)                                                     \
        return FAIL(inst, fn ": nValues = %zu but %zu value references (all scalars)",    \
                    nValues, nValueReferences)

FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance instance,
                                      const fmi3ValueReference valueReferences[],
                                      size_t nValueReferences, fmi3Float64 values[],
                                      size_t nValues) {
    CHECK_ARRAYS(instance, "fmi3GetFloat64");
    for (size_t i = 0; i < nValueReferences; ++i)
        if (fsys_get_real(CORE(instance), valueReferences[i], &values[i]) != FSYS_OK)
            return fmi3Error;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance instance,
                                      const fmi3ValueReference valueReferences[],
                                      size_t nValueReferences, const fmi3Float64 values[],
                                      size_t nValues) {
    CHECK_ARRAYS(instance, "fmi3SetFloat64");
    for (size_t i = 0; i < nValueReferences; ++i)
        if (fsys_set_real(CORE(instance), valueReferences[i], values[i]) != FSYS_OK)
            return fmi3Error;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetInt32(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    CHECK_ARRAYS(instance, "fmi3GetInt32");
    for (size_t i = 0; i < nValueReferences; ++i) {
        long long v;
        if (fsys_get_int(CORE(instance), valueReferences[i], &v) != FSYS_OK) return fmi3Error;
        values[i] = (fmi3Int32)v;
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetInt32(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 values[],
                                    size_t nValues) {
    CHECK_ARRAYS(instance, "fmi3SetInt32");
    for (size_t i = 0; i < nValueReferences; ++i)
        if (fsys_set_int(CORE(instance), valueReferences[i], values[i]) != FSYS_OK)
            return fmi3Error;
    return fmi3OK;
}

/* types the FMU has no variables of: fine for zero value references, an error otherwise */
#define NO_VARIABLES(NAME, TYPE, CONST)                                                     \
    FMI3_Export fmi3Status NAME(fmi3Instance instance,                                      \
                                const fmi3ValueReference valueReferences[],                 \
                                size_t nValueReferences, CONST TYPE values[],               \
                                size_t nValues) {                                           \
        (void)valueReferences; (void)values; (void)nValues;                                 \
        CHECK_NULL(instance);                                                               \
        if (nValueReferences == 0) return fmi3OK;                                           \
        return FAIL(instance, #NAME ": this FMU has no variables of that type");            \
    }

NO_VARIABLES(fmi3GetFloat32, fmi3Float32, )
NO_VARIABLES(fmi3GetInt8, fmi3Int8, )
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8, )
NO_VARIABLES(fmi3GetInt16, fmi3Int16, )
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16, )
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32, )
NO_VARIABLES(fmi3GetInt64, fmi3Int64, )
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64, )
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean, )
NO_VARIABLES(fmi3GetString, fmi3String, )
NO_VARIABLES(fmi3SetFloat32, fmi3Float32, const)
NO_VARIABLES(fmi3SetInt8, fmi3Int8, const)
NO_VARIABLES(fmi3SetUInt8, fmi3UInt8, const)
NO_VARIABLES(fmi3SetInt16, fmi3Int16, const)
NO_VARIABLES(fmi3SetUInt16, fmi3UInt16, const)
NO_VARIABLES(fmi3SetUInt32, fmi3UInt32, const)
NO_VARIABLES(fmi3SetInt64, fmi3Int64, const)
NO_VARIABLES(fmi3SetUInt64, fmi3UInt64, const)
NO_VARIABLES(fmi3SetBoolean, fmi3Boolean, const)
NO_VARIABLES(fmi3SetString, fmi3String, const)

FMI3_Export fmi3Status fmi3GetBinary(fmi3Instance instance,
                                     const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, size_t valueSizes[],
                                     fmi3Binary values[], size_t nValues) {
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    CHECK_NULL(instance);
    return nValueReferences == 0 ? fmi3OK : FAIL(instance, "fmi3GetBinary: no Binary variables");
}

FMI3_Export fmi3Status fmi3SetBinary(fmi3Instance instance,
                                     const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, const size_t valueSizes[],
                                     const fmi3Binary values[], size_t nValues) {
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    CHECK_NULL(instance);
    return nValueReferences == 0 ? fmi3OK : FAIL(instance, "fmi3SetBinary: no Binary variables");
}

FMI3_Export fmi3Status fmi3GetClock(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, fmi3Clock values[]) {
    (void)valueReferences; (void)values;
    CHECK_NULL(instance);
    return nValueReferences == 0 ? fmi3OK : FAIL(instance, "fmi3GetClock: no clocks");
}

FMI3_Export fmi3Status fmi3SetClock(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Clock values[]) {
    (void)valueReferences; (void)values;
    CHECK_NULL(instance);
    return nValueReferences == 0 ? fmi3OK : FAIL(instance, "fmi3SetClock: no clocks");
}

FMI3_Export fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                                           fmi3ValueReference valueReference,
                                                           size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3GetNumberOfVariableDependencies: dependencies are not provided");
}

FMI3_Export fmi3Status fmi3GetVariableDependencies(fmi3Instance instance,
                                                   fmi3ValueReference dependent,
                                                   size_t elementIndicesOfDependent[],
                                                   fmi3ValueReference independents[],
                                                   size_t elementIndicesOfIndependents[],
                                                   fmi3DependencyKind dependencyKinds[],
                                                   size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3GetVariableDependencies: dependencies are not provided");
}

/* ---------------------------------------------------------------- FMU state */

FMI3_Export fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK_NULL(instance);
    if (FMUState == NULL) return FAIL(instance, "fmi3GetFMUState: NULL argument");
    fsys_data *s = (fsys_data *)*FMUState;
    if (s == NULL && (s = malloc(sizeof *s)) == NULL)
        return FAIL(instance, "fmi3GetFMUState: out of memory");
    *s = CORE(instance)->d;
    *FMUState = s;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK_NULL(instance);
    if (FMUState == NULL) return FAIL(instance, "fmi3SetFMUState: NULL state");
    if (fsys_state_check(CORE(instance), (const fsys_data *)FMUState, "fmi3SetFMUState") != FSYS_OK)
        return fmi3Error;
    CORE(instance)->d = *(const fsys_data *)FMUState;
    CORE(instance)->y_valid = 0;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK_NULL(instance);
    if (FMUState == NULL || *FMUState == NULL) return fmi3OK;
    /* the magic is cleared on free, so a copy of a freed state's pointer is caught */
    fsys_data *s = (fsys_data *)*FMUState;
    if (s->magic != FSYS_STATE_MAGIC)
        return FAIL(instance, "fmi3FreeFMUState: not an FMU state of this FMU (freed already?)");
    s->magic = 0;
    free(s);
    *FMUState = NULL;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                                  size_t *size) {
    (void)FMUState;
    CHECK_NULL(instance);
    CHECK_OUT(instance, size, "fmi3SerializedFMUStateSize");
    *size = sizeof(fsys_data);
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                             fmi3Byte serializedState[], size_t size) {
    CHECK_NULL(instance);
    if (FMUState == NULL || serializedState == NULL || size < sizeof(fsys_data))
        return FAIL(instance, "fmi3SerializeFMUState: buffer too small or no state");
    if (fsys_state_check(CORE(instance), (const fsys_data *)FMUState, "fmi3SerializeFMUState") !=
        FSYS_OK)
        return fmi3Error;
    memcpy(serializedState, FMUState, sizeof(fsys_data));
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3DeserializeFMUState(fmi3Instance instance,
                                               const fmi3Byte serializedState[], size_t size,
                                               fmi3FMUState *FMUState) {
    CHECK_NULL(instance);
    fsys_data tmp;
    CHECK_OUT(instance, serializedState, "fmi3DeserializeFMUState");
    CHECK_OUT(instance, FMUState, "fmi3DeserializeFMUState");
    if (size != sizeof(fsys_data))
        return FAIL(instance, "fmi3DeserializeFMUState: %zu bytes, expected %zu", size,
                    sizeof(fsys_data));
    memcpy(&tmp, serializedState, sizeof tmp);
    if (fsys_state_check(CORE(instance), &tmp, "fmi3DeserializeFMUState") != FSYS_OK)
        return fmi3Error;
    fsys_data *s = (fsys_data *)*FMUState;
    if (s == NULL && (s = malloc(sizeof *s)) == NULL)
        return FAIL(instance, "fmi3DeserializeFMUState: out of memory");
    *s = tmp;
    *FMUState = s;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                                    const fmi3ValueReference unknowns[],
                                                    size_t nUnknowns,
                                                    const fmi3ValueReference knowns[],
                                                    size_t nKnowns, const fmi3Float64 seed[],
                                                    size_t nSeed, fmi3Float64 sensitivity[],
                                                    size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3GetDirectionalDerivative is not provided");
}

FMI3_Export fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance,
                                                const fmi3ValueReference unknowns[],
                                                size_t nUnknowns,
                                                const fmi3ValueReference knowns[], size_t nKnowns,
                                                const fmi3Float64 seed[], size_t nSeed,
                                                fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3GetAdjointDerivative is not provided");
}

/* ---------------------------------------------------------------- clocks (none) */

FMI3_Export fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3EnterConfigurationMode: the FMU has no structural parameters");
}
FMI3_Export fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3ExitConfigurationMode: the FMU has no structural parameters");
}
FMI3_Export fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance,
                                              const fmi3ValueReference valueReferences[],
                                              size_t nValueReferences, fmi3Float64 intervals[],
                                              fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3GetIntervalDecimal: no clocks");
}
FMI3_Export fmi3Status fmi3GetIntervalFraction(fmi3Instance instance,
                                               const fmi3ValueReference valueReferences[],
                                               size_t nValueReferences, fmi3UInt64 counters[],
                                               fmi3UInt64 resolutions[],
                                               fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    (void)qualifiers;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3GetIntervalFraction: no clocks");
}
FMI3_Export fmi3Status fmi3GetShiftDecimal(fmi3Instance instance,
                                           const fmi3ValueReference valueReferences[],
                                           size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3GetShiftDecimal: no clocks");
}
FMI3_Export fmi3Status fmi3GetShiftFraction(fmi3Instance instance,
                                            const fmi3ValueReference valueReferences[],
                                            size_t nValueReferences, fmi3UInt64 counters[],
                                            fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3GetShiftFraction: no clocks");
}
FMI3_Export fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance,
                                              const fmi3ValueReference valueReferences[],
                                              size_t nValueReferences,
                                              const fmi3Float64 intervals[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3SetIntervalDecimal: no clocks");
}
FMI3_Export fmi3Status fmi3SetIntervalFraction(fmi3Instance instance,
                                               const fmi3ValueReference valueReferences[],
                                               size_t nValueReferences,
                                               const fmi3UInt64 counters[],
                                               const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3SetIntervalFraction: no clocks");
}
FMI3_Export fmi3Status fmi3SetShiftDecimal(fmi3Instance instance,
                                           const fmi3ValueReference valueReferences[],
                                           size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3SetShiftDecimal: no clocks");
}
FMI3_Export fmi3Status fmi3SetShiftFraction(fmi3Instance instance,
                                            const fmi3ValueReference valueReferences[],
                                            size_t nValueReferences,
                                            const fmi3UInt64 counters[],
                                            const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3SetShiftFraction: no clocks");
}
FMI3_Export fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    CHECK_NULL(instance);
    return fmi3OK; /* no discrete states */
}

FMI3_Export fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance,
                                                fmi3Boolean *discreteStatesNeedUpdate,
                                                fmi3Boolean *terminateSimulation,
                                                fmi3Boolean *nominalsOfContinuousStatesChanged,
                                                fmi3Boolean *valuesOfContinuousStatesChanged,
                                                fmi3Boolean *nextEventTimeDefined,
                                                fmi3Float64 *nextEventTime) {
    CHECK_NULL(instance);
    if (fsys_require_mode(CORE(instance), "fmi3UpdateDiscreteStates", FSYS_MASK(FSYS_STEP)) != FSYS_OK)
        return fmi3Error;
    if (discreteStatesNeedUpdate == NULL || terminateSimulation == NULL ||
        nominalsOfContinuousStatesChanged == NULL || valuesOfContinuousStatesChanged == NULL ||
        nextEventTimeDefined == NULL || nextEventTime == NULL)
        return FAIL(instance, "fmi3UpdateDiscreteStates: NULL argument");
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Model Exchange */

#define REQUIRE_ME(inst, fn) \
    if (!CORE(inst)->d.is_me) return FAIL(inst, fn ": instance is not Model Exchange")

FMI3_Export fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    CHECK_NULL(instance);
    REQUIRE_ME(instance, "fmi3EnterContinuousTimeMode");
    if (fsys_require_mode(CORE(instance), "fmi3EnterContinuousTimeMode", FSYS_MASK(FSYS_STEP)) != FSYS_OK)
        return fmi3Error;
    CORE(instance)->d.mode = FSYS_CONTINUOUS;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                                   fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi3Boolean *enterEventMode,
                                                   fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_NULL(instance);
    REQUIRE_ME(instance, "fmi3CompletedIntegratorStep");
    CHECK_OUT(instance, enterEventMode, "fmi3CompletedIntegratorStep");
    CHECK_OUT(instance, terminateSimulation, "fmi3CompletedIntegratorStep");
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    CHECK_NULL(instance);
    REQUIRE_ME(instance, "fmi3SetTime");
    return (fmi3Status)fsys_set_time(CORE(instance), time);
}

FMI3_Export fmi3Status fmi3SetContinuousStates(fmi3Instance instance,
                                               const fmi3Float64 continuousStates[],
                                               size_t nContinuousStates) {
    CHECK_NULL(instance);
    REQUIRE_ME(instance, "fmi3SetContinuousStates");
    return (fmi3Status)fsys_set_states(CORE(instance), continuousStates, nContinuousStates);
}

FMI3_Export fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance,
                                                         fmi3Float64 derivatives[],
                                                         size_t nContinuousStates) {
    CHECK_NULL(instance);
    REQUIRE_ME(instance, "fmi3GetContinuousStateDerivatives");
    return (fmi3Status)fsys_get_derivatives(CORE(instance), derivatives, nContinuousStates);
}

FMI3_Export fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                              size_t nEventIndicators) {
    (void)eventIndicators;
    CHECK_NULL(instance);
    return nEventIndicators == 0 ? fmi3OK
                                 : FAIL(instance, "fmi3GetEventIndicators: no event indicators");
}

FMI3_Export fmi3Status fmi3GetContinuousStates(fmi3Instance instance,
                                               fmi3Float64 continuousStates[],
                                               size_t nContinuousStates) {
    CHECK_NULL(instance);
    REQUIRE_ME(instance, "fmi3GetContinuousStates");
    return (fmi3Status)fsys_get_states(CORE(instance), continuousStates, nContinuousStates);
}

FMI3_Export fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance,
                                                         fmi3Float64 nominals[],
                                                         size_t nContinuousStates) {
    CHECK_NULL(instance);
    return (fmi3Status)fsys_get_nominals(CORE(instance), nominals, nContinuousStates);
}

FMI3_Export fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance,
                                                      size_t *nEventIndicators) {
    CHECK_NULL(instance);
    CHECK_OUT(instance, nEventIndicators, "fmi3GetNumberOfEventIndicators");
    *nEventIndicators = 0;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance,
                                                       size_t *nContinuousStates) {
    CHECK_NULL(instance);
    CHECK_OUT(instance, nContinuousStates, "fmi3GetNumberOfContinuousStates");
    *nContinuousStates = FSYS_NX;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Co-Simulation */

FMI3_Export fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3EnterStepMode: the FMU has no event mode (hasEventMode=false)");
}

FMI3_Export fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                                const fmi3ValueReference valueReferences[],
                                                size_t nValueReferences, const fmi3Int32 orders[],
                                                fmi3Float64 values[], size_t nValues) {
    (void)valueReferences; (void)orders; (void)values; (void)nValues;
    CHECK_NULL(instance);
    return nValueReferences == 0 ? fmi3OK
                                 : FAIL(instance, "fmi3GetOutputDerivatives is not provided");
}

FMI3_Export fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                                  fmi3Float64 communicationStepSize,
                                  fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                  fmi3Boolean *eventHandlingNeeded,
                                  fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                                  fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_NULL(instance);
    int status = fsys_do_step(CORE(instance), currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = CORE(instance)->d.t;
    return (fmi3Status)status;
}

FMI3_Export fmi3Status fmi3ActivateModelPartition(fmi3Instance instance,
                                                  fmi3ValueReference clockReference,
                                                  fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    CHECK_NULL(instance);
    return FAIL(instance, "fmi3ActivateModelPartition: Scheduled Execution is not supported");
}
