/*
 * CChainPlant: the integrator-chain plant of Sec. 4.1 as a native FMI 2.0 co-simulation FMU.
 *
 *     x1' = x2, ..., x_(n-1)' = x_n,  x_n' = b u + d(t),   n = 1..5
 *     d(t) = const + A_s sin(w_s t + phi_s) + A_c cos(w_c t + phi_c) + A_p [t_p <= t < t_p + w_p]
 *
 * optionally with an unmatched disturbance d_u(t) (a constant, a sine and a pulse) added to one
 * upper equation x_i' = x_(i+1) + d_u(t) (i = du_eq, 1 <= i < n; 0 = off) and a state jump
 * x <- x + kick at the start of the step from the first communication point t_k >= kick_time
 * (t_k >= kick_time - h/2).
 *
 * A C port of gptc/chain.py, gptc/disturbance.py and plant_fmu/gptc_chain_plant.py (the Python
 * FMU ChainPlant): the same model variables and value references, the same numerics in the same
 * floating-point operation order (classical RK4 with `substeps` sub-steps per communication step,
 * u held, d evaluated at the RK4 stage times), so the two FMUs agree bit for bit when compiled
 * without floating-point contraction (-ffp-contract=off) and linked against the same libm.
 *
 * Semantics (as the Python FMU):
 * - parameters (variability fixed) may be set after fmi2Instantiate and in initialisation mode;
 *   they are validated at fmi2ExitInitializationMode (n in 1..5, b finite and non-zero,
 *   substeps in 1..10000, du_eq in 0..n-1, the disturbance parameters, x_i_0 and kick_x_i
 *   (i <= n) and kick_time finite, d_pulse_width >= 0, du_pulse_width >= 0); a violation is
 *   logged (status Error, naming the parameter) and returns fmi2Error;
 * - the input u is sampled at the start of fmi2DoStep and held over the step; fmi2SetReal
 *   refuses a non-finite u (logged, fmi2Error);
 * - the outputs x1..xn and d are published at fmi2ExitInitializationMode (d at the start time
 *   of fmi2SetupExperiment) and after every fmi2DoStep (d at the end of the step); read in
 *   initialisation mode they report what the parameters set so far give (x_i = x_i_0, d at the
 *   start time; some hosts copy their connections only there); they never change on an input,
 *   hence dependencies="" in <ModelStructure>.  Outputs x_i with i > n
 *   keep their start values (2, 1, 0, 0, 0), exactly as the Python FMU does;
 * - every call is checked as the Python FMUs' front library checks it (fmu_front/fmi2_front.c):
 *   the FMI 2.0 state machine (a call its state does not allow, like any error, leaves the
 *   instance in the error state), NULL arrays, value references, variables that cannot be set
 *   in the current state, step sizes, a communication point other than the one reached,
 *   unknown log categories; a misuse returns fmi2Error with one logged message;
 * - fmi2GetFMUstate / fmi2SetFMUstate / fmi2FreeFMUstate and (de)serialisation capture the
 *   complete instance state (variable values, chain state, time, mode, jump done).  States are
 *   handles kept in a registry (a pointer that is none is refused, never dereferenced); a
 *   serialised state carries magic, version, the GUID, the size and a CRC-32 (crc32.h) and is
 *   range-checked (modes, and for an initialised state the parameter checks above and finite
 *   states) before it is accepted.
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

#define MODEL_IDENTIFIER "CChainPlant"
#define MODEL_GUID "{f853f844-aad1-4c7d-8882-356d5f3c7c7d}"
#define N_MAX 5
#define SUBSTEPS_MAX 10000 /* RK4 sub-steps per communication step, at most */

/* Value references (identical to fmus/ChainPlant.fmu).  Integers: n, substeps, du_eq; every
 * other reference below N_VR is a Real. */
