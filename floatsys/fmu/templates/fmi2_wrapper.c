/* FMI 2.0 Co-Simulation and Model Exchange entry points around the floatsys core. */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fsys_core.h"

typedef struct {
    fsys_core core;
    fmi2CallbackFunctions cb;
    char name[256];
    fmi2Boolean tolerance_defined;
    fmi2Real tolerance;
    fmi2Real start_time;
} Instance;

static void forward_log(void *env, int status, const char *category, const char *message) {
    Instance *inst = (Instance *)env;
    if (inst->cb.logger != NULL)
        inst->cb.logger(inst->cb.componentEnvironment, inst->name, (fmi2Status)status, category,
                        message);
}

#define INST(comp) ((Instance *)(comp))
#define CORE(comp) (&((Instance *)(comp))->core)
/* a NULL, freed or foreign component: an error without a message (there is no logger) */
#define CHECK_NULL(comp) \
    if ((comp) == NULL || !fsys_is_live(CORE(comp))) return fmi2Error
#define CHECK_OUT(comp, p, fn) \
    if ((p) == NULL) return (fmi2Status)fsys_fail(CORE(comp), fn ": NULL argument")
#define CHECK_PTR(comp, p, fn)                                                  \
    if ((p) == NULL && nvr > 0)                                                 \
        return (fmi2Status)fsys_fail(CORE(comp), fn ": NULL array argument")

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

static const char *categories[] = {"logStatusWarning", "logStatusError", "logSolver"};

FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                           size_t nCategories, const fmi2String categories_[]) {
    CHECK_NULL(c);
    if (categories_ == NULL && nCategories > 0)
        return (fmi2Status)fsys_fail(CORE(c), "fmi2SetDebugLogging: NULL categories");
    for (size_t i = 0; i < nCategories; ++i) {
        int known = 0;
        for (size_t k = 0; k < sizeof categories / sizeof *categories; ++k)
            if (categories_[i] != NULL && strcmp(categories_[i], categories[k]) == 0) known = 1;
        if (!known)
            return (fmi2Status)fsys_fail(CORE(c), "fmi2SetDebugLogging: unknown log category '%s'",
                                         categories_[i] ? categories_[i] : "(null)");
    }
    CORE(c)->debug_logging = loggingOn ? 1 : 0;
    return fmi2OK;
}

FMI2_Export fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                          fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || instanceName == NULL) return NULL;
    if (fmuGUID == NULL || strcmp(fmuGUID, FSYS_GUID) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError",
                              "fmi2Instantiate: GUID does not match this FMU's modelDescription");
        return NULL;
    }
    Instance *inst = functions->allocateMemory ? functions->allocateMemory(1, sizeof(Instance))
                                               : calloc(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    inst->cb = *functions;
    strncpy(inst->name, instanceName, sizeof inst->name - 1);
    fsys_init(&inst->core, forward_log, inst, fmuType == fmi2ModelExchange);
    inst->core.debug_logging = loggingOn ? 1 : 0;
    fsys_register(&inst->core);
    return inst;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c) {
    /* undefined by the standard, but cheap to catch: an instance freed already (or never made
     * by this library) is not on the live list, and is left alone */
    if (c == NULL || !fsys_unregister(CORE(c))) return;
    Instance *inst = INST(c);
    if (inst->cb.freeMemory) inst->cb.freeMemory(inst); else free(inst);
}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                           fmi2Real tolerance, fmi2Real startTime,
                                           fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK_NULL(c);
    if (fsys_require_mode(CORE(c), "fmi2SetupExperiment", FSYS_MASK(FSYS_INSTANTIATED)) != FSYS_OK)
        return fmi2Error;
    INST(c)->tolerance_defined = toleranceDefined;
    INST(c)->tolerance = tolerance;
    INST(c)->start_time = startTime;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK_NULL(c);
    return (fmi2Status)fsys_enter_initialization(CORE(c), INST(c)->start_time,
                                                 INST(c)->tolerance_defined, INST(c)->tolerance);
}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK_NULL(c);
    return (fmi2Status)fsys_exit_initialization(CORE(c));
}

