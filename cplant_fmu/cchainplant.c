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
 *   substeps >= 1, du_eq in 0..n-1, the disturbance parameters, x_i_0 and kick_x_i (i <= n) and
 *   kick_time finite, d_pulse_width >= 0, du_pulse_width >= 0); a violation is logged (status
 *   Error, naming the parameter) and returns fmi2Error;
 * - the input u is sampled at the start of fmi2DoStep and held over the step; a non-finite u is
 *   an error (logged, fmi2Error);
 * - the outputs x1..xn and d are published at fmi2ExitInitializationMode (d at the start time
 *   of fmi2SetupExperiment) and after every fmi2DoStep (d at the end of the step); read in
 *   initialisation mode they report what the parameters set so far give (x_i = x_i_0, d at the
 *   start time; some hosts copy their connections only there); they never change on an input,
 *   hence dependencies="" in <ModelStructure>.  Outputs x_i with i > n
 *   keep their start values (2, 1, 0, 0, 0), exactly as the Python FMU does;
 * - fmi2GetFMUstate / fmi2SetFMUstate / fmi2FreeFMUstate and (de)serialisation capture the
 *   complete instance state (variable values, chain state, time, mode, jump done); a
 *   serialised state is a raw image with a header (magic, version, size), valid for this build.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MODEL_IDENTIFIER "CChainPlant"
#define MODEL_GUID "{f853f844-aad1-4c7d-8882-356d5f3c7c7d}"
#define N_MAX 5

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

typedef enum {
    MODE_INSTANTIATED = 1, MODE_INITIALIZATION = 2, MODE_STEPPING = 3, MODE_TERMINATED = 4,
    MODE_ERROR = 5
} Mode;

static const char *const MODE_NAMES[] = {
    "", "before fmi2EnterInitializationMode", "in initialization mode",
    "after fmi2ExitInitializationMode", "after fmi2Terminate", "after an error"};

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

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    fmi2Boolean logging_on;
    fmi2Boolean log_all;    /* category logAll (or no category given) */
    State s;
} Instance;

#define STATE_MAGIC 0x53504343u /* "CCPS" */
#define STATE_VERSION 2u
typedef struct {
    unsigned int magic, version;
    unsigned long long size;
} StateHeader;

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

static void log_error(Instance *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
}

static void log_debug(const Instance *c, const char *fmt, ...) {
    va_list ap;
    if (!c->log_all)
        return;
    va_start(ap, fmt);
    vlog(c, fmi2OK, "logAll", fmt, ap);
    va_end(ap);
}

/* fmi2Error after a call that was not allowed or failed: the instance is then unusable */
static fmi2Status fail(Instance *c) {
    c->s.mode = MODE_ERROR;
    return fmi2Error;
}

static int allowed(Instance *c, const char *function, int modes) {
    if (c == NULL)
        return 0;
    if (modes & (1 << c->s.mode))
        return 1;
    if (c->s.mode == MODE_ERROR)
        log_error(c, "%s: not allowed after an error (only fmi2FreeInstance is)", function);
    else
        log_error(c, "%s: not allowed %s", function, MODE_NAMES[c->s.mode]);
    return 0;
}

#define M(mode) (1 << (mode))
#define M_ANY (M(MODE_INSTANTIATED) | M(MODE_INITIALIZATION) | M(MODE_STEPPING) | M(MODE_TERMINATED))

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
static int validate(Instance *c) {
    const State *s = &c->s;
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
    if (s->substeps < 1) {
        log_error(c, "ValueError: parameter substeps must be an integer >= 1, got %d",
                  s->substeps);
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
    Instance *c = (Instance *)comp;
    size_t i;
    if (c == NULL)
        return fmi2Error;
    c->logging_on = loggingOn;
    c->log_all = loggingOn && nCategories == 0;
    for (i = 0; i < nCategories; i++)
        if (categories[i] != NULL && strcmp(categories[i], "logAll") == 0)
            c->log_all = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Instance *c;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || instanceName == NULL || fmuType != fmi2CoSimulation)
        return NULL;
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        if (functions->logger != NULL)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError", "fmi2Instantiate: wrong GUID %s, expected %s",
                              fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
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
    c->cb = *functions;
    c->logging_on = loggingOn;
    c->log_all = loggingOn;
    set_defaults(&c->s);
    log_debug(c, "fmi2Instantiate: %s (guid %s)", MODEL_IDENTIFIER, MODEL_GUID);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (c == NULL)
        return;
    free(c->name);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
    Instance *c = (Instance *)comp;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!allowed(c, "fmi2SetupExperiment", M(MODE_INSTANTIATED)))
        return c ? fail(c) : fmi2Error;
    c->s.start_time = startTime;
    c->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2EnterInitializationMode", M(MODE_INSTANTIATED)))
        return c ? fail(c) : fmi2Error;
    c->s.mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    int i;
    if (!allowed(c, "fmi2ExitInitializationMode", M(MODE_INITIALIZATION)))
        return c ? fail(c) : fmi2Error;
    if (validate(c) > 0)
        return fail(c);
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
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2Terminate", M(MODE_STEPPING)))
        return c ? fail(c) : fmi2Error;
    c->s.mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (c == NULL)
        return fmi2Error;
    set_defaults(&c->s);
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* getting and setting values                                                                  */