enum {
    VR_N = 0, VR_B = 1, VR_SUBSTEPS = 2,
    VR_X1_0 = 3, /* .. VR_X5_0 = 7 */
    VR_D_CONST = 8, VR_D_SIN_AMP = 9, VR_D_SIN_FREQ = 10, VR_D_SIN_PHASE = 11,
    VR_D_COS_AMP = 12, VR_D_COS_FREQ = 13, VR_D_COS_PHASE = 14,
    VR_D_PULSE_AMP = 15, VR_D_PULSE_START = 16, VR_D_PULSE_WIDTH = 17,
    VR_DU_EQ = 18,
    VR_DU_CONST = 19, VR_DU_SIN_AMP = 20, VR_DU_SIN_FREQ = 21,
    VR_DU_PULSE_AMP = 22, VR_DU_PULSE_START = 23, VR_DU_PULSE_WIDTH = 24,
    VR_KICK_TIME = 25,
    VR_KICK_X1 = 26, /* .. VR_KICK_X5 = 30 */
    VR_U = 31,
    VR_X1 = 32, /* .. VR_X5 = 36 */
    VR_D = 37,
    N_VR = 38
};

static const char *const VAR_NAMES[N_VR] = {
    "n", "b", "substeps", "x1_0", "x2_0", "x3_0", "x4_0", "x5_0",
    "d_const", "d_sin_amp", "d_sin_freq", "d_sin_phase", "d_cos_amp", "d_cos_freq",
    "d_cos_phase", "d_pulse_amp", "d_pulse_start", "d_pulse_width",
    "du_eq", "du_const", "du_sin_amp", "du_sin_freq", "du_pulse_amp", "du_pulse_start",
    "du_pulse_width", "kick_time", "kick_x1", "kick_x2", "kick_x3", "kick_x4", "kick_x5",
    "u", "x1", "x2", "x3", "x4", "x5", "d"};

/* Start values of the Reals, indexed by value reference (the Integers' entries are unused). */
static const double REAL_START[N_VR] = {
    0.0, 100.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0,         /* n b substeps x1_0..x5_0 */
    0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, /* d_* */
    0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0,                /* du_eq du_* */
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0,                     /* kick_time kick_x1..5 */
    0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0};               /* u x1..x5 d */
#define N_START 3
#define SUBSTEPS_START 10
#define DU_EQ_START 0

/* The ten coefficients of a disturbance, in the order of gptc.disturbance.Disturbance (and of
 * the value references d_const .. d_pulse_width). */
enum { D_CONST, D_SIN_AMP, D_SIN_FREQ, D_SIN_PHASE, D_COS_AMP, D_COS_FREQ, D_COS_PHASE,
       D_PULSE_AMP, D_PULSE_START, D_PULSE_WIDTH, N_D };

/* The FMI 2.0 co-simulation states (section 4.2.4), as bits; the C plant never returns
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

/* Everything an FMU state holds: plain data, so a state is a copy of this struct. */
typedef struct {
    double real[N_VR];      /* Real variables by value reference */
    int n, substeps, du_eq; /* the Integer parameters */
    double du[N_D];         /* the unmatched disturbance d_u as a Disturbance (from du_*) */
    int kicked;             /* the state jump is done (or there is none) */
    double x[N_MAX];        /* chain state (first n used) */
    double start_time;      /* from fmi2SetupExperiment */
    double time;            /* last communication point reached */
    int mode;
} State;

#define INSTANCE_MAGIC 0x43435049u /* "CCPI" */
typedef struct {
    unsigned int magic;     /* INSTANCE_MAGIC while alive */
    fmi2CallbackFunctions cb;
    char *name;
    fmi2Boolean logging_on;
    fmi2Boolean log_all;    /* category logAll (or no category given) */
    State s;
} Instance;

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
    /* errors are always reported; other messages only with logging on */
    if (status < fmi2Error && !c->logging_on)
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

/* ------------------------------------------------------------------------------------------ */
/* the model: gptc/disturbance.py and gptc/chain.py                                            */

/* Disturbance.__call__ */
static double disturbance(const double p[N_D], double t) {
    double d = p[D_CONST];
    if (p[D_SIN_AMP] != 0.0)
        d += p[D_SIN_AMP] * sin(p[D_SIN_FREQ] * t + p[D_SIN_PHASE]);
    if (p[D_COS_AMP] != 0.0)
        d += p[D_COS_AMP] * cos(p[D_COS_FREQ] * t + p[D_COS_PHASE]);
    if (p[D_PULSE_AMP] != 0.0 && p[D_PULSE_START] <= t && t < p[D_PULSE_START] + p[D_PULSE_WIDTH])
        d += p[D_PULSE_AMP];
    return d;
}

