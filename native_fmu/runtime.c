/*
 * runtime.c: the FMI 2.0 co-simulation functions of a native FMU, for the block whose glue
 * includes this file (see runtime.h for the block API and what the runtime checks).
 *
 * Extracted from the hand-written C chain plant (cplant_fmu/cchainplant.c), generic over the
 * block's variables (VARIABLES_INIT of its generated header) and memory (Memory).
 */

#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "crc32.h"
#include "runtime.h"

/* One model variable: an entry of VARIABLES_INIT (runtime.h). */
typedef struct {
    const char *name;
    int type, slot, causality, variability, initial;
    double start;
} Variable;

static const Variable VARIABLES[N_VR] = VARIABLES_INIT;

static const char *const CAUSALITY_NAMES[] = {"parameter", "calculated parameter", "input",
                                              "output", "local", "independent"};

/* The FMI 2.0 co-simulation states (section 4.2.4), as bits; the runtime never returns
 * fmi2Discard, so there is no "step failed" state. */
enum { MODE_INSTANTIATED = 1, MODE_INITIALIZATION = 2, MODE_STEPPING = 4, MODE_TERMINATED = 8,
       MODE_ERROR = 16 };
#define M_ALL (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEPPING | MODE_TERMINATED | MODE_ERROR)
#define M_GET (MODE_INITIALIZATION | MODE_STEPPING | MODE_TERMINATED | MODE_ERROR)
#define M_SET (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEPPING)

static const char *mode_name(int mode) {
    switch (mode) {
    case MODE_INSTANTIATED: return "before fmi2EnterInitializationMode";
    case MODE_INITIALIZATION: return "in initialization mode";
    case MODE_STEPPING: return "after fmi2ExitInitializationMode";
    case MODE_TERMINATED: return "after fmi2Terminate";
    default: return "after an error (only fmi2FreeInstance, fmi2Reset, fmi2SetFMUstate, the "
                    "getters and fmi2SetDebugLogging are allowed)";
    }
}

/* (the magic numbers are those of the first native FMU, CChainPlant, so that its serialised
 * states keep their format; the GUID in a state tells the FMUs apart) */
#define INSTANCE_MAGIC 0x43435049u /* "CCPI" */
struct Instance {
    unsigned int magic;     /* INSTANCE_MAGIC while alive */
    fmi2CallbackFunctions cb;
    char *name;
    fmi2Boolean logging_on;
    fmi2Boolean log_all;    /* category logAll (or no category given) */
    State s;
};

/* An FMU state: a copy of the State in a handle of this library.  Every live handle is in the
 * registry, so that a pointer that is none (another FMU's state, a freed one, garbage) is
 * refused without being dereferenced. */
typedef struct Handle {
    struct Handle *next;
    const Instance *owner;
    State s;
} Handle;

static pthread_mutex_t handles_lock = PTHREAD_MUTEX_INITIALIZER;
static Handle *handles;

/* Freed handles are kept for a while before their memory goes back to malloc, so that a host's
 * dangling pointer to a state it freed is not the address of a new one: it is refused as long
 * as fewer than QUARANTINE states were freed since. */
#define QUARANTINE 64
static Handle *quarantine[QUARANTINE];
static size_t quarantined;

/* Serialised state: magic "CCPS", version, the GUID (NUL-padded), the State's size, the State,
 * and a CRC-32 of everything before it (crc32.h); integers in the machine's order (a state is
 * for this build on this platform, as the GUID says). */
#define STATE_MAGIC 0x53504343u /* "CCPS" */
#define STATE_VERSION 3u
typedef struct {
    unsigned int magic, version;
    char guid[48];
    unsigned long long size;
} StateHeader;
#define BLOB_SIZE (sizeof(StateHeader) + sizeof(State) + sizeof(uint32_t))

static const char *const LOG_CATEGORIES[] = {"logStatusWarning", "logStatusDiscard",
                                             "logStatusError", "logStatusFatal", "logAll"};

