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
   - FMU states are handles of this library, kept in a registry: a pointer that is not one (a
     state of another FMU, freed, or garbage) is refused without being dereferenced.  A
     serialised state carries the GUID, a length and a CRC-32 (state_blob.c) and is
     range-checked; fmi2SerializeFMUstate checks the buffer size.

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

#define FRONT_MAGIC 0x47505446u /* "GPTF" */
#define STATE_MAGIC 0x47505453u /* "GPTS" */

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

/* -- logging -------------------------------------------------------------------------------- */

static int wants_debug(const Front *f, const char *category)
{
    if (!f->logging_on)
        return 0;
    if (f->n_enabled == 0)
        return 1;
    for (size_t i = 0; i < f->n_enabled; i++)
        if (strcmp(f->enabled[i], "logAll") == 0 ||
            (category && strcmp(f->enabled[i], category) == 0))
            return 1;
    return 0;
}

static void front_log(Front *f, fmi2Status status, const char *category, const char *message)
{
    if (f->host.logger == NULL || (status == fmi2OK && !wants_debug(f, category)))
        return;
    f->host.logger(f->host.componentEnvironment, f->name, status, category ? category : "",
                   "%s", message ? message : "");
}

__attribute__((format(printf, 2, 3)))
static fmi2Status fail(Front *f, const char *fmt, ...) /* log an Error, enter the error state */
{
    char msg[FRONT_MESSAGE];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    front_log(f, fmi2Error, "logStatusError", msg);
    f->mode = M_ERROR;
    return fmi2Error;
}

/* the status of a call into the slave: an Error there enters the error state */
static fmi2Status settle(Front *f, fmi2Status s)
{
    if (s >= fmi2Error)
        f->mode = M_ERROR;
    return s;
}

static Front *instance(fmi2Component c)
{
    Front *f = (Front *)c;
    return f != NULL && f->magic == FRONT_MAGIC ? f : NULL;
}

/* The instance, if the call is allowed in its state; else NULL (logged, error state). */
static Front *enter(fmi2Component c, const char *function, int modes)
{
    Front *f = instance(c);
    if (f == NULL)
        return NULL;
    if (!(f->mode & modes)) {
        fail(f, "%s is not allowed %s", function, mode_name(f->mode));
        return NULL;
    }
    if (f->slave.slave == NULL) {
        fail(f, "%s: the instance has no slave (fmi2Reset failed); only fmi2FreeInstance and "
                "fmi2Reset are possible", function);
        return NULL;
    }
    return f;
}

#define ENTER(c, name, modes)                                                                  \
    Front *f = enter(c, name, modes);                                                          \
    if (f == NULL)                                                                             \
        return fmi2Error

/* -- FMU states: handles of this library ----------------------------------------------------- */

typedef struct Box {
    uint32_t magic;
    struct Box *next;
    Front *owner;
    BlobFields fields;
    PyObject *state;  /* the slave's state object */
    char *bytes;      /* its serialised form, once asked for */
    size_t n_bytes;
} Box;

static pthread_mutex_t boxes_lock = PTHREAD_MUTEX_INITIALIZER;
static Box *boxes; /* every live state of every instance of this library copy */

/* Freed boxes are kept (emptied) for a while before their memory goes back to malloc, so that a
   host's dangling pointer to a state it freed is not the address of a new one: it is refused
   as long as fewer than QUARANTINE states were freed since. */
#define QUARANTINE 64
static Box *quarantine[QUARANTINE];
static size_t quarantined;

static Box *find_box(const void *p)
{
    Box *b;
    pthread_mutex_lock(&boxes_lock);
    for (b = boxes; b != NULL && (const void *)b != p; b = b->next)
        ;
    pthread_mutex_unlock(&boxes_lock);
    return b;
}

static Box *new_box(Front *owner)
{
    Box *b = (Box *)calloc(1, sizeof *b);
    if (b == NULL)
        return NULL;
    b->magic = STATE_MAGIC;
    b->owner = owner;
    pthread_mutex_lock(&boxes_lock);
    b->next = boxes;
    boxes = b;
    pthread_mutex_unlock(&boxes_lock);
    return b;
}

