/* fmi3_front.c: the FMI 3.0 co-simulation functions of the project's Python FMUs (front.h),
   over a pythonfmu3 slave, in place of pythonfmu3's libpythonfmu-export.so.

   Every call is checked before the slave sees it, and a misuse is answered with fmi3Error and
   one logged message naming the function (category logStatusError, even with logging off),
   never a crash and never OK:

   - the instance: NULL or not an FMI 3.0 instance of this library (its magic number);
   - the FMI 3.0 state machine of co-simulation without event mode (sections 3.2 and 4.2):
     Instantiated, Configuration Mode (structural parameters; entered only when the FMU has
     some), Initialization Mode, Step Mode, Reconfiguration Mode (only with tunable structural
     parameters), Terminated, and the error state: FMI 3.0 puts an FMU that returned fmi3Error
     into Terminated, from which fmi3FreeInstance, fmi3Reset, fmi3SetFMUState (back to a state
     saved before), the other FMU state functions, the getters (for diagnosis) and
     fmi3SetDebugLogging are allowed.  Getters are allowed in Instantiated (start values),
     Initialization and Step Mode and after termination, not in (Re)Configuration Mode;
   - arguments: NULL arrays with nValueReferences > 0, value references that are no variable
     of the called type, nValues other than the sum of the variables' sizes (an array's is the
     product of its dimensions, which may be structural parameters: recomputed when
     fmi3ExitConfigurationMode, fmi3SetFMUState or fmi3Reset may have changed them), variables
     that cannot be set in the current state (a structural parameter outside configuration
     mode, a fixed parameter after initialisation, an output, ...), NULL strings, an unknown
     log category;
   - fmi3InstantiateCoSimulation: a non-blank instance name, eventModeUsed and
     earlyReturnAllowed false (the blocks have no events and never return early), no required
     intermediate variables, the instantiation token of the record, the resource path (a
     native path, uri.c: NULL means the resources folder next to this library) and Python
     (python_host.c); it returns NULL after one message when any is wrong;
   - fmi3EnterInitializationMode: finite start time, stop time >= start, tolerance > 0;
   - fmi3DoStep: its output arguments not NULL, finite values, step size > 0, the
     communication point the last step ended at (within 1e-9 max(1, |t|)), not past the stop
     time; eventHandlingNeeded and earlyReturn are always false, terminateSimulation is the
     slave's;
   - FMU states (core.c): handles of this library, checked blobs (state_blob.c);
   - the functions of Model Exchange, Scheduled Execution, events, clocks, derivatives and
     dependencies, which the FMUs do not provide: fmi3Error with a message saying so.

   Each call returns the worst of its own checks, an exception of the slave (Error), and the
   status of every message the slave logged during the call (forwarded to the host's
   logMessage: Warning and worse always, OK messages when logging is on and the category
   enabled).  Not checked: FMI 3.0's rule that fmi3Get may not follow fmi3Set in Step Mode
   without a step in between (the getters answer the current values). */

#define _GNU_SOURCE
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "front.h"

#define FRONT3_MAGIC 0x47505433u /* "GPT3" */

enum { M_INSTANTIATED = 1, M_CONFIG = 2, M_INIT = 4, M_STEP = 8, M_RECONFIG = 16,
       M_TERMINATED = 32, M_ERROR = 64 };
#define M_ALL (M_INSTANTIATED | M_CONFIG | M_INIT | M_STEP | M_RECONFIG | M_TERMINATED | M_ERROR)
#define M_GET (M_INSTANTIATED | M_INIT | M_STEP | M_TERMINATED | M_ERROR)
#define M_SET (M_INSTANTIATED | M_CONFIG | M_INIT | M_STEP | M_RECONFIG)

/* the type codes of the FMI 3.0 types that no variable of the FMUs has (slave.c: TYPES3) */
enum { VAR_FLOAT32 = N_KINDS, VAR_INT8, VAR_UINT8, VAR_INT16, VAR_UINT16, VAR_UINT32,
       VAR_BINARY, VAR_CLOCK };

/* An FMI 3.0 instance: the shared core, the host's callback, the stop time. */
typedef struct {
    Core core;                   /* first: a Core * is a Front3 * */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
    int has_stop;
    double stop;
} Front3;