static int is_integer_vr(fmi2ValueReference vr) {
    return vr == VR_N || vr == VR_SUBSTEPS || vr == VR_DU_EQ;
}

static int is_real_vr(fmi2ValueReference vr) { return vr < N_VR && !is_integer_vr(vr); }

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    size_t i;
    if (!allowed(c, "fmi2GetReal", M_ANY | M(MODE_ERROR)))
        return fmi2Error;
    if (c->s.mode == MODE_INITIALIZATION)
        initial_outputs(&c->s);
    for (i = 0; i < nvr; i++) {
        if (!is_real_vr(vr[i])) {
            log_error(c, "fmi2GetReal: no Real variable with value reference %u", vr[i]);
            return fail(c);
        }
        value[i] = c->s.real[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    Instance *c = (Instance *)comp;
    size_t i;
    if (!allowed(c, "fmi2GetInteger", M_ANY | M(MODE_ERROR)))
        return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] == VR_N)
            value[i] = c->s.n;
        else if (vr[i] == VR_SUBSTEPS)
            value[i] = c->s.substeps;
        else if (vr[i] == VR_DU_EQ)
            value[i] = c->s.du_eq;
        else {
            log_error(c, "fmi2GetInteger: no Integer variable with value reference %u", vr[i]);
            return fail(c);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)value;
    if (!allowed(c, "fmi2GetBoolean", M_ANY | M(MODE_ERROR)))
        return fmi2Error;
    if (nvr > 0) {
        log_error(c, "fmi2GetBoolean: the model has no Boolean variables");
        return fail(c);
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)value;
    if (!allowed(c, "fmi2GetString", M_ANY | M(MODE_ERROR)))
        return fmi2Error;
    if (nvr > 0) {
        log_error(c, "fmi2GetString: the model has no String variables");
        return fail(c);
    }
    return fmi2OK;
}

/* may the variable be set now?  parameters (fixed): before fmi2ExitInitializationMode;
 * the input u: also while stepping; outputs: never */
