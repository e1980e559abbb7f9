/*
 * GPTController, native: the global predefined-time backstepping controller of Sec. 3.2-3.3
 * (eqs. 16-34) for chains of order n = 1 .. GPT_N_MAX, as the glue of the shared runtime
 * (native_fmu/runtime.h).
 *
 * The arithmetic is in gptcontroller_laws.h, traced from the Python core by
 * native_fmu/traced.py (controller_functions, controller_common): u_pt's coefficients
 * (gptc.laws.PTLaw, N = n), the envelope's jet (gptc.performance.smooth_jet), the control law
 * (the generated gptc/_backstepping_generated.py control_n<n>: what the Python block runs for
 * these n), the delay compensation's chain prediction and reference shift (gptc.timing), the
 * unit conversions of the adapter (gptc_fmi.chain_controller).  This file holds what the Python
 * FMU does around them, branch for branch:
 * - gptc_fmi/chain_controller.py (ChainControllerSlave.initialize / _initial_sample / step) and
 *   controller_fmu/gptc_gpt_controller.py (build): the parameter checks, the first sample's
 *   outputs, the outputs u, u_cmd, delta1, rho, e1;
 * - gptc/timing.py (DelayCompensator.predict / push / control): the controls in flight;
 * - gptc/backstepping.py (GPTController.control) and gptc/performance.py
 *   (PerformanceFunction.jet, check_envelope): the envelope's branches (t outside [0, T),
 *   exp(-mu) underflowing beyond mu = MU_UNDERFLOW) and the envelope check.
 * n = 5, which the Python block computes on jets, is refused here (the generated code stops at
 * GPT_N_MAX = gptc.backstepping_codegen.N_MAX).
 */

#include <math.h>
#include <string.h>

#include "gptcontroller_variables.h"
#include "gptcontroller_laws.h"

#define DELAY_MAX 100 /* gptc.timing.check_delay's limit */
#define N_ARGS (2 * GPT_N_MAX + 1)

typedef struct {
    double a, b, c;                /* gpt_coefficients_n<n> of the parameters */
    double in_flight[DELAY_MAX];   /* DelayCompensator.in_flight: delay_steps controls, oldest first */
} Memory;

#include "runtime.h"
#include "chain_checks.h"

/* ControlResult: u1, e1..en, x2d..xnd (the generated control_n<n>'s out), delta1, rho */
typedef struct {
    double out[2 * GPT_N_MAX];
    double delta1, rho;
} Result;

/* gpt_coefficients_n<n> of the parameters: a, b, c (out[0..2]) */
static void coefficients(const State *s, double *out) {
    const double *r = s->real;
    const double alpha = r[VR_alpha], T = r[VR_T], p = r[VR_p], q = r[VR_q], mu = r[VR_mu];
    switch (s->integer[INT_n]) {
    case 1: gpt_coefficients_n1(alpha, T, p, q, mu, out); break;
    case 2: gpt_coefficients_n2(alpha, T, p, q, mu, out); break;
    case 3: gpt_coefficients_n3(alpha, T, p, q, mu, out); break;
    default: gpt_coefficients_n4(alpha, T, p, q, mu, out); break;
    }
}

/* gptc.laws.check_law_parameters, PTLaw's coefficient limit, PerformanceFunction.__post_init__,
 * the adapters' checks; c may be NULL (quiet: block_initial_outputs) */
static int block_validate(const Instance *c, const State *s) {
    static const int law[5] = {VR_alpha, VR_T, VR_p, VR_q, VR_mu};
    static const int envelope[3] = {VR_rho0, VR_rhoT, VR_T};
    const int n = s->integer[INT_n];
    int problems = 0, i;
    if (n < 1 || n > GPT_N_MAX) {
        log_error(c, "ValueError: parameter n must lie in 1..%d in the native GPTController, "
                  "got %d (n = 5 runs on the Python FMU's jets)", GPT_N_MAX, n);
        problems++;
    }
    for (i = 0; i < 3; i++) {
        double v = s->real[envelope[i]];
        if (!(isfinite(v) && v > 0.0)) {
            log_error(c, "ValueError: parameter %s must be a finite number > 0, got %.17g",
                      variable_name(envelope[i]), v);
            problems++;
        }
    }
    if (!(s->real[VR_rho0] > s->real[VR_rhoT])) {
        log_error(c, "ValueError: parameter rho0 must exceed rhoT, got rho0=%.17g, rhoT=%.17g",
                  s->real[VR_rho0], s->real[VR_rhoT]);
        problems++;
    }
    if (!(s->real[VR_eps] > 0.0 && isfinite(s->real[VR_eps]))) {
        log_error(c, "ValueError: parameter eps must be > 0, got %.17g", s->real[VR_eps]);
        problems++;
    }
    /* (the coefficients are generated for n = 1 .. GPT_N_MAX only) */
    problems += check_law(c, s, law, n, n >= 1 && n <= GPT_N_MAX ? coefficients : NULL);
    if (!(s->real[VR_b] != 0.0)) {
        log_error(c, "ValueError: parameter b must be non-zero");
        problems++;
    }
    problems += check_scale_and_delay(c, s, VR_delay_steps, INT_delay_steps);
    return problems;
}

