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
 *
 * This file is the model and its glue to the shared runtime (native_fmu/runtime.h, which
 * implements the checks and FMU states above); cplant_fmu/build_cplant.py compiles it with the
 * variables header generated from cplant_fmu/modelDescription.xml (native_fmu/variables.py).
 */

#include <math.h>
#include <string.h>

#include "cchainplant_variables.h"

#define N_MAX 5
#define SUBSTEPS_MAX 10000 /* RK4 sub-steps per communication step, at most */

/* The ten coefficients of a disturbance, in the order of gptc.disturbance.Disturbance (and of
 * the value references d_const .. d_pulse_width). */
enum { D_CONST, D_SIN_AMP, D_SIN_FREQ, D_SIN_PHASE, D_COS_AMP, D_COS_FREQ, D_COS_PHASE,
       D_PULSE_AMP, D_PULSE_START, D_PULSE_WIDTH, N_D };

/* The plant's memory in an FMU state. */
typedef struct {
    double du[N_D];  /* the unmatched disturbance d_u as a Disturbance (from du_*) */
    int kicked;      /* the state jump is done (or there is none) */
    double x[N_MAX]; /* chain state (first n used) */
} Memory;

#include "runtime.h"

/* the Integer parameters */
#define N(s) ((s)->integer[INT_n])
#define SUBSTEPS(s) ((s)->integer[INT_substeps])
#define DU_EQ(s) ((s)->integer[INT_du_eq])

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

static double matched(const State *s, double t) { return disturbance(&s->real[VR_d_const], t); }

/* right-hand side ChainPlant._f: (x2, ..., xn, b u + d(t)), plus d_u(t) in equation du_eq */
static void rhs(const State *s, double t, const double *x, double bu, double *k) {
    int i, n = N(s);
    for (i = 0; i + 1 < n; i++)
        k[i] = x[i + 1];
    k[n - 1] = bu + matched(s, t);
    if (DU_EQ(s))
        k[DU_EQ(s) - 1] += disturbance(s->m.du, t);
}

/* Advance the chain from t to t + h with u held (classical RK4, `substeps` sub-steps), with the
 * operations of ChainPlant.step in gptc/chain.py in the same order. */
