/* fmi2_front.c: the FMI 2.0 co-simulation functions of the project's Python FMUs (front.h).

   Every call is checked before the slave sees it, and a misuse is answered with fmi2Error and
   one logged message (category logStatusError, even with logging off), never a crash and never
   OK:

   - the instance: NULL or not an instance of this library (its magic number);
   - the FMI 2.0 state machine (co-simulation, section 4.2.4): instantiated, initialization
     mode, stepping (stepComplete), step failed (after fmi2Discard), terminated, error.  A call
     the current state does not allow, like any other error, leaves the instance in the error
     state, from which FMI 2.0 allows fmi2FreeInstance, fmi2Reset, fmi2SetFMUstate (back to a
     state saved before), the getters (for diagnosis) and fmi2SetDebugLogging;
   - arguments: NULL arrays with nvr > 0, value references that are not variables of the
     called type, variables that cannot be set in the current state (a fixed parameter after
     initialisation, an output while stepping, ...), NULL strings, non-finite or non-positive
     step sizes, a communication point other than the one the last step ended at (within
     1e-9 max(1, |t|), so that a host's own clock may differ by rounding), an unknown log
     category;
   - fmi2Instantiate: the callbacks, a non-empty instance name, co-simulation, the GUID of the
     record, the resource location (uri.c) and Python (python_host.c); it returns NULL after
     one message when any is wrong;
   - FMU states are handles of this library (core.c): a pointer that is not one (a state of
     another FMU, freed, or garbage) is refused without being dereferenced.  A serialised state
     carries the GUID, a length and a CRC-32 (state_blob.c) and is range-checked;
     fmi2SerializeFMUstate checks the buffer size.

   What does not depend on the FMI version (logging, the error state, instantiation after the
   arguments, value references, FMU states) is core.c's, shared with fmi3_front.c.

   Each call returns the worst of its own checks, an exception of the slave (Error), and the
   status of every message the slave logged during the call (forwarded to the host's logger:
   Warning and worse always, OK messages when logging is on and the category enabled). */

#define _GNU_SOURCE
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "front.h"

#include "fmi2Functions.h"

#define FRONT_MAGIC 0x47505446u /* "GPTF" */

/* An FMI 2.0 instance: the shared core and the host's callbacks. */
typedef struct {
    Core core;                   /* first: a Core * is a Front * */
    fmi2CallbackFunctions host;  /* the host's callbacks (copied) */
} Front;

enum { M_INSTANTIATED = 1, M_INIT = 2, M_STEP = 4, M_FAILED = 8, M_TERMINATED = 16,
       M_ERROR = 32 };
#define M_ALL (M_INSTANTIATED | M_INIT | M_STEP | M_FAILED | M_TERMINATED | M_ERROR)
#define M_GET (M_INIT | M_STEP | M_FAILED | M_TERMINATED | M_ERROR)
#define M_SET (M_INSTANTIATED | M_INIT | M_STEP)
#define M_STATUS (M_STEP | M_FAILED | M_TERMINATED)

static const char *mode_name(int mode)
{
    switch (mode) {
    case M_INSTANTIATED: return "before fmi2EnterInitializationMode";
    case M_INIT: return "in initialization mode";
    case M_STEP: return "while stepping (after fmi2ExitInitializationMode)";
    case M_FAILED: return "after a step that returned fmi2Discard";
    case M_TERMINATED: return "after fmi2Terminate";
    default: return "after an error (only fmi2FreeInstance, fmi2Reset, fmi2SetFMUstate, the "
                    "getters and fmi2SetDebugLogging are allowed)";
    }
}

/* -- logging ------------------------------------------------------------------------------ */

/* EmitFn: the host's logger, with the instance's name */
static void emit(Core *c, Status status, const char *category, const char *message)
{
    Front *f = (Front *)c;
    if (f->host.logger != NULL)
        f->host.logger(f->host.componentEnvironment, c->name, (fmi2Status)status, category,
                       "%s", message);
}

#define fail(...) ((fmi2Status)core_fail(__VA_ARGS__))
#define settle(f, s) ((fmi2Status)core_settle(f, s))

#define instance(c) core_instance(c, FRONT_MAGIC)
#define ENTER(c, name, modes) CORE_ENTER(f, c, FRONT_MAGIC, name, modes, fmi2Error)

