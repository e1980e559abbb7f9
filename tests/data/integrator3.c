/* Integrator3: a tiny FMI 3.0 co-simulation FMU for the master's tests (tests/fmi3_fmus.py).

   Structural parameter n (UInt64, 1..64) sizes the Float64 arrays x_0 (parameter), u (input)
   and x (output, the state): over each communication step [t, t + h] the FMU integrates
   x' = k u exactly for the held input, x <- x + h k u (elementwise), and outputs sum = the sum
   of x.  From t >= fail_at fmi3DoStep logs an error and returns fail_status (3: fmi3Error,
   4: fmi3Fatal), or, for the isolation tests, crashes its process (fail_status 6: abort()) or
   hangs in it (9: pause() until a signal ends it); from t >= stop_at it sets
   terminateSimulation.  With the environment variable
   INTEGRATOR3_TRACE set, every FMI call appends its name and the instance name to that file,
   so a test sees which calls the master made. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi3Functions.h"

#define MAX_N 64
#define TOKEN "{5f0c7b3e-1a2b-4c3d-9e8f-integrator3}"

enum { VR_TIME, VR_N, VR_K, VR_X0, VR_U, VR_X, VR_SUM, VR_FAIL_AT, VR_FAIL_STATUS, VR_STOP_AT,
       VR_DELAY };
typedef enum { INSTANTIATED, CONFIGURATION, INITIALIZATION, STEPPING, TERMINATED } Mode;

typedef struct {
    char name[128];
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
    Mode mode;
    fmi3UInt64 n;
    fmi3Float64 time, k, fail_at, stop_at;
    fmi3Int32 fail_status, delay;
    fmi3Float64 x0[MAX_N], u[MAX_N], x[MAX_N];
} Instance;

static void trace(const Instance *c, const char *function) {
    const char *path = getenv("INTEGRATOR3_TRACE");
    if (path && *path) {
        FILE *f = fopen(path, "a");
        if (f) { fprintf(f, "%s %s\n", c ? c->name : "-", function); fclose(f); }
    }
}

static void say(const Instance *c, fmi3Status status, const char *text) {
    if (c->log) c->log(c->env, status, "logAll", text);
}

static fmi3Status refuse(const Instance *c, const char *text) {
    say(c, fmi3Error, text);
    return fmi3Error;
}

/* the values of variable vr: a pointer to them and their number (0: no such variable) */
static size_t values(Instance *c, fmi3ValueReference vr, fmi3Float64 **p) {
    switch (vr) {
    case VR_TIME: *p = &c->time; return 1;
    case VR_K: *p = &c->k; return 1;
    case VR_X0: *p = c->x0; return c->n;
    case VR_U: *p = c->u; return c->n;
    case VR_X: *p = c->x; return c->n;
    case VR_FAIL_AT: *p = &c->fail_at; return 1;
    case VR_STOP_AT: *p = &c->stop_at; return 1;
    default: return 0;
    }
}

static fmi3Float64 sum(const Instance *c) {
    fmi3Float64 s = 0.0;
    for (size_t i = 0; i < c->n; i++) s += c->x[i];
    return s;
}

FMI3_Export const char *fmi3GetVersion(void) { return fmi3Version; }

FMI3_Export fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                                           size_t nCategories, const fmi3String categories[]) {
    (void)loggingOn; (void)nCategories; (void)categories;
    trace(instance, "fmi3SetDebugLogging");
    return fmi3OK;
}

FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(
        fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
        fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
        fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
        size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
        fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)loggingOn; (void)eventModeUsed;
    (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    Instance *c = calloc(1, sizeof(Instance));
    if (!c) return NULL;
    snprintf(c->name, sizeof c->name, "%s", instanceName ? instanceName : "?");
    c->log = logMessage;
    c->env = instanceEnvironment;
    trace(c, "fmi3InstantiateCoSimulation");
    if (!instantiationToken || strcmp(instantiationToken, TOKEN) != 0) {
        say(c, fmi3Error, "Integrator3: wrong instantiation token");
        free(c);
        return NULL;
    }
    c->n = 3;
    c->k = 1.0;
    c->fail_at = c->stop_at = 1e300;
    c->fail_status = fmi3Error;
    return c;
}

FMI3_Export void fmi3FreeInstance(fmi3Instance instance) {
    trace(instance, "fmi3FreeInstance");
    free(instance);
}

static fmi3Status switch_mode(Instance *c, const char *function, Mode from, Mode to) {
    trace(c, function);
    if (c->mode != from) return refuse(c, "Integrator3: a call in the wrong state");
    c->mode = to;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return switch_mode(instance, "fmi3EnterConfigurationMode", INSTANTIATED, CONFIGURATION);
}

FMI3_Export fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return switch_mode(instance, "fmi3ExitConfigurationMode", CONFIGURATION, INSTANTIATED);
}