static const char *mode_name(int mode)
{
    switch (mode) {
    case M_INSTANTIATED: return "in the Instantiated state (before fmi3EnterInitializationMode)";
    case M_CONFIG: return "in Configuration Mode (only structural parameters may be set)";
    case M_INIT: return "in Initialization Mode";
    case M_STEP: return "in Step Mode (after fmi3ExitInitializationMode)";
    case M_RECONFIG: return "in Reconfiguration Mode";
    case M_TERMINATED: return "after fmi3Terminate";
    default: return "after an error (FMI 3.0's Terminated state: only fmi3FreeInstance, "
                    "fmi3Reset, the FMU state functions, the getters and fmi3SetDebugLogging "
                    "are allowed)";
    }
}

/* EmitFn: the host's logMessage */
static void emit(Core *c, Status status, const char *category, const char *message)
{
    Front3 *f = (Front3 *)c;
    if (f->logger != NULL)
        f->logger(f->env, (fmi3Status)status, category, message);
}

#define fail(...) ((fmi3Status)core_fail(__VA_ARGS__))
#define settle(f, s) ((fmi3Status)core_settle(f, s))

#define instance(c) core_instance(c, FRONT3_MAGIC)
#define ENTER(c, name, modes) CORE_ENTER(f, c, FRONT3_MAGIC, name, modes, fmi3Error)

/* whether some variable may be set in (re)configuration mode: the FMU has (tunable)
   structural parameters */
static int has_rule(const Core *f, int rule)
{
    for (size_t vr = 0; vr < f->slave.n_vars; vr++)
        if (f->slave.kind[vr] != VAR_NONE && (f->slave.rules[vr] & rule))
            return 1;
    return 0;
}

/* -- instances --------------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

static void say(fmi3InstanceEnvironment env, fmi3LogMessageCallback logger, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static void say(fmi3InstanceEnvironment env, fmi3LogMessageCallback logger, const char *fmt, ...)
{
    char msg[FRONT_MESSAGE];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (logger != NULL)
        logger(env, fmi3Error, "logStatusError", msg);
}

/* the resources folder of resourcePath, or the one next to this library when it is NULL */
static int resources_of(const char *path, char *out, size_t n, char *why, size_t nwhy)
{
    char dir[PATH_MAX], guess[PATH_MAX + 32];
    if (path != NULL)
        return resource_path_folder(path, out, n, why, nwhy);
    if (!own_dir(dir, sizeof dir)) {
        snprintf(why, nwhy, "resourcePath is NULL and this library's folder is unknown");
        return 0;
    }
    snprintf(guess, sizeof guess, "%s/../../resources", dir);
    if (realpath(guess, out) == NULL || !resource_path_folder(out, out, n, why, nwhy)) {
        snprintf(why, nwhy, "resourcePath is NULL and %.2000s is no folder", guess);
        return 0;
    }
    return 1;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    static const char fn[] = "fmi3InstantiateCoSimulation";
    char folder[PATH_MAX], why[FRONT_MESSAGE];
    const char *name = instanceName;
    fmi3InstanceEnvironment env = instanceEnvironment;
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (name == NULL || name[strspn(name, " \t\r\n")] == '\0') {
        say(env, logMessage, "%s: instanceName is %s (FMI 3.0 requires a name that is not "
            "blank)", fn, name ? "blank" : "NULL");
        return NULL;
    }
    if (eventModeUsed || earlyReturnAllowed) {
        say(env, logMessage, "%s: %s is true: this FMU has no event mode and never returns "
            "early (hasEventMode and mightReturnEarlyFromDoStep are false)", fn,
            eventModeUsed ? "eventModeUsed" : "earlyReturnAllowed");
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        say(env, logMessage, "%s: nRequiredIntermediateVariables = %zu: this FMU has no "
            "intermediate update (no variable has intermediateUpdate=\"true\")", fn,
            nRequiredIntermediateVariables);
        return NULL;
    }
    if (!resources_of(resourcePath, folder, sizeof folder, why, sizeof why)) {
        say(env, logMessage, "%s: the resource path %.2000s cannot be used: %s", fn,
            resourcePath ? resourcePath : "(NULL)", why);
        return NULL;
    }
    Front3 *f = (Front3 *)calloc(1, sizeof *f);
    if (f == NULL || (f->core.name = strdup(name)) == NULL) {
        free(f);
        say(env, logMessage, "%s: out of memory", fn);
        return NULL;
    }
    f->env = env;
    f->logger = logMessage;
    f->core.names = &NAMES3;
    f->core.emit = emit;
    f->core.mode_name = mode_name;
    f->core.error_mode = M_ERROR;
    f->core.all_modes = M_ALL;
    f->core.visible = visible;
    f->core.logging_on = loggingOn;
    return core_start(&f->core, 3, folder, instantiationToken, "instantiationToken",
                      FRONT3_MAGIC, M_INSTANTIATED);
}