/* ------------------------------------------------------------------------------------------ */
/* logging                                                                                     */

static void vlog(const Instance *c, fmi2Status status, const char *category, const char *fmt,
                 va_list ap) {
    char raw[1024], esc[2048];
    size_t i, j;
    if (c == NULL || c->cb.logger == NULL)
        return;
    /* warnings and errors are always reported; other messages only with logging on */
    if (status < fmi2Warning && !c->logging_on)
        return;
    vsnprintf(raw, sizeof raw, fmt, ap);
    /* the logger treats the message as a printf format: escape '%' */
    for (i = 0, j = 0; raw[i] != '\0' && j + 2 < sizeof esc; i++) {
        esc[j++] = raw[i];
        if (raw[i] == '%')
            esc[j++] = '%';
    }
    esc[j] = '\0';
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, esc);
}

static void log_debug(const Instance *c, const char *fmt, ...) {
    va_list ap;
    if (!c->log_all)
        return;
    va_start(ap, fmt);
    vlog(c, fmi2OK, "logAll", fmt, ap);
    va_end(ap);
}

static void log_warning(const Instance *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi2Warning, "logStatusWarning", fmt, ap);
    va_end(ap);
}

static void log_error(const Instance *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
}

/* log an Error; the instance is then in the error state (FMI 2.0: it cannot continue) */
static fmi2Status fail(Instance *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
    c->s.mode = MODE_ERROR;
    return fmi2Error;
}

static Instance *instance(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    return c != NULL && c->magic == INSTANCE_MAGIC ? c : NULL;
}

/* the instance, if the call is allowed in its state; else NULL (logged, error state) */
static Instance *enter(fmi2Component comp, const char *function, int modes) {
    Instance *c = instance(comp);
    if (c == NULL)
        return NULL;
    if (!(modes & c->s.mode)) {
        fail(c, "%s is not allowed %s", function, mode_name(c->s.mode));
        return NULL;
    }
    return c;
}

#define ENTER(comp, name, modes)                                                               \
    Instance *c = enter(comp, name, modes);                                                    \
    if (c == NULL)                                                                             \
        return fmi2Error

static const char *variable_name(int vr) { return VARIABLES[vr].name; }

static int initialised(const State *s) {
    return (s->mode & (MODE_STEPPING | MODE_TERMINATED)) != 0;
}

/* the state of a new (or reset) instance: the variables' start values, the memory zero */
static void set_defaults(State *s) {
    int vr;
    memset(s, 0, sizeof *s);
    for (vr = 0; vr < N_VR; vr++)
        if (VARIABLES[vr].type == T_REAL)
            s->real[VARIABLES[vr].slot] = VARIABLES[vr].start;
        else
            s->integer[VARIABLES[vr].slot] = (int)VARIABLES[vr].start;
    s->mode = MODE_INSTANTIATED;
}