FMI3_Export fmi3Status fmi3EnterInitializationMode(fmi3Instance instance,
        fmi3Boolean toleranceDefined, fmi3Float64 tolerance, fmi3Float64 startTime,
        fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *c = instance;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    trace(c, "fmi3EnterInitializationMode");
    if (c->mode != INSTANTIATED) return refuse(c, "Integrator3: not in Instantiated state");
    c->time = startTime;
    c->mode = INITIALIZATION;
    memcpy(c->x, c->x0, sizeof c->x);
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *c = instance;
    trace(c, "fmi3ExitInitializationMode");
    memcpy(c->x, c->x0, sizeof c->x);
    c->mode = STEPPING;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3Terminate(fmi3Instance instance) {
    Instance *c = instance;
    trace(c, "fmi3Terminate");
    c->mode = TERMINATED;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3Reset(fmi3Instance instance) {
    trace(instance, "fmi3Reset");
    return refuse(instance, "Integrator3: fmi3Reset is not implemented");
}

FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, fmi3Float64 out[], size_t nValues) {
    Instance *c = instance;
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        fmi3Float64 *p, s;
        size_t m = values(c, vr[i], &p);
        if (vr[i] == VR_SUM) { s = sum(c); p = &s; m = 1; }
        if (m == 0 && vr[i] != VR_X0 && vr[i] != VR_U && vr[i] != VR_X)
            return refuse(c, "Integrator3: fmi3GetFloat64 of an unknown value reference");
        if (k + m > nValues) return refuse(c, "Integrator3: fmi3GetFloat64: nValues too small");
        memcpy(out + k, p, m * sizeof *p);
        k += m;
    }
    return k == nValues ? fmi3OK : refuse(c, "Integrator3: fmi3GetFloat64: nValues too large");
}

FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[],
                                      size_t nvr, const fmi3Float64 in[], size_t nValues) {
    Instance *c = instance;
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        fmi3Float64 *p;
        size_t m = values(c, vr[i], &p);
        if (m == 0 || vr[i] == VR_X || vr[i] == VR_TIME)
            return refuse(c, "Integrator3: fmi3SetFloat64 of an output or an unknown variable");
        if (k + m > nValues) return refuse(c, "Integrator3: fmi3SetFloat64: nValues too small");
        memcpy(p, in + k, m * sizeof *p);
        k += m;
    }
    return k == nValues ? fmi3OK : refuse(c, "Integrator3: fmi3SetFloat64: nValues too large");
}

FMI3_Export fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, fmi3UInt64 out[], size_t nValues) {
    Instance *c = instance;
    if (nvr != 1 || nValues != 1 || vr[0] != VR_N)
        return refuse(c, "Integrator3: fmi3GetUInt64 of anything but n");
    out[0] = c->n;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference vr[],
                                     size_t nvr, const fmi3UInt64 in[], size_t nValues) {
    Instance *c = instance;
    trace(c, "fmi3SetUInt64");
    if (nvr != 1 || nValues != 1 || vr[0] != VR_N)
        return refuse(c, "Integrator3: fmi3SetUInt64 of anything but n");
    if (c->mode != CONFIGURATION)
        return refuse(c, "Integrator3: the structural parameter n is set in Configuration Mode");
    if (in[0] < 1 || in[0] > MAX_N) return refuse(c, "Integrator3: n must be 1..64");
    c->n = in[0];
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, fmi3Int32 out[], size_t nValues) {
    Instance *c = instance;
    if (nvr != nValues) return refuse(c, "Integrator3: fmi3GetInt32: nValues != nvr");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == VR_FAIL_STATUS) out[i] = c->fail_status;
        else if (vr[i] == VR_DELAY) out[i] = c->delay;
        else return refuse(c, "Integrator3: fmi3GetInt32 of an unknown value reference");
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 in[], size_t nValues) {
    Instance *c = instance;
    if (nvr != nValues) return refuse(c, "Integrator3: fmi3SetInt32: nValues != nvr");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == VR_FAIL_STATUS) c->fail_status = in[i];
        else if (vr[i] == VR_DELAY) c->delay = in[i];
        else return refuse(c, "Integrator3: fmi3SetInt32 of an unknown value reference");
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
        fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
        fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
        fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *c = instance;
    (void)noSetFMUStatePriorToCurrentPoint;
    trace(c, "fmi3DoStep");
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = currentCommunicationPoint;
    if (c->mode != STEPPING) return refuse(c, "Integrator3: fmi3DoStep outside Step Mode");
    if (currentCommunicationPoint >= c->fail_at) {
        char text[160];
        if (c->fail_status == 6) abort();
        if (c->fail_status == 9) for (;;) pause();
        snprintf(text, sizeof text, "Integrator3: InjectedFault: refusing the step at t = %g",
                 currentCommunicationPoint);
        say(c, c->fail_status == fmi3Fatal ? fmi3Fatal : fmi3Error, text);
        return c->fail_status == fmi3Fatal ? fmi3Fatal : fmi3Error;
    }
    if (currentCommunicationPoint >= c->stop_at) {
        say(c, fmi3OK, "Integrator3: the end is reached, terminating");
        *terminateSimulation = fmi3True;
        return fmi3OK;
    }
    for (size_t i = 0; i < c->n; i++) c->x[i] += communicationStepSize * c->k * c->u[i];
    c->time = currentCommunicationPoint + communicationStepSize;
    *lastSuccessfulTime = c->time;
    return fmi3OK;
}