static void clear_box(Box *b)
{
    slave_release(b->state);
    b->state = NULL;
    free(b->bytes);
    b->bytes = NULL;
    b->n_bytes = 0;
}

static void free_box(Box *b)
{
    clear_box(b);
    b->magic = 0;
    pthread_mutex_lock(&boxes_lock);
    for (Box **p = &boxes; *p != NULL; p = &(*p)->next)
        if (*p == b) {
            *p = b->next;
            break;
        }
    Box *oldest = quarantine[quarantined % QUARANTINE];
    quarantine[quarantined++ % QUARANTINE] = b;
    pthread_mutex_unlock(&boxes_lock);
    free(oldest);
}

static void free_boxes_of(Front *f)
{
    for (;;) {
        Box *b;
        pthread_mutex_lock(&boxes_lock);
        for (b = boxes; b != NULL && b->owner != f; b = b->next)
            ;
        pthread_mutex_unlock(&boxes_lock);
        if (b == NULL)
            return;
        free_box(b);
    }
}

/* a state handle of this library, or NULL (logged, error state) */
static Box *state_arg(Front *f, const char *function, const void *p)
{
    Box *b = p ? find_box(p) : NULL;
    if (b == NULL)
        fail(f, "%s: %s is not an FMU state of this FMU (not returned by fmi2GetFMUstate or "
                "fmi2DeSerializeFMUstate of %s, or already freed)", function,
             p ? "the state" : "FMUstate NULL", f->record.slave_class);
    return b;
}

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