FMI2_Export fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK_NULL(c);
    return (fmi2Status)fsys_terminate(CORE(c));
}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c) {
    CHECK_NULL(c);
    INST(c)->tolerance_defined = fmi2False;
    INST(c)->start_time = 0.0;
    return (fmi2Status)fsys_reset(CORE(c));
}

FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   fmi2Real value[]) {
    CHECK_NULL(c);
    CHECK_PTR(c, vr, "fmi2GetReal");
    CHECK_PTR(c, value, "fmi2GetReal");
    for (size_t i = 0; i < nvr; ++i)
        if (fsys_get_real(CORE(c), vr[i], &value[i]) != FSYS_OK) return fmi2Error;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[]) {
    CHECK_NULL(c);
    CHECK_PTR(c, vr, "fmi2SetReal");
    CHECK_PTR(c, value, "fmi2SetReal");
    for (size_t i = 0; i < nvr; ++i)
        if (fsys_set_real(CORE(c), vr[i], value[i]) != FSYS_OK) return fmi2Error;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Integer value[]) {
    CHECK_NULL(c);
    CHECK_PTR(c, vr, "fmi2GetInteger");
    CHECK_PTR(c, value, "fmi2GetInteger");
    for (size_t i = 0; i < nvr; ++i) {
        long long v;
        if (fsys_get_int(CORE(c), vr[i], &v) != FSYS_OK) return fmi2Error;
        value[i] = (fmi2Integer)v;
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Integer value[]) {
    CHECK_NULL(c);
    CHECK_PTR(c, vr, "fmi2SetInteger");
    CHECK_PTR(c, value, "fmi2SetInteger");
    for (size_t i = 0; i < nvr; ++i)
        if (fsys_set_int(CORE(c), vr[i], value[i]) != FSYS_OK) return fmi2Error;
    return fmi2OK;
}

static fmi2Status no_such_variables(fmi2Component c, size_t nvr, const char *fn) {
    CHECK_NULL(c);
    if (nvr == 0) return fmi2OK;
    return (fmi2Status)fsys_fail(CORE(c), "%s: this FMU has no variables of that type", fn);
}

FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Boolean value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2GetBoolean");
}
FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Boolean value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2SetBoolean");
}
FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     fmi2String value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2GetString");
}
FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2String value[]) {
    (void)vr; (void)value;
    return no_such_variables(c, nvr, "fmi2SetString");
}

/* ---------------------------------------------------------------- FMU state */

FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_NULL(c);
    if (state == NULL) return (fmi2Status)fsys_fail(CORE(c), "fmi2GetFMUstate: NULL argument");
    fsys_data *s = (fsys_data *)*state;
    if (s == NULL) {
        s = INST(c)->cb.allocateMemory ? INST(c)->cb.allocateMemory(1, sizeof(fsys_data))
                                       : calloc(1, sizeof(fsys_data));
        if (s == NULL) return (fmi2Status)fsys_fail(CORE(c), "fmi2GetFMUstate: out of memory");
    }
    *s = CORE(c)->d;
    *state = s;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK_NULL(c);
    if (state == NULL) return (fmi2Status)fsys_fail(CORE(c), "fmi2SetFMUstate: NULL state");
    if (fsys_state_check(CORE(c), (const fsys_data *)state, "fmi2SetFMUstate") != FSYS_OK)
        return fmi2Error;
    CORE(c)->d = *(const fsys_data *)state;
    CORE(c)->y_valid = 0;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_NULL(c);
    if (state == NULL || *state == NULL) return fmi2OK;
    /* the magic is cleared on free, so a copy of a freed state's pointer is caught */
    fsys_data *s = (fsys_data *)*state;
    if (s->magic != FSYS_STATE_MAGIC)
        return (fmi2Status)fsys_fail(CORE(c), "fmi2FreeFMUstate: not an FMU state of this FMU "
                                              "(freed already?)");
    s->magic = 0;
    if (INST(c)->cb.freeMemory) INST(c)->cb.freeMemory(*state); else free(*state);
    *state = NULL;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state,
                                                  size_t *size) {
    (void)state;
    CHECK_NULL(c);
    CHECK_OUT(c, size, "fmi2SerializedFMUstateSize");
    *size = sizeof(fsys_data);
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state,
                                             fmi2Byte serializedState[], size_t size) {
    CHECK_NULL(c);
    if (state == NULL || serializedState == NULL || size < sizeof(fsys_data))
        return (fmi2Status)fsys_fail(CORE(c), "fmi2SerializeFMUstate: buffer too small or no state");
    if (fsys_state_check(CORE(c), (const fsys_data *)state, "fmi2SerializeFMUstate") != FSYS_OK)
        return fmi2Error;
    memcpy(serializedState, state, sizeof(fsys_data));
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                               size_t size, fmi2FMUstate *state) {
    CHECK_NULL(c);
    fsys_data tmp;
    CHECK_OUT(c, serializedState, "fmi2DeSerializeFMUstate");
    CHECK_OUT(c, state, "fmi2DeSerializeFMUstate");
    if (size != sizeof(fsys_data))
        return (fmi2Status)fsys_fail(CORE(c), "fmi2DeSerializeFMUstate: %zu bytes, expected %zu",
                                     size, sizeof(fsys_data));
    memcpy(&tmp, serializedState, sizeof tmp);
    if (fsys_state_check(CORE(c), &tmp, "fmi2DeSerializeFMUstate") != FSYS_OK) return fmi2Error;
    fsys_data *s = (fsys_data *)*state;
    if (s == NULL) {
        s = INST(c)->cb.allocateMemory ? INST(c)->cb.allocateMemory(1, sizeof(fsys_data))
                                       : calloc(1, sizeof(fsys_data));
        if (s == NULL) return (fmi2Status)fsys_fail(CORE(c), "fmi2DeSerializeFMUstate: out of memory");
    }
    *s = tmp;
    *state = s;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                    const fmi2ValueReference vUnknown_ref[],
                                                    size_t nUnknown,
                                                    const fmi2ValueReference vKnown_ref[],
                                                    size_t nKnown, const fmi2Real dvKnown[],
                                                    fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    CHECK_NULL(c);
    return (fmi2Status)fsys_fail(CORE(c), "fmi2GetDirectionalDerivative is not provided");
}

/* ---------------------------------------------------------------- Model Exchange */

#define REQUIRE_ME(c, fn) \
    if (!CORE(c)->d.is_me) return (fmi2Status)fsys_fail(CORE(c), fn ": instance is not Model Exchange")

FMI2_Export fmi2Status fmi2EnterEventMode(fmi2Component c) {
    CHECK_NULL(c);
    REQUIRE_ME(c, "fmi2EnterEventMode");
    if (fsys_require_mode(CORE(c), "fmi2EnterEventMode",
                          FSYS_MASK(FSYS_STEP) | FSYS_MASK(FSYS_CONTINUOUS)) != FSYS_OK)
        return fmi2Error;
    CORE(c)->d.mode = FSYS_STEP;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    CHECK_NULL(c);
    REQUIRE_ME(c, "fmi2NewDiscreteStates");
    if (fsys_require_mode(CORE(c), "fmi2NewDiscreteStates", FSYS_MASK(FSYS_STEP)) != FSYS_OK)
        return fmi2Error;
    CHECK_OUT(c, info, "fmi2NewDiscreteStates");
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK_NULL(c);
    REQUIRE_ME(c, "fmi2EnterContinuousTimeMode");
    if (fsys_require_mode(CORE(c), "fmi2EnterContinuousTimeMode", FSYS_MASK(FSYS_STEP)) != FSYS_OK)
        return fmi2Error;
    CORE(c)->d.mode = FSYS_CONTINUOUS;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                                   fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi2Boolean *enterEventMode,
                                                   fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_NULL(c);
    REQUIRE_ME(c, "fmi2CompletedIntegratorStep");
    if (fsys_require_mode(CORE(c), "fmi2CompletedIntegratorStep", FSYS_MASK(FSYS_CONTINUOUS)) != FSYS_OK)
        return fmi2Error;
    CHECK_OUT(c, enterEventMode, "fmi2CompletedIntegratorStep");
    CHECK_OUT(c, terminateSimulation, "fmi2CompletedIntegratorStep");
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK_NULL(c);
    REQUIRE_ME(c, "fmi2SetTime");
    return (fmi2Status)fsys_set_time(CORE(c), time);
}