/* PerformanceFunction.jet(t, n): out[0..n] */
static void envelope_jet(const State *s, int n, double t, double *out) {
    const double rho0 = s->real[VR_rho0], rhoT = s->real[VR_rhoT], T = s->real[VR_T];
    double jet[GPT_N_MAX + 2];
    int k;
    if (t >= T || t < 0.0) { /* jets.const(rhoT or rho0, n) */
        out[0] = t >= T ? rhoT : rho0;
        for (k = 1; k <= n; k++)
            out[k] = 0.0;
        return;
    }
    switch (n) {
    case 0: envelope_value(rho0, rhoT, T, t, jet); break;
    case 1: envelope_n1(rho0, rhoT, T, t, jet); break;
    case 2: envelope_n2(rho0, rhoT, T, t, jet); break;
    case 3: envelope_n3(rho0, rhoT, T, t, jet); break;
    default: envelope_n4(rho0, rhoT, T, t, jet); break;
    }
    for (k = 0; k <= n; k++)
        out[k] = jet[0] > MU_UNDERFLOW ? (k == 0 ? rhoT : 0.0) : jet[1 + k];
}

/* GPTController.control at time t on the chain units x (n), ref (n + 1); 0, or -1 with the
 * envelope violation logged (c may be NULL: the first sample) */
static int control(const Instance *c, const State *s, double t, const double *x,
                   const double *ref, Result *res) {
    const int n = s->integer[INT_n];
    const Memory *m = &s->m;
    const double F = s->real[VR_F], d_hat = s->real[VR_d_hat], alpha = s->real[VR_alpha],
                 eps = s->real[VR_eps];
    double rho[GPT_N_MAX + 1];
    envelope_jet(s, n, t, rho);
    res->delta1 = x[0] - ref[0];
    res->rho = rho[0];
    if (!(fabs(res->delta1) < rho[0])) { /* check_envelope */
        log_error(c, "EnvelopeViolation: tracking error |Delta1| = %.6g reached the envelope "
                  "rho = %.6g", fabs(res->delta1), rho[0]);
        return -1;
    }
    switch (n) {
    case 1: control_n1(x, ref, rho, F, d_hat, m->a, m->b, m->c, alpha, eps, res->out); break;
    case 2: control_n2(x, ref, rho, F, d_hat, m->a, m->b, m->c, alpha, eps, res->out); break;
    case 3: control_n3(x, ref, rho, F, d_hat, m->a, m->b, m->c, alpha, eps, res->out); break;
    default: control_n4(x, ref, rho, F, d_hat, m->a, m->b, m->c, alpha, eps, res->out); break;
    }
    return 0;
}

/* the inputs x1..xn, x1d..x1d^(n) in chain units (chain_units_n<n>): args[0..n-1] the states,
 * args[n..2n] the reference */
static void chain_inputs(const State *s, double *args) {
    const int n = s->integer[INT_n];
    double plant[N_ARGS];
    int i;
    for (i = 0; i < n; i++)
        plant[i] = s->real[VR_x1 + i];
    for (i = 0; i <= n; i++)
        plant[n + i] = s->real[VR_x1d + i];
    switch (n) {
    case 1: chain_units_n1(s->real[VR_unit_scale], plant, args); break;
    case 2: chain_units_n2(s->real[VR_unit_scale], plant, args); break;
    case 3: chain_units_n3(s->real[VR_unit_scale], plant, args); break;
    default: chain_units_n4(s->real[VR_unit_scale], plant, args); break;
    }
}

/* ChainControllerSlave._initial_sample: rho(t0), delta1 and, when the law is defined there, e1
 * (DelayCompensator.first_sample) */
static void initial_sample(State *s) {
    double rho[1], args[N_ARGS];
    Result res;
    const int n = s->integer[INT_n];
    envelope_jet(s, 0, s->start_time, rho);
    s->real[VR_rho] = rho[0];
    chain_inputs(s, args);
    s->real[VR_delta1] = args[0] - args[n];
    if (control(NULL, s, s->start_time, args, args + n, &res) == 0 && isfinite(res.out[1]))
        s->real[VR_e1] = res.out[1];
}