void fmi3FreeInstance(fmi3Instance c)
{
    core_free(instance(c));
}

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    Core *f = instance(c);
    return f ? (fmi3Status)core_debug_logging(f, loggingOn, nCategories, categories) : fmi3Error;
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c)
{
    ENTER(c, "fmi3EnterConfigurationMode", M_INSTANTIATED | M_STEP);
    int reconfigure = f->mode == M_STEP;
    if (!has_rule(f, reconfigure ? SET_RECONFIGURATION : SET_CONFIGURATION))
        return fail(f, "fmi3EnterConfigurationMode: this FMU has no %sstructural parameter",
                    reconfigure ? "tunable " : "");
    f->mode = reconfigure ? M_RECONFIG : M_CONFIG;
    return fmi3OK;
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance c)
{
    ENTER(c, "fmi3ExitConfigurationMode", M_CONFIG | M_RECONFIG);
    fmi3Status s = settle(f, slave_sizes(f, &f->slave, core_log)); /* arrays resized */
    if (s < fmi3Error)
        f->mode = f->mode == M_CONFIG ? M_INSTANTIATED : M_STEP;
    return s;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    ENTER(c, "fmi3EnterInitializationMode", M_INSTANTIATED);
    if (!core_experiment_ok(f, "fmi3EnterInitializationMode", toleranceDefined, tolerance,
                            startTime, stopTimeDefined, stopTime))
        return fmi3Error;
    fmi3Status s = settle(f, slave_setup(f, &f->slave, core_log, startTime, stopTimeDefined,
                                         stopTime, toleranceDefined, tolerance));
    if (s < fmi3Error)
        s = (fmi3Status)core_transition(f, "fmi3EnterInitializationMode", M_INSTANTIATED,
                                        f->slave.m_enter, M_INIT);
    if (s < fmi3Error) {
        Front3 *f3 = (Front3 *)f;
        f->start = f->time = startTime;
        f3->has_stop = stopTimeDefined;
        f3->stop = stopTime;
    }
    return s;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    Core *f = instance(c); /* to Step Mode: eventModeUsed is false */
    return f ? (fmi3Status)core_transition(f, "fmi3ExitInitializationMode", M_INIT,
                                           f->slave.m_exit, M_STEP)
             : fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance c)
{
    Core *f = instance(c);
    return f ? (fmi3Status)core_transition(f, "fmi3Terminate", M_STEP, f->slave.m_terminate,
                                           M_TERMINATED)
             : fmi3Error;
}

fmi3Status fmi3Reset(fmi3Instance c)
{
    Core *f = instance(c);
    if (f == NULL)
        return fmi3Error;
    ((Front3 *)f)->has_stop = 0;
    return (fmi3Status)core_reset(f, M_INSTANTIATED);
}

/* -- values ---------------------------------------------------------------------------------- */

/* the setting rule of the instance's state */
static int rule_now(int mode)
{
    switch (mode) {
    case M_INSTANTIATED: return SET_INSTANTIATED;
    case M_CONFIG: return SET_CONFIGURATION;
    case M_INIT: return SET_INITIALIZATION;
    case M_RECONFIG: return SET_RECONFIGURATION;
    default: return SET_STEPPING;
    }
}

static const char *why_not(int rules)
{
    if (rules == 0)
        return "it is computed by the FMU, the independent variable or a constant";
    if (rules & SET_CONFIGURATION)
        return "a structural parameter: in Configuration Mode only";
    if (rules & SET_STEPPING)
        return "an input or tunable parameter";
    if (rules & SET_INITIALIZATION)
        return "a fixed parameter or start value: before fmi3ExitInitializationMode only";
    return "a start value: before fmi3EnterInitializationMode only";
}

