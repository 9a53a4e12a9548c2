/* A PTO damping controller as an FMI 2.0 Co-Simulation FMU, written by hand (not by floatsys's
 * exporter): force = -gain * velocity, a direct feed-through with no state. It closes the loop
 * around a floatsys FMU: velocity <- pto.relative_velocity, force -> pto.force_input.
 *
 * Variables (value references): 0 velocity (input, m/s), 1 force (output, N),
 * 2 gain (parameter, N s/m). Build: cc -O2 -shared -fPIC -fvisibility=hidden -I<FMI headers>. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef CONTROLLER_GUID
#error "define CONTROLLER_GUID (the guid of the modelDescription)"
#endif
#ifndef GAIN_START
#define GAIN_START 0.0
#endif

enum { VR_VELOCITY = 0, VR_FORCE = 1, VR_GAIN = 2 };
enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED };

typedef struct {
    double velocity, gain, time;
    int mode;
    fmi2CallbackFunctions cb;
    char name[128];
} Controller;

static fmi2Status fail(Controller *c, const char *message) {
    if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError", message);
    return fmi2Error;
}

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                          fmi2String resources, const fmi2CallbackFunctions *cb,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)resources; (void)visible; (void)loggingOn;
    if (cb == NULL || name == NULL || type != fmi2CoSimulation || guid == NULL ||
        strcmp(guid, CONTROLLER_GUID) != 0)
        return NULL;
    Controller *c = calloc(1, sizeof *c);
    if (c == NULL) return NULL;
    c->cb = *cb;
    strncpy(c->name, name, sizeof c->name - 1);
    c->gain = GAIN_START;
    c->mode = INSTANTIATED;
    return c;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c) { free(c); }

FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                           const fmi2String cats[]) {
    (void)c; (void)on; (void)n; (void)cats;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol,
                                           fmi2Real start, fmi2Boolean sd, fmi2Real stop) {
    (void)td; (void)tol; (void)sd; (void)stop;
    ((Controller *)c)->time = start;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ((Controller *)c)->mode = INITIALIZATION;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ((Controller *)c)->mode = STEP;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2Terminate(fmi2Component c) {
    ((Controller *)c)->mode = TERMINATED;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c) {
    Controller *k = c;
    k->velocity = 0.0;
    k->gain = GAIN_START;
    k->time = 0.0;
    k->mode = INSTANTIATED;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   fmi2Real value[]) {
    Controller *k = c;
    for (size_t i = 0; i < n; ++i) {
        switch (vr[i]) {
        case VR_VELOCITY: value[i] = k->velocity; break;
        case VR_FORCE: value[i] = -k->gain * k->velocity; break;
        case VR_GAIN: value[i] = k->gain; break;
        default: return fail(k, "getReal: unknown value reference");
        }
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   const fmi2Real value[]) {
    Controller *k = c;
    for (size_t i = 0; i < n; ++i) {
        if (!isfinite(value[i])) return fail(k, "setReal: value is not finite");
        if (vr[i] == VR_VELOCITY) {
            k->velocity = value[i];
        } else if (vr[i] == VR_GAIN) {
            if (k->mode == STEP) return fail(k, "gain is a fixed parameter");
            if (value[i] < 0.0) return fail(k, "gain must be >= 0 (a passive damper)");
            k->gain = value[i];
        } else {
            return fail(k, "setReal: not an input or parameter");
        }
    }
    return fmi2OK;
}

#define NO_VARS(NAME, T, CONST)                                                       \
    FMI2_Export fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t n, \
                                CONST T value[]) {                                     \
        (void)vr; (void)value;                                                         \
        return n == 0 ? fmi2OK : fail(c, #NAME ": no such variables");                  \
    }
NO_VARS(fmi2GetInteger, fmi2Integer, )
NO_VARS(fmi2GetBoolean, fmi2Boolean, )
NO_VARS(fmi2GetString, fmi2String, )
NO_VARS(fmi2SetInteger, fmi2Integer, const)
NO_VARS(fmi2SetBoolean, fmi2Boolean, const)
NO_VARS(fmi2SetString, fmi2String, const)

FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return fail(c, "no FMU state"); }
FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return fail(c, "no FMU state"); }
FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return fail(c, "no FMU state"); }
FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { (void)s; (void)n; return fail(c, "no FMU state"); }
FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { (void)s; (void)b; (void)n; return fail(c, "no FMU state"); }
FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { (void)s; (void)b; (void)n; return fail(c, "no FMU state"); }
FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference k[], size_t nk, const fmi2Real dk[], fmi2Real du[]) {
    (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
    return fail(c, "no directional derivatives");
}
FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) {
    (void)vr; (void)o; (void)v;
    return n == 0 ? fmi2OK : fail(c, "no input derivatives");
}
FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) {
    (void)vr; (void)o; (void)v;
    return n == 0 ? fmi2OK : fail(c, "no output derivatives");
}

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    Controller *k = c;
    (void)noSet;
    if (k->mode != STEP) return fail(k, "doStep before initialization");
    if (!(h > 0.0)) return fail(k, "doStep: step size must be positive");
    k->time = t + h;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) { return fail(c, "no asynchronous steps"); }
FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { (void)s; (void)v; return fail(c, "no status"); }
FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fail(c, "no such status");
    *v = ((Controller *)c)->time;
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { (void)s; (void)v; return fail(c, "no status"); }
FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { (void)s; (void)v; return fail(c, "no status"); }
FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { (void)s; (void)v; return fail(c, "no status"); }
