/*
 * PTObserver, native: the predefined-time disturbance observer of Sec. 3.1 (eqs. 9-15) as the
 * glue of the shared runtime (native_fmu/runtime.h).
 *
 * The arithmetic is in ptobserver_laws.h, traced from the Python core by native_fmu/traced.py
 * (observer_functions): u_pt1's coefficients (gptc.laws.PTLaw), the first sample
 * (gptc.observer.start), the pending interval (gptc.observer.accumulate) and the update of an
 * interval (gptc.observer.close_interval).  This file holds what the Python FMU does around them,
 * branch for branch:
 * - observer_fmu/gptc_pt_observer.py (PTObserver.initialize / step): the parameter checks, the
 *   input delay line of F and u (gptc.timing.InputDelay), the length of the interval a step
 *   closes (the previous step's size), the outputs d_hat and e_tilde;
 * - gptc/observer.py (PTObserver.update): the first sample, and an interval shorter than
 *   MIN_INTERVAL T1 joining the next one.
 */

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "ptobserver_variables.h"
#include "ptobserver_laws.h"

#define DELAY_MAX 100 /* gptc.timing.check_delay's limit */

typedef struct {
    double a, b, c, min_interval;  /* obs_coefficients of the parameters */
    int started;                   /* gptc.observer.PTObserver's memory (STATE) */
    double xhat, e, e_tilde, d_hat, pending_h, pending_drive;
    int has_elapsed;               /* the adapter's elapsed (None: 0) */
    double elapsed;
    int line_len;                  /* InputDelay: 0 (nothing read yet) or u_delay + 1 */
    double line[DELAY_MAX + 1][2]; /* (F, u) read, oldest first */
} Memory;

#include "runtime.h"
#include "chain_checks.h"

/* obs_coefficients of the parameters: a, b, c, MIN_INTERVAL T1 */
static void coefficients(const State *s, double out[4]) {
    obs_coefficients(s->real[VR_alpha1], s->real[VR_T1], s->real[VR_p1], s->real[VR_q1],
                     s->real[VR_mu1], out);
}

/* gptc.laws.check_law_parameters, PTLaw._check_coefficients (N = 1), PTObserver.__init__ and
 * the adapter's checks; c may be NULL (quiet: block_initial_outputs) */
static int block_validate(const Instance *c, const State *s) {
    static const int law[5] = {VR_alpha1, VR_T1, VR_p1, VR_q1, VR_mu1};
    int problems = check_law(c, s, law, 1, coefficients);
    if (!(isfinite(s->real[VR_beta]) && s->real[VR_beta] > 0.0)) {
        log_error(c, "ValueError: parameter beta must be a finite number > 0, got %.17g",
                  s->real[VR_beta]);
        problems++;
    }
    if (!isfinite(s->real[VR_e_hat0])) {
        log_error(c, "ValueError: parameter e_hat0 must be finite, got %.17g", s->real[VR_e_hat0]);
        problems++;
    }
    return problems + check_scale_and_delay(c, s, VR_u_delay, INT_u_delay);
}

/* the outputs of the first sample (PTObserver.first_sample): d_hat = 0, e_tilde = -e_hat0 */
static void first_sample_outputs(State *s) {
    double out[4];
    if (!isfinite(s->real[VR_x_n]))
        return;
    obs_start(s->real[VR_unit_scale] * s->real[VR_x_n], s->real[VR_e_hat0], out);
    s->real[VR_d_hat] = out[2];
    s->real[VR_e_tilde] = out[3];
}

static void block_initialize(State *s) {
    double coef[4];
    Memory *m = &s->m;
    memset(m, 0, sizeof *m);
    coefficients(s, coef);
    m->a = coef[0];
    m->b = coef[1];
    m->c = coef[2];
    m->min_interval = coef[3];
    first_sample_outputs(s);
}

static void block_initial_outputs(State *s) {
    if (block_validate(NULL, s) == 0)
        first_sample_outputs(s);
}

/* InputDelay.__call__: the (F, u) read u_delay steps ago (before that many were read: the
 * first one) */
static void delayed(Memory *m, int delay, double F, double u, double *F_acted, double *u_acted) {
    int k;
    if (delay == 0) {
        *F_acted = F;
        *u_acted = u;
        return;
    }
    if (m->line_len == 0) {
        for (k = 0; k < delay; k++) {
            m->line[k][0] = F;
            m->line[k][1] = u;
        }
    } else { /* the deque drops its oldest value */
        memmove(m->line[0], m->line[1], sizeof m->line[0] * (size_t)delay);
    }
    m->line[delay][0] = F;
    m->line[delay][1] = u;
    m->line_len = delay + 1;
    *F_acted = m->line[0][0];
    *u_acted = m->line[0][1];
}

/* PTObserver.update */
static double update(Memory *m, const State *s, double x_n, double F, double u, double h) {
    double out[4];
    if (!m->started) {
        m->started = 1;
        obs_start(x_n, s->real[VR_e_hat0], out);
        m->xhat = out[0];
        m->e = out[1];
        m->d_hat = out[2];
        m->e_tilde = out[3];
        return m->d_hat;
    }
    obs_accumulate(m->pending_h, m->pending_drive, h, F, u, out);
    m->pending_h = out[0];
    m->pending_drive = out[1];
    if (m->pending_h < m->min_interval)
        return m->d_hat; /* joins the next interval */
    obs_close(m->a, m->b, m->c, s->real[VR_alpha1], s->real[VR_beta], x_n, m->xhat, m->e,
              m->e_tilde, m->pending_h, m->pending_drive, out);
    m->pending_h = m->pending_drive = 0.0;
    m->e = out[0];
    m->xhat = out[1];
    m->e_tilde = out[2];
    m->d_hat = out[3];
    return m->d_hat;
}

/* the adapter's step: F, u of the elapsed interval, whose length is the previous step's */
static int block_step(const Instance *c, State *s, double t, double h) {
    Memory *m = &s->m;
    double F, u, d_hat;
    (void)c;
    (void)t;
    delayed(m, s->integer[INT_u_delay], s->real[VR_F], s->real[VR_u], &F, &u);
    d_hat = update(m, s, s->real[VR_unit_scale] * s->real[VR_x_n], F, u,
                   m->has_elapsed ? m->elapsed : h);
    s->real[VR_d_hat] = d_hat;
    s->real[VR_e_tilde] = m->e_tilde;
    m->has_elapsed = 1;
    m->elapsed = h;
    return 0;
}

static int finite_memory(const Memory *m) {
    const double v[] = {m->a, m->b, m->c, m->min_interval, m->xhat, m->e, m->e_tilde,
                        m->d_hat, m->pending_h, m->pending_drive, m->elapsed};
    size_t k;
    for (k = 0; k < sizeof v / sizeof *v; k++)
        if (!isfinite(v[k]))
            return 0;
    return 1;
}

static int block_valid_state(const State *s) {
    const Memory *m = &s->m;
    int delay = s->integer[INT_u_delay], k;
    if ((m->started != 0 && m->started != 1) || (m->has_elapsed != 0 && m->has_elapsed != 1))
        return 0;
    if (m->line_len != 0 && (delay == 0 || m->line_len != delay + 1))
        return 0;
    for (k = 0; k < m->line_len; k++)
        if (!isfinite(m->line[k][0]) || !isfinite(m->line[k][1]))
            return 0;
    return finite_memory(m) && m->pending_h >= 0.0;
}

#include "runtime.c"