static double matched(const State *s, double t) { return disturbance(&s->real[VR_D_CONST], t); }

/* right-hand side ChainPlant._f: (x2, ..., xn, b u + d(t)), plus d_u(t) in equation du_eq */
static void rhs(const State *s, double t, const double *x, double bu, double *k) {
    int i, n = s->n;
    for (i = 0; i + 1 < n; i++)
        k[i] = x[i + 1];
    k[n - 1] = bu + matched(s, t);
    if (s->du_eq)
        k[s->du_eq - 1] += disturbance(s->du, t);
}

/* Advance the chain from t to t + h with u held (classical RK4, `substeps` sub-steps), with the
 * operations of ChainPlant.step in gptc/chain.py in the same order. */
static void chain_step(State *s, double t, double h, double u) {
    const int n = s->n;
    const double bu = s->real[VR_B] * u;
    const double dt = h / s->substeps;
    double k1[N_MAX], k2[N_MAX], k3[N_MAX], k4[N_MAX], y[N_MAX];
    int k, i;
    for (k = 0; k < s->substeps; k++) {
        const double tk = t + (double)k * dt;
        rhs(s, tk, s->x, bu, k1);
        for (i = 0; i < n; i++)
            y[i] = s->x[i] + dt / 2 * k1[i];
        rhs(s, tk + dt / 2, y, bu, k2);
        for (i = 0; i < n; i++)
            y[i] = s->x[i] + dt / 2 * k2[i];
        rhs(s, tk + dt / 2, y, bu, k3);
        for (i = 0; i < n; i++)
            y[i] = s->x[i] + dt * k3[i];
        rhs(s, tk + dt, y, bu, k4);
        for (i = 0; i < n; i++)
            s->x[i] = s->x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
}

/* outputs at time t: x1..xn (x_i for i > n keep their values) and d(t) */
static void publish(State *s, double t) {
    int i;
    for (i = 0; i < s->n; i++)
        s->real[VR_X1 + i] = s->x[i];
    s->real[VR_D] = matched(s, t);
}

/* outputs read in initialisation mode: x_i = x_i_0 (i <= n, when n is valid) and d(start) */
static void initial_outputs(State *s) {
    int i;
    if (s->n < 1 || s->n > N_MAX)
        return;
    for (i = 0; i < s->n; i++)
        s->real[VR_X1 + i] = s->real[VR_X1_0 + i];
    s->real[VR_D] = matched(s, s->start_time);
}

/* Parameter checks of plant_fmu/gptc_chain_plant.py, gptc/disturbance.py and gptc/chain.py;
 * logs one line per problem, returns the number of problems. */
static int validate(const Instance *c, const State *s) {
    int problems = 0, vr, i;
    if (s->n < 1 || s->n > N_MAX) {
        log_error(c, "ValueError: parameter n must lie in 1..%d, got %d", N_MAX, s->n);
        problems++;
    }
    for (vr = VR_D_CONST; vr <= VR_D_PULSE_WIDTH; vr++)
        if (!isfinite(s->real[vr])) {
            log_error(c, "ValueError: disturbance parameter %s must be a finite number, got %g",
                      VAR_NAMES[vr], s->real[vr]);
            problems++;
        }
    if (s->real[VR_D_PULSE_WIDTH] < 0.0) {
        log_error(c, "ValueError: disturbance parameter d_pulse_width must be >= 0, got %.17g",
                  s->real[VR_D_PULSE_WIDTH]);
        problems++;
    }
    for (vr = VR_DU_CONST; vr <= VR_DU_PULSE_WIDTH; vr++)
        if (!isfinite(s->real[vr])) {
            log_error(c, "ValueError: unmatched disturbance parameter %s must be a finite "
                      "number, got %g", VAR_NAMES[vr], s->real[vr]);
            problems++;
        }
    if (s->real[VR_DU_PULSE_WIDTH] < 0.0) {
        log_error(c, "ValueError: unmatched disturbance parameter du_pulse_width must be >= 0, "
                  "got %.17g", s->real[VR_DU_PULSE_WIDTH]);
        problems++;
    }
    if (!isfinite(s->real[VR_B]) || s->real[VR_B] == 0.0) {
        log_error(c, "ValueError: parameter b must be a finite non-zero number, got %.17g",
                  s->real[VR_B]);
        problems++;
    }
    if (s->substeps < 1 || s->substeps > SUBSTEPS_MAX) {
        log_error(c, "ValueError: parameter substeps must be an integer in 1..%d, got %d",
                  SUBSTEPS_MAX, s->substeps);
        problems++;
    }
    for (i = 0; i < s->n && i < N_MAX; i++)
        if (!isfinite(s->real[VR_X1_0 + i])) {
            log_error(c, "ValueError: parameter x%d_0 must be finite, got %g", i + 1,
                      s->real[VR_X1_0 + i]);
            problems++;
        }
    if (s->n >= 1 && s->n <= N_MAX && (s->du_eq < 0 || s->du_eq >= s->n)) {
        log_error(c, "ValueError: parameter du_eq must be 0 (off) or an equation 1..%d, got %d",
                  s->n - 1, s->du_eq);
        problems++;
    }
    /* (the Python plant does not check these: a NaN there gives NaN states or no jump) */
    if (!isfinite(s->real[VR_KICK_TIME])) {
        log_error(c, "ValueError: parameter kick_time must be finite, got %g",
                  s->real[VR_KICK_TIME]);
        problems++;
    }
    for (i = 0; i < s->n && i < N_MAX; i++)
        if (!isfinite(s->real[VR_KICK_X1 + i])) {
            log_error(c, "ValueError: parameter kick_x%d must be finite, got %g", i + 1,
                      s->real[VR_KICK_X1 + i]);
            problems++;
        }
    return problems;
}

static void set_defaults(State *s) {
    memset(s, 0, sizeof *s);
    memcpy(s->real, REAL_START, sizeof s->real);
    s->n = N_START;
    s->substeps = SUBSTEPS_START;
    s->du_eq = DU_EQ_START;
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
    (void)fmuResourceLocation; /* the C plant has no resources */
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
    int i;
    ENTER(comp, "fmi2ExitInitializationMode", MODE_INITIALIZATION);
    if (validate(c, &c->s) > 0) {
        c->s.mode = MODE_ERROR;
        return fmi2Error;
    }
    for (i = 0; i < N_MAX; i++)
        c->s.x[i] = i < c->s.n ? c->s.real[VR_X1_0 + i] : 0.0;
    /* d_u = Disturbance(const, sin_amp, sin_freq, pulse_amp, pulse_start, pulse_width) */
    c->s.du[D_CONST] = c->s.real[VR_DU_CONST];
    c->s.du[D_SIN_AMP] = c->s.real[VR_DU_SIN_AMP];
    c->s.du[D_SIN_FREQ] = c->s.real[VR_DU_SIN_FREQ];
    c->s.du[D_SIN_PHASE] = 0.0;
    c->s.du[D_COS_AMP] = 0.0;
    c->s.du[D_COS_FREQ] = 1.0;
    c->s.du[D_COS_PHASE] = 0.0;
    c->s.du[D_PULSE_AMP] = c->s.real[VR_DU_PULSE_AMP];
    c->s.du[D_PULSE_START] = c->s.real[VR_DU_PULSE_START];
    c->s.du[D_PULSE_WIDTH] = c->s.real[VR_DU_PULSE_WIDTH];
    c->s.kicked = 1;
    for (i = 0; i < c->s.n; i++)
        if (c->s.real[VR_KICK_X1 + i] != 0.0)
            c->s.kicked = 0;
    c->s.time = c->s.start_time;
    publish(&c->s, c->s.start_time);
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
    return vr == VR_N || vr == VR_SUBSTEPS || vr == VR_DU_EQ;
}

static int is_real_vr(fmi2ValueReference vr) { return vr < N_VR && !is_integer_vr(vr); }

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
        initial_outputs(&c->s);
    for (i = 0; i < nvr; i++) {
        if (!is_real_vr(vr[i]))
            return fail(c, "fmi2GetReal: no Real variable has value reference %u", vr[i]);
        value[i] = c->s.real[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    size_t i;
    ENTER(comp, "fmi2GetInteger", M_GET);
    if (!arrays(c, "fmi2GetInteger", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] == VR_N)
            value[i] = c->s.n;
        else if (vr[i] == VR_SUBSTEPS)
            value[i] = c->s.substeps;
        else if (vr[i] == VR_DU_EQ)
            value[i] = c->s.du_eq;
        else
            return fail(c, "fmi2GetInteger: no Integer variable has value reference %u", vr[i]);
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

/* May the variable be set now (FMI 2.0 section 4.2.4's table)?  Parameters (fixed) and the
 * outputs' start values (initial="exact"): before fmi2ExitInitializationMode; the input u: also
 * while stepping, and it must be finite. */
static int settable(Instance *c, const char *function, fmi2ValueReference vr, double value) {
    if (vr == VR_U) {
        if (isfinite(value))
            return 1;
        fail(c, "%s: input u is not finite: %g", function, value);
        return 0;
    }
    if (c->s.mode == MODE_INSTANTIATED || c->s.mode == MODE_INITIALIZATION)
        return 1;
    fail(c, "%s: %s %s (value reference %u) cannot be set %s (before "
         "fmi2ExitInitializationMode only)", function, vr < VR_U ? "parameter" : "output",
         VAR_NAMES[vr], vr, mode_name(c->s.mode));
    return 0;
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
        if (!settable(c, "fmi2SetInteger", vr[i], 0.0))
            return fmi2Error;
        if (vr[i] == VR_N)
            c->s.n = value[i];
        else if (vr[i] == VR_SUBSTEPS)
            c->s.substeps = value[i];
        else
            c->s.du_eq = value[i];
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

/* the range checks of a deserialised state; 1 if it is one this FMU can be in */
static int valid_state(const Instance *c, const State *s) {
    int i, ok = s->mode == MODE_INSTANTIATED || s->mode == MODE_INITIALIZATION ||
                s->mode == MODE_STEPPING || s->mode == MODE_TERMINATED || s->mode == MODE_ERROR;
    ok = ok && (s->kicked == 0 || s->kicked == 1) && isfinite(s->start_time) &&
         isfinite(s->time) && isfinite(s->real[VR_U]);
    if (ok && (s->mode & (MODE_STEPPING | MODE_TERMINATED))) { /* initialised: valid parameters */
        ok = validate(c, s) == 0;
        for (i = 0; ok && i < s->n; i++)
            ok = isfinite(s->x[i]);
    }
    return ok;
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
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(comp, "fmi2DoStep", MODE_STEPPING);
    if (!isfinite(t) || !(isfinite(h) && h > 0.0))
        return fail(c, "fmi2DoStep: currentCommunicationPoint = %.17g and communicationStepSize "
                    "= %.17g must be finite, the step size > 0", t, h);
    if (fabs(t - c->s.time) > 1e-9 * fmax(1.0, fabs(c->s.time)))
        return fail(c, "fmi2DoStep: currentCommunicationPoint = %.17g is not the point the FMU "
                    "reached, %.17g (a step starts where the last one ended, or where "
                    "fmi2SetFMUstate put the FMU)", t, c->s.time);
    if (!c->s.kicked && t >= c->s.real[VR_KICK_TIME] - h / 2) {
        int i; /* the jump, at the start of the step from the first t_k >= kick_time */
        for (i = 0; i < c->s.n; i++)
            c->s.x[i] = c->s.x[i] + c->s.real[VR_KICK_X1 + i];
        c->s.kicked = 1;
    }
    chain_step(&c->s, t, h, c->s.real[VR_U]);
    c->s.time = t + h;
    publish(&c->s, c->s.time);
    return fmi2OK;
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