FMI2_Export fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    CHECK_NULL(c);
    REQUIRE_ME(c, "fmi2SetContinuousStates");
    return (fmi2Status)fsys_set_states(CORE(c), x, nx);
}

FMI2_Export fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    CHECK_NULL(c);
    REQUIRE_ME(c, "fmi2GetDerivatives");
    return (fmi2Status)fsys_get_derivatives(CORE(c), derivatives, nx);
}

FMI2_Export fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[],
                                              size_t ni) {
    (void)eventIndicators;
    CHECK_NULL(c);
    if (ni != 0)
        return (fmi2Status)fsys_fail(CORE(c), "fmi2GetEventIndicators: the FMU has no event indicators");
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    CHECK_NULL(c);
    REQUIRE_ME(c, "fmi2GetContinuousStates");
    return (fmi2Status)fsys_get_states(CORE(c), x, nx);
}

FMI2_Export fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[],
                                                         size_t nx) {
    CHECK_NULL(c);
    return (fmi2Status)fsys_get_nominals(CORE(c), x_nominal, nx);
}

/* ---------------------------------------------------------------- Co-Simulation */

FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                   size_t nvr, const fmi2Integer order[],
                                                   const fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    CHECK_NULL(c);
    if (nvr == 0) return fmi2OK;
    return (fmi2Status)fsys_fail(CORE(c), "fmi2SetRealInputDerivatives: inputs are held constant "
                                          "over a step (canInterpolateInputs=false)");
}

FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                    size_t nvr, const fmi2Integer order[],
                                                    fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    CHECK_NULL(c);
    if (nvr == 0) return fmi2OK;
    return (fmi2Status)fsys_fail(CORE(c), "fmi2GetRealOutputDerivatives is not provided "
                                          "(maxOutputDerivativeOrder=0)");
}

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_NULL(c);
    return (fmi2Status)fsys_do_step(CORE(c), currentCommunicationPoint, communicationStepSize);
}

FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK_NULL(c);
    return (fmi2Status)fsys_fail(CORE(c), "fmi2CancelStep: doStep never runs asynchronously");
}

FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    CHECK_NULL(c);
    return (fmi2Status)fsys_fail(CORE(c), "fmi2GetStatus: doStep never returns fmi2Pending");
}

FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK_NULL(c);
    CHECK_OUT(c, value, "fmi2GetRealStatus");
    if (s == fmi2LastSuccessfulTime) { *value = CORE(c)->d.t; return fmi2OK; }
    return (fmi2Status)fsys_fail(CORE(c), "fmi2GetRealStatus: only fmi2LastSuccessfulTime is known");
}

FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Integer *value) {
    (void)s; (void)value;
    CHECK_NULL(c);
    return (fmi2Status)fsys_fail(CORE(c), "fmi2GetIntegerStatus: no integer status");
}

FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Boolean *value) {
    CHECK_NULL(c);
    CHECK_OUT(c, value, "fmi2GetBooleanStatus");
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return (fmi2Status)fsys_fail(CORE(c), "fmi2GetBooleanStatus: only fmi2Terminated is known");
}

FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                           fmi2String *value) {
    (void)s; (void)value;
    CHECK_NULL(c);
    return (fmi2Status)fsys_fail(CORE(c), "fmi2GetStringStatus: no string status");
}