/* Check an fmi3Get/Set call: arrays and value references (core.c), nValues against the sum
   of the variables' sizes and, setting, whether they may be set now (and no string is NULL);
   1 if the slave may be called. */
static int check_values(Core *f, const char *function, int kind, const fmi3ValueReference vr[],
                        size_t nvr, const void *value, size_t nValues, int setting)
{
    const Slave *s = &f->slave;
    size_t total = 0;
    if (!core_check_refs(f, function, kind, vr, nvr, value))
        return 0;
    for (size_t i = 0; i < nvr; i++) {
        fmi3ValueReference r = vr[i];
        total += s->size[r];
        if (setting && !(s->rules[r] & rule_now(f->mode))) {
            fail(f, "%s: %s (value reference %u) cannot be set %s (%s)", function, s->names[r],
                 r, mode_name(f->mode), why_not(s->rules[r]));
            return 0;
        }
    }
    if (total != nValues) {
        fail(f, "%s: nValues = %zu, but the %zu variables have %zu values (an array has as "
                "many as its dimensions' sizes multiplied)", function, nValues, nvr, total);
        return 0;
    }
    for (size_t i = 0; setting && kind == VAR_STRING && i < nValues; i++)
        if (((const fmi3String *)value)[i] == NULL) {
            fail(f, "%s: value %zu is a NULL string", function, i);
            return 0;
        }
    return 1;
}

/* an fmi3Get<T> (setting 0) or fmi3Set<T> (setting 1) call, checked, then the slave's */
static fmi3Status access(fmi3Instance c, const char *function, int kind,
                         const fmi3ValueReference vr[], size_t nvr, void *value, size_t nValues,
                         int setting)
{
    ENTER(c, function, setting ? M_SET : M_GET);
    if (!check_values(f, function, kind, vr, nvr, value, nValues, setting))
        return fmi3Error;
    if (nvr == 0)
        return fmi3OK;
    if (setting)
        return settle(f, slave_set(f, &f->slave, core_log, kind, vr, nvr, value, nValues));
    return settle(f, slave_get(f, &f->slave, core_log, kind, vr, nvr, value, nValues,
                               f->mode == M_STEP));
}

#define get_values(c, fn, kind, vr, nvr, values, n) access(c, fn, kind, vr, nvr, values, n, 0)
#define set_values(c, fn, kind, vr, nvr, values, n) \
    access(c, fn, kind, vr, nvr, (void *)(values), n, 1)

/* fmi3Get<T> and fmi3Set<T> of the types the slaves have (Float64, Int32, Int64, UInt64,
   Boolean, String) and of those they have not (every call with a value reference fails) */
#define GET_SET(T, CT, KIND)                                                                   \
    fmi3Status fmi3Get##T(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,           \
                          CT values[], size_t nValues)                                         \
    {                                                                                          \
        return get_values(c, "fmi3Get" #T, KIND, vr, nvr, values, nValues);                    \
    }                                                                                          \
    fmi3Status fmi3Set##T(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,           \
                          const CT values[], size_t nValues)                                   \
    {                                                                                          \
        return set_values(c, "fmi3Set" #T, KIND, vr, nvr, values, nValues);                    \
    }

/* the slaves' types */
GET_SET(Float64, fmi3Float64, VAR_REAL) GET_SET(Int32, fmi3Int32, VAR_INTEGER)
GET_SET(Int64, fmi3Int64, VAR_INT64) GET_SET(UInt64, fmi3UInt64, VAR_UINT64)
GET_SET(Boolean, fmi3Boolean, VAR_BOOLEAN) GET_SET(String, fmi3String, VAR_STRING)
/* types no variable has */
GET_SET(Float32, fmi3Float32, VAR_FLOAT32) GET_SET(Int8, fmi3Int8, VAR_INT8)
GET_SET(UInt8, fmi3UInt8, VAR_UINT8) GET_SET(Int16, fmi3Int16, VAR_INT16)
GET_SET(UInt16, fmi3UInt16, VAR_UINT16) GET_SET(UInt32, fmi3UInt32, VAR_UINT32)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)valueSizes;
    return get_values(c, "fmi3GetBinary", VAR_BINARY, vr, nvr, values, nValues);
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes;
    return set_values(c, "fmi3SetBinary", VAR_BINARY, vr, nvr, values, nValues);
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    return get_values(c, "fmi3GetClock", VAR_CLOCK, vr, nvr, values, nvr);
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    return set_values(c, "fmi3SetClock", VAR_CLOCK, vr, nvr, values, nvr);
}