static int settable(Instance *c, const char *function, fmi2ValueReference vr) {
    if (vr == VR_U)
        return c->s.mode == MODE_INSTANTIATED || c->s.mode == MODE_INITIALIZATION
               || c->s.mode == MODE_STEPPING;
    if (vr < VR_U) {
        if (c->s.mode == MODE_INSTANTIATED || c->s.mode == MODE_INITIALIZATION)
            return 1;
        log_error(c, "%s: parameter %s (variability fixed) cannot be changed after "
                  "fmi2ExitInitializationMode", function, VAR_NAMES[vr]);
        return 0;
    }
    log_error(c, "%s: %s is an output and cannot be set", function,
              vr < N_VR ? VAR_NAMES[vr] : "?");
    return 0;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    size_t i;
    if (!allowed(c, "fmi2SetReal", M(MODE_INSTANTIATED) | M(MODE_INITIALIZATION) | M(MODE_STEPPING)))
        return c ? fail(c) : fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (!is_real_vr(vr[i])) {
            log_error(c, "fmi2SetReal: no Real variable with value reference %u", vr[i]);
            return fail(c);
        }
        if (!settable(c, "fmi2SetReal", vr[i]))
            return fail(c);
        c->s.real[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    Instance *c = (Instance *)comp;
    size_t i;
    if (!allowed(c, "fmi2SetInteger", M(MODE_INSTANTIATED) | M(MODE_INITIALIZATION) | M(MODE_STEPPING)))
        return c ? fail(c) : fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (!is_integer_vr(vr[i])) {
            log_error(c, "fmi2SetInteger: no Integer variable with value reference %u", vr[i]);
            return fail(c);
        }
        if (!settable(c, "fmi2SetInteger", vr[i]))
            return fail(c);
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
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)value;
    if (!allowed(c, "fmi2SetBoolean", M_ANY))
        return c ? fail(c) : fmi2Error;
    if (nvr > 0) {
        log_error(c, "fmi2SetBoolean: the model has no Boolean variables");
        return fail(c);
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    Instance *c = (Instance *)comp;
    (void)vr;
    (void)value;
    if (!allowed(c, "fmi2SetString", M_ANY))
        return c ? fail(c) : fmi2Error;
    if (nvr > 0) {
        log_error(c, "fmi2SetString: the model has no String variables");
        return fail(c);
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* FMU state                                                                                   */

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    Instance *c = (Instance *)comp;
    State *copy;
    if (!allowed(c, "fmi2GetFMUstate", M_ANY))
        return fmi2Error;
    if (FMUstate == NULL) {
        log_error(c, "fmi2GetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    copy = (State *)*FMUstate;
    if (copy == NULL) {
        copy = (State *)malloc(sizeof *copy);
        if (copy == NULL) {
            log_error(c, "fmi2GetFMUstate: out of memory");
            return fmi2Error;
        }
    }
    *copy = c->s;
    *FMUstate = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate) {
    Instance *c = (Instance *)comp;
    if (!allowed(c, "fmi2SetFMUstate", M_ANY))
        return fmi2Error;
    if (FMUstate == NULL) {
        log_error(c, "fmi2SetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    c->s = *(const State *)FMUstate;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    (void)comp;
    if (FMUstate != NULL) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size) {
    Instance *c = (Instance *)comp;
    (void)FMUstate;
    if (c == NULL || size == NULL)
        return fmi2Error;
    *size = sizeof(StateHeader) + sizeof(State);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    Instance *c = (Instance *)comp;
    StateHeader header;
    if (c == NULL)
        return fmi2Error;
    if (FMUstate == NULL || serializedState == NULL) {
        log_error(c, "fmi2SerializeFMUstate: FMUstate or buffer is NULL");
        return fmi2Error;
    }
    if (size < sizeof header + sizeof(State)) {
        log_error(c, "fmi2SerializeFMUstate: buffer of %zu bytes is too small (need %zu)", size,
                  sizeof header + sizeof(State));
        return fmi2Error;
    }
    header.magic = STATE_MAGIC;
    header.version = STATE_VERSION;
    header.size = sizeof(State);
    memcpy(serializedState, &header, sizeof header);
    memcpy(serializedState + sizeof header, FMUstate, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    Instance *c = (Instance *)comp;
    StateHeader header;
    State *copy;
    if (c == NULL)
        return fmi2Error;
    if (serializedState == NULL || FMUstate == NULL || size != sizeof header + sizeof(State)) {
        log_error(c, "fmi2DeSerializeFMUstate: expected %zu bytes, got %zu",
                  sizeof header + sizeof(State), size);
        return fmi2Error;
    }
    memcpy(&header, serializedState, sizeof header);
    if (header.magic != STATE_MAGIC || header.version != STATE_VERSION
        || header.size != sizeof(State)) {
        log_error(c, "fmi2DeSerializeFMUstate: not a state serialised by this build of %s",
                  MODEL_IDENTIFIER);
        return fmi2Error;
    }
    copy = (State *)*FMUstate;
    if (copy == NULL) {
        copy = (State *)malloc(sizeof *copy);
        if (copy == NULL) {
            log_error(c, "fmi2DeSerializeFMUstate: out of memory");
            return fmi2Error;
        }
    }
    memcpy(copy, serializedState + sizeof header, sizeof *copy);
    if (copy->mode < MODE_INSTANTIATED || copy->mode > MODE_ERROR || copy->n < 0
        || copy->n > N_MAX || copy->du_eq < 0 || copy->du_eq >= N_MAX) {
        if (*FMUstate == NULL)
            free(copy);
        log_error(c, "fmi2DeSerializeFMUstate: corrupt state");
        return fmi2Error;
    }
    *FMUstate = copy;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    log_error((Instance *)comp, "fmi2GetDirectionalDerivative: not provided "
              "(providesDirectionalDerivative=\"false\")");
    return fmi2Error;
}

/* ------------------------------------------------------------------------------------------ */
/* co-simulation                                                                               */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    log_error((Instance *)comp, "fmi2SetRealInputDerivatives: canInterpolateInputs=\"false\"");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    log_error((Instance *)comp, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder=\"0\"");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = (Instance *)comp;
    const double u = c ? c->s.real[VR_U] : 0.0;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(c, "fmi2DoStep", M(MODE_STEPPING)))
        return c ? fail(c) : fmi2Error;
    if (!(communicationStepSize > 0.0) || !isfinite(currentCommunicationPoint)) {
        log_error(c, "fmi2DoStep: invalid step t = %.17g, h = %.17g", currentCommunicationPoint,
                  communicationStepSize);
        return fail(c);
    }
    if (!isfinite(u)) {
        log_error(c, "ValueError: input u is not finite: %g", u);
        return fail(c);
    }
    if (!c->s.kicked && currentCommunicationPoint >= c->s.real[VR_KICK_TIME]
                                                     - communicationStepSize / 2) {
        int i; /* the jump, at the start of the step from the first t_k >= kick_time */
        for (i = 0; i < c->s.n; i++)
            c->s.x[i] = c->s.x[i] + c->s.real[VR_KICK_X1 + i];
        c->s.kicked = 1;
    }
    chain_step(&c->s, currentCommunicationPoint, communicationStepSize, u);
    c->s.time = currentCommunicationPoint + communicationStepSize;
    publish(&c->s, c->s.time);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    log_error((Instance *)comp, "fmi2CancelStep: fmi2DoStep is synchronous");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    Instance *c = (Instance *)comp;
    if (c == NULL || value == NULL)
        return fmi2Error;
    if (s == fmi2DoStepStatus) {
        *value = fmi2OK;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Instance *c = (Instance *)comp;
    if (c == NULL || value == NULL)
        return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = c->s.time;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *c = (Instance *)comp;
    if (c == NULL || value == NULL)
        return fmi2Error;
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}