/* -- the FMI 2.0 functions ---------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

static void host_error(const fmi2CallbackFunctions *cb, fmi2String name, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static void host_error(const fmi2CallbackFunctions *cb, fmi2String name, const char *fmt, ...)
{
    char msg[FRONT_MESSAGE];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (cb != NULL && cb->logger != NULL)
        cb->logger(cb->componentEnvironment, name ? name : "", fmi2Error, "logStatusError", "%s",
                   msg);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    char folder[PATH_MAX], why[FRONT_MESSAGE];
    const char *name = instanceName;
    if (functions == NULL)
        return NULL; /* nowhere to say why */
    if (name == NULL || name[0] == '\0') {
        host_error(functions, "", "fmi2Instantiate: instanceName is %s (FMI 2.0 requires a "
                   "non-empty name)", name ? "empty" : "NULL");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        host_error(functions, name, "fmi2Instantiate: fmuType %d is not fmi2CoSimulation (%d): "
                   "this FMU implements co-simulation only", (int)fmuType, (int)fmi2CoSimulation);
        return NULL;
    }
    if (!resource_folder(fmuResourceLocation, folder, sizeof folder, why, sizeof why)) {
        host_error(functions, name, "fmi2Instantiate: the resource location %.2000s cannot be "
                   "used: %s", fmuResourceLocation ? fmuResourceLocation : "(NULL)", why);
        return NULL;
    }
    Front *f = (Front *)calloc(1, sizeof *f);
    if (f == NULL || (f->core.name = strdup(name)) == NULL) {
        free(f);
        host_error(functions, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    f->host = *functions;
    f->core.names = &NAMES2;
    f->core.emit = emit;
    f->core.mode_name = mode_name;
    f->core.error_mode = M_ERROR;
    f->core.all_modes = M_ALL;
    f->core.visible = visible != fmi2False;
    f->core.logging_on = loggingOn != fmi2False;
    return core_start(&f->core, 2, folder, fmuGUID, "GUID", FRONT_MAGIC, M_INSTANTIATED);
}

void fmi2FreeInstance(fmi2Component c)
{
    core_free(instance(c));
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Core *f = instance(c);
    return f ? (fmi2Status)core_debug_logging(f, loggingOn != fmi2False, nCategories, categories)
             : fmi2Error;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    ENTER(c, "fmi2SetupExperiment", M_INSTANTIATED);
    int has_stop = stopTimeDefined != fmi2False, has_tol = toleranceDefined != fmi2False;
    if (!core_experiment_ok(f, "fmi2SetupExperiment", has_tol, tolerance, startTime, has_stop,
                            stopTime))
        return fmi2Error;
    fmi2Status s = settle(f, slave_setup(f, &f->slave, core_log, startTime, has_stop, stopTime,
                                         has_tol, tolerance));
    if (s < fmi2Error)
        f->start = f->time = startTime;
    return s;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Core *f = instance(c);
    return f ? (fmi2Status)core_transition(f, "fmi2EnterInitializationMode", M_INSTANTIATED,
                                           f->slave.m_enter, M_INIT)
             : fmi2Error;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Core *f = instance(c);
    return f ? (fmi2Status)core_transition(f, "fmi2ExitInitializationMode", M_INIT,
                                           f->slave.m_exit, M_STEP)
             : fmi2Error;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Core *f = instance(c);
    return f ? (fmi2Status)core_transition(f, "fmi2Terminate", M_STEP | M_FAILED,
                                           f->slave.m_terminate, M_TERMINATED)
             : fmi2Error;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Core *f = instance(c);
    return f ? (fmi2Status)core_reset(f, M_INSTANTIATED) : fmi2Error;
}

/* -- values ---------------------------------------------------------------------------------- */

/* Check an fmi2Get/Set call's arrays and value references (core.c) and, setting, whether the
   variables may be set in the current state; 1 if the slave may be called. */
static int check_values(Core *f, const char *function, int kind, const fmi2ValueReference vr[],
                        size_t nvr, const void *value, int setting)
{
    const Slave *s = &f->slave;
    if (!core_check_refs(f, function, kind, vr, nvr, value))
        return 0;
    for (size_t i = 0; setting && i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        int need = f->mode == M_INSTANTIATED ? SET_INSTANTIATED
                 : f->mode == M_INIT ? SET_INITIALIZATION : SET_STEPPING;
        if (!(s->rules[r] & need)) {
            int rules = s->rules[r];
            fail(f, "%s: %s (value reference %u) cannot be set %s (%s)", function, s->names[r],
                 r, mode_name(f->mode),
                 rules == 0 ? "it is computed by the FMU or a constant"
                 : rules & SET_STEPPING ? "an input or tunable parameter"
                 : rules & SET_INITIALIZATION ? "a fixed parameter or start value: before "
                                                "fmi2ExitInitializationMode only"
                                              : "a start value: before "
                                                "fmi2EnterInitializationMode only");
            return 0;
        }
        if (kind == VAR_STRING && ((const fmi2String *)value)[i] == NULL) {
            fail(f, "%s: the value of %s is a NULL string", function, s->names[r]);
            return 0;
        }
    }
    return 1;
}

static fmi2Status get_values(fmi2Component c, const char *function, int kind,
                             const fmi2ValueReference vr[], size_t nvr, void *value)
{
    ENTER(c, function, M_GET);
    if (!check_values(f, function, kind, vr, nvr, value, 0))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    return settle(f, slave_get(f, &f->slave, core_log, kind, vr, nvr, value, nvr,
                               f->mode == M_STEP));
}

static fmi2Status set_values(fmi2Component c, const char *function, int kind,
                             const fmi2ValueReference vr[], size_t nvr, const void *value)
{
    ENTER(c, function, M_SET);
    if (!check_values(f, function, kind, vr, nvr, value, 1))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    return settle(f, slave_set(f, &f->slave, core_log, kind, vr, nvr, value, nvr));
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    return get_values(c, "fmi2GetReal", VAR_REAL, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    return get_values(c, "fmi2GetInteger", VAR_INTEGER, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    return get_values(c, "fmi2GetBoolean", VAR_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    return get_values(c, "fmi2GetString", VAR_STRING, vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    return set_values(c, "fmi2SetReal", VAR_REAL, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    return set_values(c, "fmi2SetInteger", VAR_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    return set_values(c, "fmi2SetBoolean", VAR_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    return set_values(c, "fmi2SetString", VAR_STRING, vr, nvr, value);
}

/* -- FMU states (core.c) ---------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ENTER(c, "fmi2GetFMUstate", M_ALL);
    return (fmi2Status)core_get_state(f, FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    ENTER(c, "fmi2SetFMUstate", M_ALL);
    return (fmi2Status)core_set_state(f, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ENTER(c, "fmi2FreeFMUstate", M_ALL);
    return (fmi2Status)core_free_state(f, FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    ENTER(c, "fmi2SerializedFMUstateSize", M_ALL);
    return (fmi2Status)core_state_size(f, FMUstate, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    ENTER(c, "fmi2SerializeFMUstate", M_ALL);
    return (fmi2Status)core_serialize(f, FMUstate, serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    ENTER(c, "fmi2DeSerializeFMUstate", M_ALL);
    return (fmi2Status)core_deserialize(f, serializedState, size, FMUstate);
}

/* -- not provided (the capability flags say so) ---------------------------------------------- */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    ENTER(c, "fmi2GetDirectionalDerivative", M_ALL);
    return fail(f, "fmi2GetDirectionalDerivative: not provided "
                   "(providesDirectionalDerivative=\"false\")");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    ENTER(c, "fmi2SetRealInputDerivatives", M_ALL);
    return fail(f, "fmi2SetRealInputDerivatives: not provided (canInterpolateInputs=\"false\")");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    ENTER(c, "fmi2GetRealOutputDerivatives", M_ALL);
    return fail(f, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    ENTER(c, "fmi2CancelStep", M_ALL);
    return fail(f, "fmi2CancelStep: no step is in progress (fmi2DoStep never returns "
                   "fmi2Pending)");
}

/* -- stepping -------------------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(c, "fmi2DoStep", M_STEP);
    const double t = currentCommunicationPoint, h = communicationStepSize;
    if (!core_step_ok(f, t, h))
        return fmi2Error;
    StepResult result;
    fmi2Status s = settle(f, slave_do_step(f, &f->slave, core_log, t, h, &result));
    if (s <= fmi2Warning) {
        f->time = t + h;
        f->wants_to_terminate = 0;
    } else if (s == fmi2Discard) {
        f->mode = M_FAILED;
        f->wants_to_terminate = 1;
    }
    return s;
}

/* The instance of a status call (allowed after a step, value not NULL), or NULL (logged). */
static Core *status_call(fmi2Component c, const char *function, const void *value)
{
    Core *f = core_enter(c, FRONT_MAGIC, function, M_STATUS);
    if (f != NULL && value == NULL) {
        fail(f, "%s: value is NULL", function);
        return NULL;
    }
    return f;
}

/* fmi2DoStepStatus and fmi2PendingStatus: no asynchronous steps; no Integer status kind */
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    return status_call(c, "fmi2GetStatus", value) ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    return status_call(c, "fmi2GetIntegerStatus", value) ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    return status_call(c, "fmi2GetStringStatus", value) ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Core *f = status_call(c, "fmi2GetRealStatus", value);
    if (f == NULL)
        return fmi2Error;
    if (s != fmi2LastSuccessfulTime)
        return fmi2Discard;
    *value = f->time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Core *f = status_call(c, "fmi2GetBooleanStatus", value);
    if (f == NULL)
        return fmi2Error;
    if (s != fmi2Terminated)
        return fmi2Discard;
    *value = f->wants_to_terminate ? fmi2True : fmi2False;
    return fmi2OK;
}