static void free_front(Front *f)
{
    for (size_t i = 0; i < f->n_enabled; i++)
        free(f->enabled[i]);
    free(f->enabled);
    free(f->name);
    f->magic = 0;
    free(f);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    char msg[FRONT_MESSAGE], folder[PATH_MAX], why[FRONT_MESSAGE];
    Record own;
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
    int have_own = read_own_record(&own);
    if (!resource_folder(fmuResourceLocation, folder, sizeof folder, why, sizeof why)) {
        host_error(functions, name, "fmi2Instantiate: the resource location %.2000s cannot be "
                   "used: %s", fmuResourceLocation ? fmuResourceLocation : "(NULL)", why);
        return NULL;
    }
    Front *f = (Front *)calloc(1, sizeof *f);
    if (f == NULL || (f->name = strdup(name)) == NULL) {
        free(f);
        host_error(functions, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    if (have_own)
        f->record = own;
    else if (!read_record(folder, &f->record)) {
        host_error(functions, name, "fmi2Instantiate: cannot read the FMU's record %s (%s) nor "
                   "the one next to its library (%s)", f->record.file, strerror(f->record.error),
                   own.file);
        free_front(f);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, f->record.guid) != 0) {
        host_error(functions, name, "fmi2Instantiate: wrong GUID %s, expected %s (the GUID in "
                   "this FMU's modelDescription.xml)", fmuGUID ? fmuGUID : "(NULL)",
                   f->record.guid);
        free_front(f);
        return NULL;
    }
    if (!python_ready(&f->record, msg, sizeof msg)) {
        host_error(functions, name, "%s", msg);
        free_front(f);
        return NULL;
    }
    f->magic = FRONT_MAGIC;
    f->host = *functions;
    snprintf(f->resources, sizeof f->resources, "%s", folder);
    f->visible = visible != fmi2False;
    f->logging_on = loggingOn != fmi2False;
    if (!slave_open(f, &f->slave, &f->record, f->resources, f->name, f->visible, front_log)) {
        free_front(f);
        return NULL;
    }
    f->mode = M_INSTANTIATED;
    return f;
}

void fmi2FreeInstance(fmi2Component c)
{
    Front *f = instance(c);
    if (f == NULL)
        return;
    free_boxes_of(f);
    if (f->slave.slave != NULL)
        slave_close(&f->slave);
    free_front(f);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Front *f = instance(c);
    char **copy = NULL;
    if (f == NULL)
        return fmi2Error;
    if (nCategories > 0 && categories == NULL)
        return fail(f, "fmi2SetDebugLogging: categories is NULL with nCategories = %zu",
                    nCategories);
    for (size_t i = 0; i < nCategories; i++) {
        size_t k = 0;
        if (categories[i] == NULL)
            return fail(f, "fmi2SetDebugLogging: category %zu is NULL", i);
        while (k < f->slave.n_categories && strcmp(f->slave.categories[k], categories[i]) != 0)
            k++;
        if (k == f->slave.n_categories)
            return fail(f, "fmi2SetDebugLogging: unknown log category '%.200s' (the "
                           "modelDescription.xml lists this FMU's LogCategories)", categories[i]);
    }
    if (nCategories > 0 && (copy = (char **)calloc(nCategories, sizeof *copy)) == NULL)
        return fail(f, "fmi2SetDebugLogging: out of memory");
    for (size_t i = 0; i < nCategories; i++)
        if ((copy[i] = strdup(categories[i])) == NULL) {
            for (size_t j = 0; j < i; j++)
                free(copy[j]);
            free(copy);
            return fail(f, "fmi2SetDebugLogging: out of memory");
        }
    for (size_t i = 0; i < f->n_enabled; i++)
        free(f->enabled[i]);
    free(f->enabled);
    f->enabled = copy;
    f->n_enabled = nCategories;
    f->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    ENTER(c, "fmi2SetupExperiment", M_INSTANTIATED);
    int has_stop = stopTimeDefined != fmi2False, has_tol = toleranceDefined != fmi2False;
    if (!isfinite(startTime))
        return fail(f, "fmi2SetupExperiment: startTime = %g is not finite", startTime);
    if (has_stop && !(isfinite(stopTime) && stopTime >= startTime))
        return fail(f, "fmi2SetupExperiment: stopTime = %.17g must be finite and >= startTime = "
                       "%.17g", stopTime, startTime);
    if (has_tol && !(isfinite(tolerance) && tolerance > 0.0))
        return fail(f, "fmi2SetupExperiment: tolerance = %g must be finite and > 0", tolerance);
    fmi2Status s = settle(f, slave_setup(f, &f->slave, front_log, startTime, has_stop, stopTime,
                                         has_tol, tolerance));
    if (s < fmi2Error)
        f->start = f->time = startTime;
    return s;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ENTER(c, "fmi2EnterInitializationMode", M_INSTANTIATED);
    fmi2Status s = settle(f, slave_call0(f, &f->slave, f->slave.m_enter, front_log,
                                         "fmi2EnterInitializationMode"));
    if (s < fmi2Error)
        f->mode = M_INIT;
    return s;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    ENTER(c, "fmi2ExitInitializationMode", M_INIT);
    fmi2Status s = settle(f, slave_call0(f, &f->slave, f->slave.m_exit, front_log,
                                         "fmi2ExitInitializationMode"));
    if (s < fmi2Error)
        f->mode = M_STEP;
    return s;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ENTER(c, "fmi2Terminate", M_STEP | M_FAILED);
    fmi2Status s = settle(f, slave_call0(f, &f->slave, f->slave.m_terminate, front_log,
                                         "fmi2Terminate"));
    if (s < fmi2Error)
        f->mode = M_TERMINATED;
    return s;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Front *f = instance(c);
    if (f == NULL)
        return fmi2Error;
    if (!slave_reset(f, &f->slave, &f->record, f->resources, f->name, f->visible, front_log)) {
        f->mode = M_ERROR;
        return fmi2Error;
    }
    f->mode = M_INSTANTIATED;
    f->start = f->time = 0.0;
    f->wants_to_terminate = 0;
    return fmi2OK;
}

/* -- values ---------------------------------------------------------------------------------- */

static const char *const TYPE_NAME[4] = {"Real", "Integer", "Boolean", "String"};

/* Check an fmi2Get/Set call's arrays and value references; 1 if the slave may be called. */
static int check_values(Front *f, const char *function, int kind, const fmi2ValueReference vr[],
                        size_t nvr, const void *value, int setting)
{
    const Slave *s = &f->slave;
    if (nvr == 0)
        return 1;
    if (vr == NULL || value == NULL) {
        fail(f, "%s: %s is NULL with nvr = %zu", function, vr == NULL ? "vr" : "value", nvr);
        return 0;
    }
    for (size_t i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= s->n_vars || s->kind[r] == VAR_NONE) {
            fail(f, "%s: no variable has value reference %u", function, r);
            return 0;
        }
        if (s->kind[r] != kind) {
            fail(f, "%s: %s (value reference %u) is of type %s, not %s", function,
                 s->names[r], r, TYPE_NAME[s->kind[r]], TYPE_NAME[kind]);
            return 0;
        }
        if (!setting)
            continue;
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
    return settle(f, slave_get(f, &f->slave, front_log, kind, vr, nvr, value,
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
    return settle(f, slave_set(f, &f->slave, front_log, kind, vr, nvr, value));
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

/* -- FMU states ------------------------------------------------------------------------------ */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ENTER(c, "fmi2GetFMUstate", M_ALL);
    if (FMUstate == NULL)
        return fail(f, "fmi2GetFMUstate: FMUstate is NULL");
    Box *b = NULL;
    if (*FMUstate != NULL && (b = state_arg(f, "fmi2GetFMUstate", *FMUstate)) == NULL)
        return fmi2Error;
    PyObject *state = slave_get_state(f, &f->slave, front_log);
    if (state == NULL)
        return settle(f, fmi2Error);
    if (b == NULL && (b = new_box(f)) == NULL) {
        slave_release(state);
        return fail(f, "fmi2GetFMUstate: out of memory");
    }
    clear_box(b);
    b->state = state;
    b->fields.mode = f->mode;
    b->fields.wants_to_terminate = f->wants_to_terminate;
    b->fields.time = f->time;
    b->fields.start = f->start;
    *FMUstate = b;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    ENTER(c, "fmi2SetFMUstate", M_ALL);
    Box *b = state_arg(f, "fmi2SetFMUstate", FMUstate);
    if (b == NULL)
        return fmi2Error;
    fmi2Status s = settle(f, slave_set_state(f, &f->slave, front_log, b->state));
    if (s < fmi2Error) {
        f->mode = b->fields.mode;
        f->wants_to_terminate = b->fields.wants_to_terminate;
        f->time = b->fields.time;
        f->start = b->fields.start;
    }
    return s;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ENTER(c, "fmi2FreeFMUstate", M_ALL);
    if (FMUstate == NULL)
        return fail(f, "fmi2FreeFMUstate: FMUstate is NULL");
    if (*FMUstate == NULL)
        return fmi2OK;
    Box *b = state_arg(f, "fmi2FreeFMUstate", *FMUstate);
    if (b == NULL)
        return fmi2Error;
    free_box(b);
    *FMUstate = NULL;
    return fmi2OK;
}

/* the box's serialised form (computed once) */
static fmi2Status serialised(Front *f, Box *b)
{
    if (b->bytes != NULL)
        return fmi2OK;
    char *payload = NULL;
    size_t n = 0;
    fmi2Status s = slave_state_bytes(f, &f->slave, front_log, b->state, &payload, &n);
    if (s >= fmi2Error)
        return settle(f, s);
    b->n_bytes = blob_size(n);
    b->bytes = (char *)malloc(b->n_bytes);
    if (b->bytes == NULL) {
        free(payload);
        return fail(f, "serialising the FMU state: out of memory");
    }
    blob_write(b->bytes, f->record.guid, &b->fields, payload, n);
    free(payload);
    return s;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    ENTER(c, "fmi2SerializedFMUstateSize", M_ALL);
    if (size == NULL)
        return fail(f, "fmi2SerializedFMUstateSize: size is NULL");
    Box *b = state_arg(f, "fmi2SerializedFMUstateSize", FMUstate);
    if (b == NULL)
        return fmi2Error;
    fmi2Status s = serialised(f, b);
    if (s < fmi2Error)
        *size = b->n_bytes;
    return s;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    ENTER(c, "fmi2SerializeFMUstate", M_ALL);
    Box *b = state_arg(f, "fmi2SerializeFMUstate", FMUstate);
    if (b == NULL)
        return fmi2Error;
    if (serializedState == NULL)
        return fail(f, "fmi2SerializeFMUstate: serializedState is NULL");
    fmi2Status s = serialised(f, b);
    if (s >= fmi2Error)
        return s;
    if (size < b->n_bytes)
        return fail(f, "fmi2SerializeFMUstate: the buffer has %zu bytes, the state needs %zu "
                       "(fmi2SerializedFMUstateSize)", size, b->n_bytes);
    memcpy(serializedState, b->bytes, b->n_bytes);
    return s;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    ENTER(c, "fmi2DeSerializeFMUstate", M_ALL);
    BlobFields fields;
    const char *payload;
    size_t n;
    char why[512];
    if (serializedState == NULL || FMUstate == NULL)
        return fail(f, "fmi2DeSerializeFMUstate: %s is NULL",
                    serializedState == NULL ? "serializedState" : "FMUstate");
    if (!blob_read(serializedState, size, f->record.guid, &fields, &payload, &n, why, sizeof why))
        return fail(f, "fmi2DeSerializeFMUstate: %s", why);
    if (!(fields.mode & M_ALL) || (fields.mode & (fields.mode - 1)) ||
        (fields.wants_to_terminate != 0 && fields.wants_to_terminate != 1) ||
        !isfinite(fields.time) || !isfinite(fields.start))
        return fail(f, "fmi2DeSerializeFMUstate: the state's fields are out of range (state "
                       "machine %d, time %g, start %g)", fields.mode, fields.time, fields.start);
    Box *b = *FMUstate != NULL ? find_box(*FMUstate) : NULL;
    PyObject *state = slave_state_from(f, &f->slave, front_log, payload, n);
    if (state == NULL)
        return settle(f, fmi2Error);
    if (b == NULL && (b = new_box(f)) == NULL) {
        slave_release(state);
        return fail(f, "fmi2DeSerializeFMUstate: out of memory");
    }
    clear_box(b);
    b->state = state;
    b->fields = fields;
    *FMUstate = b;
    return fmi2OK;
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
    if (!isfinite(t) || !(isfinite(h) && h > 0.0))
        return fail(f, "fmi2DoStep: currentCommunicationPoint = %.17g and communicationStepSize"
                       " = %.17g must be finite, the step size > 0", t, h);
    if (fabs(t - f->time) > 1e-9 * fmax(1.0, fabs(f->time)))
        return fail(f, "fmi2DoStep: currentCommunicationPoint = %.17g is not the point the FMU "
                       "reached, %.17g (a step starts where the last one ended, or where "
                       "fmi2SetFMUstate put the FMU)", t, f->time);
    fmi2Status s = settle(f, slave_do_step(f, &f->slave, front_log, t, h));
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
static Front *status_call(fmi2Component c, const char *function, const void *value)
{
    Front *f = enter(c, function, M_STATUS);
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
    Front *f = status_call(c, "fmi2GetRealStatus", value);
    if (f == NULL)
        return fmi2Error;
    if (s != fmi2LastSuccessfulTime)
        return fmi2Discard;
    *value = f->time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Front *f = status_call(c, "fmi2GetBooleanStatus", value);
    if (f == NULL)
        return fmi2Error;
    if (s != fmi2Terminated)
        return fmi2Discard;
    *value = f->wants_to_terminate ? fmi2True : fmi2False;
    return fmi2OK;
}