static void chain_step(State *s, double t, double h, double u) {
    const int n = N(s);
    const double bu = s->real[VR_b] * u;
    const double dt = h / SUBSTEPS(s);
    double k1[N_MAX], k2[N_MAX], k3[N_MAX], k4[N_MAX], y[N_MAX];
    int k, i;
    for (k = 0; k < SUBSTEPS(s); k++) {
        const double tk = t + (double)k * dt;
        rhs(s, tk, s->m.x, bu, k1);
        for (i = 0; i < n; i++)
            y[i] = s->m.x[i] + dt / 2 * k1[i];
        rhs(s, tk + dt / 2, y, bu, k2);
        for (i = 0; i < n; i++)
            y[i] = s->m.x[i] + dt / 2 * k2[i];
        rhs(s, tk + dt / 2, y, bu, k3);
        for (i = 0; i < n; i++)
            y[i] = s->m.x[i] + dt * k3[i];
        rhs(s, tk + dt, y, bu, k4);
        for (i = 0; i < n; i++)
            s->m.x[i] = s->m.x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
}

/* outputs at time t: x1..xn (x_i for i > n keep their values) and d(t) */
static void publish(State *s, double t) {
    int i;
    for (i = 0; i < N(s); i++)
        s->real[VR_x1 + i] = s->m.x[i];
    s->real[VR_d] = matched(s, t);
}

/* block_initial_outputs: x_i = x_i_0 (i <= n, when n is valid) and d(start) */
static void block_initial_outputs(State *s) {
    int i;
    if (N(s) < 1 || N(s) > N_MAX)
        return;
    for (i = 0; i < N(s); i++)
        s->real[VR_x1 + i] = s->real[VR_x1_0 + i];
    s->real[VR_d] = matched(s, s->start_time);
}

/* block_validate: the parameter checks of plant_fmu/gptc_chain_plant.py, gptc/disturbance.py
 * and gptc/chain.py; logs one line per problem, returns the number of problems. */
static int block_validate(const Instance *c, const State *s) {
    int problems = 0, vr, i;
    if (N(s) < 1 || N(s) > N_MAX) {
        log_error(c, "ValueError: parameter n must lie in 1..%d, got %d", N_MAX, N(s));
        problems++;
    }
    for (vr = VR_d_const; vr <= VR_d_pulse_width; vr++)
        if (!isfinite(s->real[vr])) {
            log_error(c, "ValueError: disturbance parameter %s must be a finite number, got %g",
                      variable_name(vr), s->real[vr]);
            problems++;
        }
    if (s->real[VR_d_pulse_width] < 0.0) {
        log_error(c, "ValueError: disturbance parameter d_pulse_width must be >= 0, got %.17g",
                  s->real[VR_d_pulse_width]);
        problems++;
    }
    for (vr = VR_du_const; vr <= VR_du_pulse_width; vr++)
        if (!isfinite(s->real[vr])) {
            log_error(c, "ValueError: unmatched disturbance parameter %s must be a finite "
                      "number, got %g", variable_name(vr), s->real[vr]);
            problems++;
        }
    if (s->real[VR_du_pulse_width] < 0.0) {
        log_error(c, "ValueError: unmatched disturbance parameter du_pulse_width must be >= 0, "
                  "got %.17g", s->real[VR_du_pulse_width]);
        problems++;
    }
    if (!isfinite(s->real[VR_b]) || s->real[VR_b] == 0.0) {
        log_error(c, "ValueError: parameter b must be a finite non-zero number, got %.17g",
                  s->real[VR_b]);
        problems++;
    }
    if (SUBSTEPS(s) < 1 || SUBSTEPS(s) > SUBSTEPS_MAX) {
        log_error(c, "ValueError: parameter substeps must be an integer in 1..%d, got %d",
                  SUBSTEPS_MAX, SUBSTEPS(s));
        problems++;
    }
    for (i = 0; i < N(s) && i < N_MAX; i++)
        if (!isfinite(s->real[VR_x1_0 + i])) {
            log_error(c, "ValueError: parameter x%d_0 must be finite, got %g", i + 1,
                      s->real[VR_x1_0 + i]);
            problems++;
        }
    if (N(s) >= 1 && N(s) <= N_MAX && (DU_EQ(s) < 0 || DU_EQ(s) >= N(s))) {
        log_error(c, "ValueError: parameter du_eq must be 0 (off) or an equation 1..%d, got %d",
                  N(s) - 1, DU_EQ(s));
        problems++;
    }
    /* (the Python plant does not check these: a NaN there gives NaN states or no jump) */
    if (!isfinite(s->real[VR_kick_time])) {
        log_error(c, "ValueError: parameter kick_time must be finite, got %g",
                  s->real[VR_kick_time]);
        problems++;
    }
    for (i = 0; i < N(s) && i < N_MAX; i++)
        if (!isfinite(s->real[VR_kick_x1 + i])) {
            log_error(c, "ValueError: parameter kick_x%d must be finite, got %g", i + 1,
                      s->real[VR_kick_x1 + i]);
            problems++;
        }
    return problems;
}

/* block_initialize: the chain at x_i_0, d_u from du_*, the jump pending if there is one, the
 * outputs of the start time */
static void block_initialize(State *s) {
    int i;
    for (i = 0; i < N_MAX; i++)
        s->m.x[i] = i < N(s) ? s->real[VR_x1_0 + i] : 0.0;
    /* d_u = Disturbance(const, sin_amp, sin_freq, pulse_amp, pulse_start, pulse_width) */
    s->m.du[D_CONST] = s->real[VR_du_const];
    s->m.du[D_SIN_AMP] = s->real[VR_du_sin_amp];
    s->m.du[D_SIN_FREQ] = s->real[VR_du_sin_freq];
    s->m.du[D_SIN_PHASE] = 0.0;
    s->m.du[D_COS_AMP] = 0.0;
    s->m.du[D_COS_FREQ] = 1.0;
    s->m.du[D_COS_PHASE] = 0.0;
    s->m.du[D_PULSE_AMP] = s->real[VR_du_pulse_amp];
    s->m.du[D_PULSE_START] = s->real[VR_du_pulse_start];
    s->m.du[D_PULSE_WIDTH] = s->real[VR_du_pulse_width];
    s->m.kicked = 1;
    for (i = 0; i < N(s); i++)
        if (s->real[VR_kick_x1 + i] != 0.0)
            s->m.kicked = 0;
    publish(s, s->start_time);
}

/* block_step: the jump (at the start of the step from the first t_k >= kick_time), RK4 with u
 * held, the outputs of t + h; never fails */
static int block_step(const Instance *c, State *s, double t, double h) {
    (void)c;
    if (!s->m.kicked && t >= s->real[VR_kick_time] - h / 2) {
        int i;
        for (i = 0; i < N(s); i++)
            s->m.x[i] = s->m.x[i] + s->real[VR_kick_x1 + i];
        s->m.kicked = 1;
    }
    chain_step(s, t, h, s->real[VR_u]);
    publish(s, t + h);
    return 0;
}

/* block_valid_state: the jump flag 0 or 1, and for an initialised state a finite chain */
static int block_valid_state(const State *s) {
    int i, ok = s->m.kicked == 0 || s->m.kicked == 1;
    if (ok && initialised(s))
        for (i = 0; ok && i < N(s); i++)
            ok = isfinite(s->m.x[i]);
    return ok;
}

#include "runtime.c"