/* ------------------------------------------------------------------------------------------ */
/* FMI 2.0 common functions                                                                    */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    size_t i, k;
    int all = nCategories == 0;
    ENTER(comp, "fmi2SetDebugLogging", M_ALL);
    if (nCategories > 0 && categories == NULL)
        return fail(c, "fmi2SetDebugLogging: categories is NULL with nCategories = %zu",
                    nCategories);
    for (i = 0; i < nCategories; i++) {
        if (categories[i] == NULL)
            return fail(c, "fmi2SetDebugLogging: category %zu is NULL", i);
        for (k = 0; k < sizeof LOG_CATEGORIES / sizeof *LOG_CATEGORIES; k++)
            if (strcmp(categories[i], LOG_CATEGORIES[k]) == 0)
                break;
        if (k == sizeof LOG_CATEGORIES / sizeof *LOG_CATEGORIES)
            return fail(c, "fmi2SetDebugLogging: unknown log category '%.200s' (the "
                        "modelDescription.xml lists this FMU's LogCategories)", categories[i]);
        if (strcmp(categories[i], "logAll") == 0)
            all = 1;
    }
    c->logging_on = loggingOn != fmi2False;
    c->log_all = c->logging_on && all;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Instance *c;
    const char *problem = NULL;
    char buf[300];
    (void)fmuResourceLocation; /* the native FMUs have no resources */
    (void)visible;
    if (functions == NULL)
        return NULL; /* nowhere to say why */
    if (instanceName == NULL || instanceName[0] == '\0')
        problem = "fmi2Instantiate: instanceName is NULL or empty (FMI 2.0 requires a "
                  "non-empty name)";
    else if (fmuType != fmi2CoSimulation)
        problem = "fmi2Instantiate: fmuType is not fmi2CoSimulation: this FMU implements "
                  "co-simulation only";
    else if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        snprintf(buf, sizeof buf, "fmi2Instantiate: wrong GUID %.100s, expected %s",
                 fmuGUID ? fmuGUID : "(NULL)", MODEL_GUID);
        problem = buf;
    }
    if (problem != NULL) {
        if (functions->logger != NULL)
            functions->logger(functions->componentEnvironment,
                              instanceName ? instanceName : "", fmi2Error, "logStatusError",
                              "%s", problem);
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof *c);
    if (c == NULL)
        return NULL;
    c->name = (char *)malloc(strlen(instanceName) + 1);
    if (c->name == NULL) {
        free(c);
        return NULL;
    }
    strcpy(c->name, instanceName);
    c->magic = INSTANCE_MAGIC;
    c->cb = *functions;
    c->logging_on = loggingOn != fmi2False;
    c->log_all = c->logging_on;
    set_defaults(&c->s);
    log_debug(c, "fmi2Instantiate: %s (guid %s)", MODEL_IDENTIFIER, MODEL_GUID);
    return c;
}

static void free_handles_of(const Instance *c);