/* -- FMU states (core.c) ------------------------------------------------------------------- */

/* fmi3<name>(params): allowed in every state, the call of core.c */
#define STATE_CALL(name, params, call)                                                         \
    fmi3Status fmi3##name params                                                               \
    {                                                                                          \
        ENTER(c, "fmi3" #name, M_ALL);                                                         \
        return (fmi3Status)call;                                                               \
    }

STATE_CALL(GetFMUState, (fmi3Instance c, fmi3FMUState *FMUState), core_get_state(f, FMUState))
STATE_CALL(SetFMUState, (fmi3Instance c, fmi3FMUState FMUState), core_set_state(f, FMUState))
STATE_CALL(FreeFMUState, (fmi3Instance c, fmi3FMUState *FMUState),
           core_free_state(f, FMUState))
STATE_CALL(SerializedFMUStateSize, (fmi3Instance c, fmi3FMUState FMUState, size_t *size),
           core_state_size(f, FMUState, size))
STATE_CALL(SerializeFMUState,
           (fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size),
           core_serialize(f, FMUState, (char *)serializedState, size))
STATE_CALL(DeserializeFMUState,
           (fmi3Instance c, const fmi3Byte serializedState[], size_t size,
            fmi3FMUState *FMUState),
           core_deserialize(f, (const char *)serializedState, size, FMUState))

/* -- stepping -------------------------------------------------------------------------------- */

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(c, "fmi3DoStep", M_STEP);
    const Front3 *f3 = (const Front3 *)f;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return fail(f, "fmi3DoStep: the output argument %s is NULL",
                    !eventHandlingNeeded ? "eventHandlingNeeded"
                    : !terminateSimulation ? "terminateSimulation"
                    : !earlyReturn ? "earlyReturn" : "lastSuccessfulTime");
    *eventHandlingNeeded = *terminateSimulation = *earlyReturn = fmi3False;
    *lastSuccessfulTime = f->time;
    if (!core_step_ok(f, t, h))
        return fmi3Error;
    if (f3->has_stop && t + h > f3->stop + 1e-9 * fmax(1.0, fabs(f3->stop)))
        return fail(f, "fmi3DoStep: the step from %.17g by %.17g ends past the stop time %.17g "
                       "of fmi3EnterInitializationMode", t, h, f3->stop);
    StepResult result;
    fmi3Status s = settle(f, slave_do_step(f, &f->slave, core_log, t, h, &result));
    if (s <= fmi3Warning) {
        f->time = t + h;
        f->wants_to_terminate = result.terminate;
    } else if (s == fmi3Discard) { /* the FMU stays at t (FMI 3.0: the same state as before) */
        f->wants_to_terminate = result.terminate;
    }
    if (s <= fmi3Discard) {
        *terminateSimulation = f->wants_to_terminate ? fmi3True : fmi3False;
        *lastSuccessfulTime = f->time;
    }
    return s;
}

/* -- not provided (the modelDescription's capability flags say so) --------------------------- */

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn;
    say(instanceEnvironment, logMessage, "fmi3InstantiateModelExchange: this FMU implements "
        "co-simulation only (fmi3InstantiateCoSimulation)");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    say(instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution: this FMU "
        "implements co-simulation only (fmi3InstantiateCoSimulation)");
    return NULL;
}

/* fmi3Error with a message "name: not provided (why)", the instance in the error state */
static fmi3Status refuse(fmi3Instance c, const char *name, const char *why)
{
    Core *f = instance(c);
    return f == NULL ? fmi3Error : fail(f, "%s: not provided (%s)", name, why);
}

#define NO_EVENTS "this FMU has no event mode: eventModeUsed is false"
#define NO_CLOCKS "this FMU has no clocks"
#define ME_ONLY "a Model Exchange function; this FMU implements co-simulation only"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"

