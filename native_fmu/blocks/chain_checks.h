/*
 * chain_checks.h: the parameter checks the native chain blocks (PTObserver, GPTController)
 * share, inlined into their glue (native_fmu/catalog.py) after runtime.h; c may be NULL (quiet:
 * block_initial_outputs).  Each logs one Error line per problem and returns their number.  The
 * glue defines DELAY_MAX (gptc.timing.check_delay's limit, the size of its Memory's lines).
 */

#ifndef GPTC_NATIVE_CHAIN_CHECKS_H
#define GPTC_NATIVE_CHAIN_CHECKS_H

#include <float.h>

/* gptc.laws.check_law_parameters and PTLaw._check_coefficients: the law's parameters (vrs:
 * alpha, T, p, q, mu by the block's names) in range, then, when they are and coefficients is
 * not NULL, the coefficients a, b, c that coefficients(s, out) computes (the block's traced
 * function; out[0..2]) finite and at most gptc.laws.coefficient_limit(N) */
static int check_law(const Instance *c, const State *s, const int vrs[5], int N,
                     void (*coefficients)(const State *, double *)) {
    double coef[4];
    int problems = 0, i;
    for (i = 0; i < 5; i++) {
        double v = s->real[vrs[i]];
        if (!isfinite(v)) {
            log_error(c, "ValueError: parameter %s must be a finite number, got %.17g",
                      variable_name(vrs[i]), v);
            problems++;
        } else if (i == 0 ? !(v > 0.0 && v < 1.0) : !(v > 0.0)) {
            log_error(c, i == 0 ? "ValueError: parameter %s must lie in (0, 1), got %.17g"
                                : "ValueError: parameter %s must be > 0, got %.17g",
                      variable_name(vrs[i]), v);
            problems++;
        }
    }
    if (problems || coefficients == NULL)
        return problems;
    {
        const double limit = pow(DBL_MAX, 1.0 / (N + 1)); /* coefficient_limit(N) */
        coefficients(s, coef);
        for (i = 0; i < 3; i++)
            if (!(isfinite(coef[i]) && fabs(coef[i]) <= limit)) {
                log_error(c, "ValueError: the parameters %s = %.17g, %s = %.17g, %s = %.17g, "
                          "%s = %.17g, %s = %.17g make the coefficient %c of u_pt %.3g, more "
                          "than the %.3g the blocks can multiply (N = %d)",
                          variable_name(vrs[0]), s->real[vrs[0]], variable_name(vrs[1]),
                          s->real[vrs[1]], variable_name(vrs[2]), s->real[vrs[2]],
                          variable_name(vrs[3]), s->real[vrs[3]], variable_name(vrs[4]),
                          s->real[vrs[4]], "abc"[i], coef[i], limit, N);
                return 1;
            }
    }
    return 0;
}

/* the adapters' unit_scale > 0 (finite) and gptc.timing.check_delay of the Integer parameter
 * with value reference vr_delay and slot int_delay */
static int check_scale_and_delay(const Instance *c, const State *s, int vr_delay,
                                 int int_delay) {
    int problems = 0;
    if (!(s->real[VR_unit_scale] > 0.0 && isfinite(s->real[VR_unit_scale]))) {
        log_error(c, "ValueError: parameter unit_scale must be > 0, got %.17g",
                  s->real[VR_unit_scale]);
        problems++;
    }
    if (s->integer[int_delay] < 0 || s->integer[int_delay] > DELAY_MAX) {
        log_error(c, "ValueError: parameter %s must be an integer in 0..%d (communication "
                  "steps), got %d", variable_name(vr_delay), DELAY_MAX, s->integer[int_delay]);
        problems++;
    }
    return problems;
}

#endif