static void block_initialize(State *s) {
    int k;
    double coef[3];
    coefficients(s, coef);
    memset(&s->m, 0, sizeof s->m);
    s->m.a = coef[0];
    s->m.b = coef[1];
    s->m.c = coef[2];
    for (k = 0; k < s->integer[INT_delay_steps]; k++) /* initial: the output u before a step */
        s->m.in_flight[k] = s->real[VR_u];
    initial_sample(s);
}

static void block_initial_outputs(State *s) {
    if (block_validate(NULL, s) == 0) {
        double coef[3];
        coefficients(s, coef);
        s->m.a = coef[0];
        s->m.b = coef[1];
        s->m.c = coef[2];
        initial_sample(s);
    }
}

/* DelayCompensator.predict: the state and reference at t + m h from the sample */
static void predict(const State *s, double h, double *x, double *ref) {
    const int n = s->integer[INT_n], delay = s->integer[INT_delay_steps];
    const double F = s->real[VR_F], d_hat = s->real[VR_d_hat];
    double next[GPT_N_MAX + 1];
    int k;
    if (delay == 0)
        return;
    for (k = 0; k < delay; k++) {
        const double u = s->m.in_flight[k];
        switch (n) {
        case 1: chain_step_n1(x, F, u, d_hat, h, next); break;
        case 2: chain_step_n2(x, F, u, d_hat, h, next); break;
        case 3: chain_step_n3(x, F, u, d_hat, h, next); break;
        default: chain_step_n4(x, F, u, d_hat, h, next); break;
        }
        memcpy(x, next, sizeof *x * (size_t)n);
    }
    {
        double tau[1], shifted[GPT_N_MAX + 1];
        delay_span((double)delay, h, tau);
        switch (n) {
        case 1: shift_reference_n1(ref, tau[0], shifted); break;
        case 2: shift_reference_n2(ref, tau[0], shifted); break;
        case 3: shift_reference_n3(ref, tau[0], shifted); break;
        default: shift_reference_n4(ref, tau[0], shifted); break;
        }
        memcpy(ref, shifted, sizeof *ref * (size_t)(n + 1));
    }
}

/* ChainControllerSlave.step through DelayCompensator.control */
static int block_step(const Instance *c, State *s, double t, double h) {
    const int n = s->integer[INT_n], delay = s->integer[INT_delay_steps];
    double args[N_ARGS], x[GPT_N_MAX], ref[GPT_N_MAX + 1], t_acts[1], u_cmd[1];
    Result res;
    int k;
    chain_inputs(s, args);
    memcpy(x, args, sizeof *x * (size_t)n);
    memcpy(ref, args + n, sizeof *ref * (size_t)(n + 1));
    predict(s, h, x, ref);
    acts_at(t, (double)delay, h, t_acts);
    if (control(c, s, t_acts[0], x, ref, &res) != 0)
        return -1;
    if (delay > 0) { /* push; delta1 and rho of the sample */
        double rho[1];
        memmove(s->m.in_flight, s->m.in_flight + 1, sizeof *s->m.in_flight * (size_t)(delay - 1));
        s->m.in_flight[delay - 1] = res.out[0];
        envelope_jet(s, 0, t, rho);
        res.delta1 = args[0] - args[n];
        res.rho = rho[0];
    }
    plant_input(res.out[0], s->real[VR_b], s->real[VR_unit_scale], u_cmd);
    for (k = 0; k < 2 * n; k++)
        if (!isfinite(res.out[k])) {
            log_error(c, "ArithmeticError: the control law gave %g at t = %.6g (%s %d of u1, "
                      "e1..en, x2d..xnd): not finite", res.out[k], t, "output", k);
            return -1;
        }
    s->real[VR_u] = res.out[0];
    s->real[VR_u_cmd] = u_cmd[0];
    s->real[VR_delta1] = res.delta1;
    s->real[VR_rho] = res.rho;
    s->real[VR_e1] = res.out[1];
    return 0;
}

static int block_valid_state(const State *s) {
    int k;
    if (!(isfinite(s->m.a) && isfinite(s->m.b) && isfinite(s->m.c)))
        return 0;
    for (k = 0; k < s->integer[INT_delay_steps] && k < DELAY_MAX; k++)
        if (!isfinite(s->m.in_flight[k]))
            return 0;
    return 1;
}

#include "runtime.c"