fmi3Status fmi3EnterEventMode(fmi3Instance c) { return refuse(c, "fmi3EnterEventMode", NO_EVENTS); }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return refuse(c, "fmi3EnterStepMode", NO_EVENTS); }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c)
{ return refuse(c, "fmi3EvaluateDiscreteStates", NO_EVENTS); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *a, fmi3Boolean *b,
                                    fmi3Boolean *d, fmi3Boolean *e, fmi3Boolean *g,
                                    fmi3Float64 *h)
{ return refuse(c, "fmi3UpdateDiscreteStates", NO_EVENTS); }
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n)
{ return refuse(c, "fmi3GetNumberOfVariableDependencies", "providesPerElementDependencies is "
                "false; the modelDescription's ModelStructure lists the dependencies"); }
fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference d, size_t e[],
                                       fmi3ValueReference h[], size_t i[],
                                       fmi3DependencyKind k[], size_t n)
{ return refuse(c, "fmi3GetVariableDependencies", "providesPerElementDependencies is false; "
                "the modelDescription's ModelStructure lists the dependencies"); }
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu,
                                        const fmi3ValueReference k[], size_t nk,
                                        const fmi3Float64 s[], size_t ns, fmi3Float64 v[],
                                        size_t nv)
{ return refuse(c, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives is false"); }
fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu,
                                    const fmi3ValueReference k[], size_t nk,
                                    const fmi3Float64 s[], size_t ns, fmi3Float64 v[], size_t nv)
{ return refuse(c, "fmi3GetAdjointDerivative", "providesAdjointDerivatives is false"); }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 order[], fmi3Float64 values[], size_t n)
{ return refuse(c, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0"); }
/* the clock functions: fmi3<name>(instance, vr, nvr, rest...) */
#define CLOCK_STUB(name, ...)                                                                  \
    fmi3Status fmi3##name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,           \
                          __VA_ARGS__)                                                         \
    {                                                                                          \
        return refuse(c, "fmi3" #name, NO_CLOCKS);                                             \
    }

CLOCK_STUB(GetIntervalDecimal, fmi3Float64 a[], fmi3IntervalQualifier q[])
CLOCK_STUB(GetIntervalFraction, fmi3UInt64 a[], fmi3UInt64 b[], fmi3IntervalQualifier q[])
CLOCK_STUB(GetShiftDecimal, fmi3Float64 a[])
CLOCK_STUB(GetShiftFraction, fmi3UInt64 a[], fmi3UInt64 b[])
CLOCK_STUB(SetIntervalDecimal, const fmi3Float64 a[])
CLOCK_STUB(SetIntervalFraction, const fmi3UInt64 a[], const fmi3UInt64 b[])
CLOCK_STUB(SetShiftDecimal, const fmi3Float64 a[])
CLOCK_STUB(SetShiftFraction, const fmi3UInt64 a[], const fmi3UInt64 b[])

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{ return refuse(c, "fmi3ActivateModelPartition", "a Scheduled Execution function; this FMU "
                "implements co-simulation only"); }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c)
{ return refuse(c, "fmi3EnterContinuousTimeMode", ME_ONLY); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean a, fmi3Boolean *b,
                                       fmi3Boolean *d)
{ return refuse(c, "fmi3CompletedIntegratorStep", ME_ONLY); }
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { return refuse(c, "fmi3SetTime", ME_ONLY); }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n)
{ return refuse(c, "fmi3SetContinuousStates", ME_ONLY); }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 d[], size_t n)
{ return refuse(c, "fmi3GetContinuousStateDerivatives", ME_ONLY); }
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 e[], size_t n)
{ return refuse(c, "fmi3GetEventIndicators", ME_ONLY); }
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n)
{ return refuse(c, "fmi3GetContinuousStates", ME_ONLY); }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n)
{ return refuse(c, "fmi3GetNominalsOfContinuousStates", ME_ONLY); }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n)
{ return refuse(c, "fmi3GetNumberOfEventIndicators", ME_ONLY); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n)
{ return refuse(c, "fmi3GetNumberOfContinuousStates", ME_ONLY); }

#pragma GCC diagnostic pop