void fmi2FreeInstance(fmi2Component comp) {
    Instance *c = instance(comp);
    if (c == NULL)
        return;
    free_handles_of(c);
    c->magic = 0;
    free(c->name);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
    ENTER(comp, "fmi2SetupExperiment", MODE_INSTANTIATED);
    if (!isfinite(startTime))
        return fail(c, "fmi2SetupExperiment: startTime = %g is not finite", startTime);
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        return fail(c, "fmi2SetupExperiment: stopTime = %.17g must be finite and >= startTime "
                    "= %.17g", stopTime, startTime);
    if (toleranceDefined && !(isfinite(tolerance) && tolerance > 0.0))
        return fail(c, "fmi2SetupExperiment: tolerance = %g must be finite and > 0", tolerance);
    c->s.start_time = startTime;
    c->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    ENTER(comp, "fmi2EnterInitializationMode", MODE_INSTANTIATED);
    c->s.mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    ENTER(comp, "fmi2ExitInitializationMode", MODE_INITIALIZATION);
    if (block_validate(c, &c->s) > 0) {
        c->s.mode = MODE_ERROR;
        return fmi2Error;
    }
    c->s.time = c->s.start_time;
    block_initialize(&c->s);
    c->s.mode = MODE_STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    ENTER(comp, "fmi2Terminate", MODE_STEPPING);
    c->s.mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    ENTER(comp, "fmi2Reset", M_ALL);
    set_defaults(&c->s);
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* getting and setting values                                                                  */

static int is_integer_vr(fmi2ValueReference vr) {
    return vr < N_VR && VARIABLES[vr].type == T_INTEGER;
}

static int is_real_vr(fmi2ValueReference vr) { return vr < N_VR && VARIABLES[vr].type == T_REAL; }

/* the arrays of an fmi2Get/Set call: 1 if usable (nvr = 0 needs none) */
static int arrays(Instance *c, const char *function, const void *vr, size_t nvr,
                  const void *value) {
    if (nvr == 0 || (vr != NULL && value != NULL))
        return 1;
    fail(c, "%s: %s is NULL with nvr = %zu", function, vr == NULL ? "vr" : "value", nvr);
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    size_t i;
    ENTER(comp, "fmi2GetReal", M_GET);
    if (!arrays(c, "fmi2GetReal", vr, nvr, value))
        return fmi2Error;
    if (c->s.mode == MODE_INITIALIZATION)
        block_initial_outputs(&c->s);
    for (i = 0; i < nvr; i++) {
        if (!is_real_vr(vr[i]))
            return fail(c, "fmi2GetReal: no Real variable has value reference %u", vr[i]);
        value[i] = c->s.real[vr[i]];
        if (c->s.mode == MODE_STEPPING && !isfinite(value[i]))
            return fail(c, "fmi2GetReal: %s %s is %g at t = %g: not finite, the simulation "
                        "diverged", CAUSALITY_NAMES[VARIABLES[vr[i]].causality],
                        VARIABLES[vr[i]].name, value[i], c->s.time);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    size_t i;
    ENTER(comp, "fmi2GetInteger", M_GET);
    if (!arrays(c, "fmi2GetInteger", vr, nvr, value))
        return fmi2Error;
    if (c->s.mode == MODE_INITIALIZATION)
        block_initial_outputs(&c->s);
    for (i = 0; i < nvr; i++) {
        if (!is_integer_vr(vr[i]))
            return fail(c, "fmi2GetInteger: no Integer variable has value reference %u", vr[i]);
        value[i] = c->s.integer[VARIABLES[vr[i]].slot];
    }
    return fmi2OK;
}

static fmi2Status no_variables(fmi2Component comp, const char *function, int modes, size_t nvr,
                               const char *type) {
    ENTER(comp, function, modes);
    if (nvr > 0)
        return fail(c, "%s: the model has no %s variables", function, type);
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return no_variables(comp, "fmi2GetBoolean", M_GET, nvr, "Boolean");
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)vr;
    (void)value;
    return no_variables(comp, "fmi2GetString", M_GET, nvr, "String");
}

/* The modes in which a variable may be set (FMI 2.0 section 2.2.7 with section 4.2.4's
 * footnotes): a constant never; before fmi2EnterInitializationMode a start value (initial
 * exact or approx) or an input; in initialisation mode initial exact or an input; while
 * stepping an input or a tunable parameter. */
static int set_modes(const Variable *v) {
    int modes = 0;
    if (v->variability == V_CONSTANT)
        return 0;
    if (v->initial == I_EXACT || v->initial == I_APPROX || v->causality == C_INPUT)
        modes |= MODE_INSTANTIATED;
    if (v->initial == I_EXACT || v->causality == C_INPUT)
        modes |= MODE_INITIALIZATION;
    if (v->causality == C_INPUT || (v->causality == C_PARAMETER && v->variability == V_TUNABLE))
        modes |= MODE_STEPPING;
    return modes;
}

/* May the variable be set now (set_modes), to this value (an input must be finite)?  1 if so,
 * else 0 (logged, error state). */
static int settable(Instance *c, const char *function, fmi2ValueReference vr, double value) {
    const Variable *v = &VARIABLES[vr];
    int modes = set_modes(v);
    if (!(modes & c->s.mode)) {
        fail(c, "%s: %s %s (value reference %u) cannot be set %s (%s)", function,
             CAUSALITY_NAMES[v->causality], v->name, vr, mode_name(c->s.mode),
             modes == 0 ? "it is computed by the FMU or a constant"
             : modes & MODE_INITIALIZATION ? "before fmi2ExitInitializationMode only"
                                           : "before fmi2EnterInitializationMode only");
        return 0;
    }
    if (v->causality == C_INPUT && !isfinite(value)) {
        fail(c, "%s: input %s is not finite: %g", function, v->name, value);
        return 0;
    }
    return 1;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    size_t i;
    ENTER(comp, "fmi2SetReal", M_SET);
    if (!arrays(c, "fmi2SetReal", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (!is_real_vr(vr[i]))
            return fail(c, "fmi2SetReal: no Real variable has value reference %u", vr[i]);
        if (!settable(c, "fmi2SetReal", vr[i], value[i]))
            return fmi2Error;
        c->s.real[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    size_t i;
    ENTER(comp, "fmi2SetInteger", M_SET);
    if (!arrays(c, "fmi2SetInteger", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (!is_integer_vr(vr[i]))
            return fail(c, "fmi2SetInteger: no Integer variable has value reference %u", vr[i]);
        if (!settable(c, "fmi2SetInteger", vr[i], (double)value[i]))
            return fmi2Error;
        c->s.integer[VARIABLES[vr[i]].slot] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return no_variables(comp, "fmi2SetBoolean", M_SET, nvr, "Boolean");
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)vr;
    (void)value;
    return no_variables(comp, "fmi2SetString", M_SET, nvr, "String");
}

/* ------------------------------------------------------------------------------------------ */
/* FMU states                                                                                  */

static Handle *find_handle(const void *p) {
    Handle *h;
    pthread_mutex_lock(&handles_lock);
    for (h = handles; h != NULL && (const void *)h != p; h = h->next)
        ;
    pthread_mutex_unlock(&handles_lock);
    return h;
}

static Handle *new_handle(const Instance *owner) {
    Handle *h = (Handle *)calloc(1, sizeof *h);
    if (h == NULL)
        return NULL;
    h->owner = owner;
    pthread_mutex_lock(&handles_lock);
    h->next = handles;
    handles = h;
    pthread_mutex_unlock(&handles_lock);
    return h;
}

static void free_handle(Handle *h) {
    Handle **p, *oldest;
    pthread_mutex_lock(&handles_lock);
    for (p = &handles; *p != NULL; p = &(*p)->next)
        if (*p == h) {
            *p = h->next;
            break;
        }
    oldest = quarantine[quarantined % QUARANTINE];
    quarantine[quarantined++ % QUARANTINE] = h;
    pthread_mutex_unlock(&handles_lock);
    free(oldest);
}

static void free_handles_of(const Instance *c) {
    for (;;) {
        Handle *h;
        pthread_mutex_lock(&handles_lock);
        for (h = handles; h != NULL && h->owner != c; h = h->next)
            ;
        pthread_mutex_unlock(&handles_lock);
        if (h == NULL)
            return;
        free_handle(h);
    }
}

/* the state handle p, or NULL (logged, error state) */
static Handle *handle_arg(Instance *c, const char *function, const void *p) {
    Handle *h = p ? find_handle(p) : NULL;
    if (h == NULL)
        fail(c, "%s: %s is not an FMU state of this FMU (not returned by fmi2GetFMUstate or "
             "fmi2DeSerializeFMUstate of %s, or already freed)", function,
             p ? "the state" : "FMUstate NULL", MODEL_IDENTIFIER);
    return h;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    Handle *h = NULL;
    ENTER(comp, "fmi2GetFMUstate", M_ALL);
    if (FMUstate == NULL)
        return fail(c, "fmi2GetFMUstate: FMUstate is NULL");
    if (*FMUstate != NULL && (h = handle_arg(c, "fmi2GetFMUstate", *FMUstate)) == NULL)
        return fmi2Error;
    if (h == NULL && (h = new_handle(c)) == NULL)
        return fail(c, "fmi2GetFMUstate: out of memory");
    h->s = c->s;
    *FMUstate = h;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate) {
    Handle *h;
    ENTER(comp, "fmi2SetFMUstate", M_ALL);
    if ((h = handle_arg(c, "fmi2SetFMUstate", FMUstate)) == NULL)
        return fmi2Error;
    c->s = h->s;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    Handle *h;
    ENTER(comp, "fmi2FreeFMUstate", M_ALL);
    if (FMUstate == NULL)
        return fail(c, "fmi2FreeFMUstate: FMUstate is NULL");
    if (*FMUstate == NULL)
        return fmi2OK;
    if ((h = handle_arg(c, "fmi2FreeFMUstate", *FMUstate)) == NULL)
        return fmi2Error;
    free_handle(h);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size) {
    ENTER(comp, "fmi2SerializedFMUstateSize", M_ALL);
    if (handle_arg(c, "fmi2SerializedFMUstateSize", FMUstate) == NULL)
        return fmi2Error;
    if (size == NULL)
        return fail(c, "fmi2SerializedFMUstateSize: size is NULL");
    *size = BLOB_SIZE;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    StateHeader header;
    Handle *h;
    uint32_t crc;
    ENTER(comp, "fmi2SerializeFMUstate", M_ALL);
    if ((h = handle_arg(c, "fmi2SerializeFMUstate", FMUstate)) == NULL)
        return fmi2Error;
    if (serializedState == NULL)
        return fail(c, "fmi2SerializeFMUstate: serializedState is NULL");
    if (size < BLOB_SIZE)
        return fail(c, "fmi2SerializeFMUstate: the buffer has %zu bytes, the state needs %zu "
                    "(fmi2SerializedFMUstateSize)", size, BLOB_SIZE);
    memset(&header, 0, sizeof header);
    header.magic = STATE_MAGIC;
    header.version = STATE_VERSION;
    strncpy(header.guid, MODEL_GUID, sizeof header.guid - 1);
    header.size = sizeof(State);
    memcpy(serializedState, &header, sizeof header);
    memcpy(serializedState + sizeof header, &h->s, sizeof(State));
    crc = crc32_of(serializedState, sizeof header + sizeof(State));
    memcpy(serializedState + sizeof header + sizeof(State), &crc, sizeof crc);
    return fmi2OK;
}

/* the range checks of a deserialised state (the mode, the times, the inputs finite, for an
 * initialised state valid parameters, then the block's memory); 1 if it is one this FMU can be
 * in */
static int valid_state(const Instance *c, const State *s) {
    int vr, ok = s->mode == MODE_INSTANTIATED || s->mode == MODE_INITIALIZATION ||
                 s->mode == MODE_STEPPING || s->mode == MODE_TERMINATED || s->mode == MODE_ERROR;
    ok = ok && isfinite(s->start_time) && isfinite(s->time);
    for (vr = 0; ok && vr < N_VR; vr++)
        if (VARIABLES[vr].causality == C_INPUT && VARIABLES[vr].type == T_REAL)
            ok = isfinite(s->real[vr]);
    if (ok && initialised(s))
        ok = block_validate(c, s) == 0;
    return ok && block_valid_state(s);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    StateHeader header;
    State s;
    uint32_t crc;
    Handle *h;
    char guid[sizeof header.guid];
    ENTER(comp, "fmi2DeSerializeFMUstate", M_ALL);
    if (serializedState == NULL || FMUstate == NULL)
        return fail(c, "fmi2DeSerializeFMUstate: %s is NULL",
                    serializedState == NULL ? "serializedState" : "FMUstate");
    if (size != BLOB_SIZE)
        return fail(c, "fmi2DeSerializeFMUstate: %zu bytes, a serialised state of this FMU has "
                    "%zu", size, BLOB_SIZE);
    memcpy(&header, serializedState, sizeof header);
    memcpy(&s, serializedState + sizeof header, sizeof s);
    memcpy(&crc, serializedState + sizeof header + sizeof s, sizeof crc);
    memset(guid, 0, sizeof guid);
    strncpy(guid, MODEL_GUID, sizeof guid - 1);
    if (header.magic != STATE_MAGIC || header.version != STATE_VERSION ||
        header.size != sizeof(State) || memcmp(header.guid, guid, sizeof guid) != 0)
        return fail(c, "fmi2DeSerializeFMUstate: not a state serialised by this build of %s",
                    MODEL_IDENTIFIER);
    if (crc != crc32_of(serializedState, sizeof header + sizeof s))
        return fail(c, "fmi2DeSerializeFMUstate: a state whose checksum does not match "
                    "(corrupted)");
    if (!valid_state(c, &s))
        return fail(c, "fmi2DeSerializeFMUstate: the state's values are out of range");
    h = *FMUstate != NULL ? find_handle(*FMUstate) : NULL;
    if (h == NULL && (h = new_handle(c)) == NULL)
        return fail(c, "fmi2DeSerializeFMUstate: out of memory");
    h->s = s;
    *FMUstate = h;
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* not provided (the capability flags say so)                                                  */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    ENTER(comp, "fmi2GetDirectionalDerivative", M_ALL);
    return fail(c, "fmi2GetDirectionalDerivative: not provided "
                "(providesDirectionalDerivative=\"false\")");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    ENTER(comp, "fmi2SetRealInputDerivatives", M_ALL);
    return fail(c, "fmi2SetRealInputDerivatives: not provided (canInterpolateInputs=\"false\")");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    ENTER(comp, "fmi2GetRealOutputDerivatives", M_ALL);
    return fail(c, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder=\"0\")");
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    ENTER(comp, "fmi2CancelStep", M_ALL);
    return fail(c, "fmi2CancelStep: no step is in progress (fmi2DoStep is synchronous)");
}

/* ------------------------------------------------------------------------------------------ */
/* co-simulation                                                                               */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    const double t = currentCommunicationPoint, h = communicationStepSize;
    int stepped;
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(comp, "fmi2DoStep", MODE_STEPPING);
    if (!isfinite(t) || !(isfinite(h) && h > 0.0))
        return fail(c, "fmi2DoStep: currentCommunicationPoint = %.17g and communicationStepSize "
                    "= %.17g must be finite, the step size > 0", t, h);
    if (fabs(t - c->s.time) > 1e-9 * fmax(1.0, fabs(c->s.time)))
        return fail(c, "fmi2DoStep: currentCommunicationPoint = %.17g is not the point the FMU "
                    "reached, %.17g (a step starts where the last one ended, or where "
                    "fmi2SetFMUstate put the FMU)", t, c->s.time);
    stepped = block_step(c, &c->s, t, h);
    if (stepped < 0) {
        c->s.mode = MODE_ERROR;
        return fmi2Error;
    }
    c->s.time = t + h;
    return stepped > 0 ? fmi2Warning : fmi2OK;
}

static fmi2Status status_call(fmi2Component comp, const char *function, const void *value) {
    ENTER(comp, function, MODE_STEPPING | MODE_TERMINATED);
    if (value == NULL)
        return fail(c, "%s: value is NULL", function);
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    fmi2Status st = status_call(comp, "fmi2GetStatus", value);
    (void)s;
    return st == fmi2OK ? fmi2Discard : st; /* no asynchronous steps */
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    fmi2Status st = status_call(comp, "fmi2GetRealStatus", value);
    if (st != fmi2OK)
        return st;
    if (s != fmi2LastSuccessfulTime)
        return fmi2Discard;
    *value = ((Instance *)comp)->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    fmi2Status st = status_call(comp, "fmi2GetIntegerStatus", value);
    (void)s;
    return st == fmi2OK ? fmi2Discard : st;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    fmi2Status st = status_call(comp, "fmi2GetBooleanStatus", value);
    if (st != fmi2OK)
        return st;
    if (s != fmi2Terminated)
        return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    fmi2Status st = status_call(comp, "fmi2GetStringStatus", value);
    (void)s;
    return st == fmi2OK ? fmi2Discard : st;
}
