/*
 * FeedbackLinearization, native: sigma''' = F + B delta_c + d (eq. 7) from the nominal model,
 * delta_c = B^-1 (w - F) (eq. 8), as the glue of the shared runtime (native_fmu/runtime.h).
 *
 * The arithmetic is in feedbacklinearization_laws.h, traced from the Python core by
 * native_fmu/traced.py (linearization_functions): F and B (the generated
 * gptc/_aircraft_generated.py f_and_b), solve3's determinant and singularity bound
 * (gptc.linearization.determinant3), Cramer's rule on w - F (gptc.linearization.cramer3, as
 * FeedbackLinearization.delta_c calls it) and the inertia check.  This file holds what the
 * Python FMU does around them, branch for branch:
 * - controller_fmu/gptc_feedback_linearization.py (FeedbackLinearization.initialize / step):
 *   the parameter checks, the outputs delta_c and F;
 * - gptc/linearization.py (FeedbackLinearization.__init__ / f_and_b, solve3): max_abs_beta's
 *   range, the |beta| limit and the singular B, each an Error at the step.
 */

#include <math.h>

#include "feedbacklinearization_variables.h"
#include "feedbacklinearization_laws.h"

typedef struct {
    int none; /* the block has no memory: each step depends on its inputs only */
} Memory;

#include "runtime.h"
#include "vehicle.h"

static const int STATE[9] = {VR_alpha, VR_beta, VR_bank, VR_wx, VR_wy, VR_wz, VR_dx, VR_dy,
                             VR_dz};
static const int DEMANDS[3] = {VR_w_alpha, VR_w_beta, VR_w_bank};
static const int COMMANDS[3] = {VR_dx_c, VR_dy_c, VR_dz_c};
static const int F_OUT[3] = {VR_F_alpha, VR_F_beta, VR_F_bank};

/* AircraftParameters (vehicle_of), then FeedbackLinearization.__init__'s max_abs_beta in
 * (0, pi/2); c may be NULL (quiet) */
static int block_validate(const Instance *c, const State *s) {
    const double max_abs_beta = s->real[VR_max_abs_beta];
    int problems = validate_vehicle(c, s);
    if (!(0.0 < max_abs_beta && max_abs_beta < HALF_PI)) {
        log_error(c, "ValueError: parameter max_abs_beta must lie in (0, pi/2), got %.17g",
                  max_abs_beta);
        problems++;
    }
    return problems;
}

/* FeedbackLinearization.initialize builds the model only: the outputs keep their start values */
static void block_initialize(State *s) { s->m.none = 0; }

static void block_initial_outputs(State *s) { (void)s; }

/* FeedbackLinearization.step: delta_c, F = FeedbackLinearization.delta_c(x, w) */
static int block_step(const Instance *c, State *s, double t, double h) {
    const double max_abs_beta = s->real[VR_max_abs_beta];
    double x[9], w[3], p[N_VEHICLE], fb[12], det[2], dc[3];
    int i;
    (void)t;
    (void)h;
    for (i = 0; i < 9; i++)
        x[i] = s->real[STATE[i]];
    for (i = 0; i < 3; i++)
        w[i] = s->real[DEMANDS[i]];
    if (!(fabs(x[1]) < max_abs_beta)) { /* FeedbackLinearization.f_and_b */
        log_error(c, "SingularLinearization: |beta| = %.3f deg reached the limit %.3f deg: "
                  "G(sigma) and B are singular at 90 deg", fabs(x[1]) * RAD_TO_DEG,
                  max_abs_beta * RAD_TO_DEG);
        return -1;
    }
    vehicle_of(s, p);
    f_and_b(x, p, fb);
    determinant3(fb + 3, det);
    if (!(fabs(det[0]) > det[1])) { /* solve3 */
        log_error(c, "SingularLinearization: B is singular: det B = %.17g", det[0]);
        return -1;
    }
    servo_commands(fb + 3, w, fb, det[0], dc);
    for (i = 0; i < 3; i++) {
        s->real[COMMANDS[i]] = dc[i];
        s->real[F_OUT[i]] = fb[i];
    }
    return 0;
}

static int block_valid_state(const State *s) { return s->m.none == 0; }

#include "runtime.c"
