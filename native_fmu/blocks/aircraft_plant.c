/*
 * AircraftPlant, native: the aerospace aircraft's attitude dynamics with first-order servos
 * (Sec. 2.2, eqs. 3-6, Table 2) as the glue of the shared runtime (native_fmu/runtime.h).
 *
 * The arithmetic is in aircraftplant_laws.h, traced from the Python core by native_fmu/traced.py
 * (aircraft_functions): the RK4 sub-step on the generated vector field and its times
 * (gptc.aircraft.rk4_substep, substep_times), the published angles and derivatives
 * (gptc.aircraft.angle_derivatives of the generated angle_jets), the moments' terms
 * (gptc.disturbance.harmonic, the pulse), the kick's and the servo limits' arithmetic
 * (gptc.events) and the inertia check.  This file holds what the Python FMU does around them,
 * branch for branch:
 * - plant_fmu/gptc_aircraft_plant.py (AircraftPlant.initialize / step / _publish): the
 *   parameter checks, the state, the order kick - servo limits - RK4 - outputs;
 * - gptc/aircraft.py (Aircraft.step): the loop over the sub-steps;
 * - gptc/disturbance.py (Disturbance.__call__ / jet): the terms switched off by a zero
 *   amplitude, the pulse window;
 * - gptc/events.py (Kick.due / apply, ServoLimits.apply): when the kick acts, the limits'
 *   clamps (Python's min / max) and their warnings, logged once per axis with fmi2Warning.
 */

#include <math.h>
#include <string.h>

#include "aircraftplant_variables.h"
#include "aircraftplant_laws.h"

typedef struct {
    double x[9];       /* alpha, beta, bank, wx, wy, wz, dx, dy, dz (AircraftPlant.x) */
    double applied[3]; /* the commands applied over the last step (AircraftPlant.applied) */
    int kicked;        /* Kick.done */
    int limited[3];    /* ServoLimits.limited: a limit has acted on dx, dy, dz */
} Memory;

#include "runtime.h"
#include "vehicle.h"

static const char *const SERVOS[3] = {"dx", "dy", "dz"};
static const int INITIAL[9] = {VR_alpha_0, VR_beta_0, VR_bank_0, VR_wx_0, VR_wy_0, VR_wz_0,
                               VR_dx_0, VR_dy_0, VR_dz_0};
static const int KICK[6] = {VR_kick_alpha, VR_kick_beta, VR_kick_bank, VR_kick_wx, VR_kick_wy,
                            VR_kick_wz};
static const int COMMANDS[3] = {VR_dx_c, VR_dy_c, VR_dz_c};
/* angle_outputs' out: alpha, alpha_d1..d3, beta, ..., bank, ... */
static const int ANGLES[12] = {VR_alpha, VR_alpha_d1, VR_alpha_d2, VR_alpha_d3, VR_beta,
                               VR_beta_d1, VR_beta_d2, VR_beta_d3, VR_bank, VR_bank_d1,
                               VR_bank_d2, VR_bank_d3};
static const int RATES_SERVOS[6] = {VR_wx, VR_wy, VR_wz, VR_dx, VR_dy, VR_dz};
static const int MOMENT_OUT[3] = {VR_Mdx, VR_Mdy, VR_Mdz};

/* the terms of gptc.disturbance.Disturbance, in its field order */
enum { M_CONST, M_SIN_AMP, M_SIN_FREQ, M_SIN_PHASE, M_COS_AMP, M_COS_FREQ, M_COS_PHASE,
       M_PULSE_AMP, M_PULSE_START, M_PULSE_WIDTH, M_TERMS };
#define MOMENT_VRS(a)                                                                          \
    {VR_Md##a##_const, VR_Md##a##_sin_amp, VR_Md##a##_sin_freq, VR_Md##a##_sin_phase,          \
     VR_Md##a##_cos_amp, VR_Md##a##_cos_freq, VR_Md##a##_cos_phase, VR_Md##a##_pulse_amp,      \
     VR_Md##a##_pulse_start, VR_Md##a##_pulse_width}
static const int MOMENT[3][M_TERMS] = {MOMENT_VRS(x), MOMENT_VRS(y), MOMENT_VRS(z)};

/* gptc.disturbance.harmonic of degree k (0: the value) of a sine / cosine term */
typedef void (*Harmonic)(double, double, double, double, double, double *);
static const Harmonic SIN[3] = {md_sin_k0, md_sin_k1, md_sin_k2};
static const Harmonic COS[3] = {md_cos_k0, md_cos_k1, md_cos_k2};

/* Python's min(a, b) and max(a, b): a unless b compares below / above it */
static double py_min(double a, double b) { return b < a ? b : a; }
static double py_max(double a, double b) { return b > a ? b : a; }

/* Disturbance.__call__: the moment of the axis at t */
static double moment(const State *s, int axis, double t) {
    const double *r = s->real;
    const int *v = MOMENT[axis];
    double d = r[v[M_CONST]], end;
    if (r[v[M_SIN_AMP]] != 0.0)
        SIN[0](d, r[v[M_SIN_AMP]], r[v[M_SIN_FREQ]], r[v[M_SIN_PHASE]], t, &d);
    if (r[v[M_COS_AMP]] != 0.0)
        COS[0](d, r[v[M_COS_AMP]], r[v[M_COS_FREQ]], r[v[M_COS_PHASE]], t, &d);
    if (r[v[M_PULSE_AMP]] != 0.0) {
        md_pulse_end(r[v[M_PULSE_START]], r[v[M_PULSE_WIDTH]], &end);
        if (r[v[M_PULSE_START]] <= t && t < end)
            md_add_pulse(d, r[v[M_PULSE_AMP]], &d);
    }
    return d;
}

/* Disturbance.jet(t, 2): the moment's normalised Taylor coefficients of degree 0..2 */
static void moment_jet(const State *s, int axis, double t, double out[3]) {
    const double *r = s->real;
    const int *v = MOMENT[axis];
    int k;
    out[0] = moment(s, axis, t);
    for (k = 1; k < 3; k++) {
        out[k] = 0.0;
        if (r[v[M_SIN_AMP]] != 0.0)
            SIN[k](out[k], r[v[M_SIN_AMP]], r[v[M_SIN_FREQ]], r[v[M_SIN_PHASE]], t, &out[k]);
        if (r[v[M_COS_AMP]] != 0.0)
            COS[k](out[k], r[v[M_COS_AMP]], r[v[M_COS_FREQ]], r[v[M_COS_PHASE]], t, &out[k]);
    }
}

/* AircraftPlant._publish: the outputs of the state x with the commands applied, at t */
static void publish(State *s, const double x[9], const double applied[3], double t) {
    double mdj[9], p[N_VEHICLE], out[12];
    int i;
    for (i = 0; i < 3; i++)
        moment_jet(s, i, t, mdj + 3 * i);
    vehicle_of(s, p);
    angle_outputs(x, applied, mdj, p, out);
    for (i = 0; i < 12; i++)
        s->real[ANGLES[i]] = out[i];
    for (i = 0; i < 6; i++)
        s->real[RATES_SERVOS[i]] = x[3 + i];
    for (i = 0; i < 3; i++)
        s->real[MOMENT_OUT[i]] = mdj[3 * i];
}

/* gptc.chain.check_substeps, Disturbance.__post_init__ (three axes), AircraftParameters,
 * ServoLimits.__init__; c may be NULL (quiet: block_initial_outputs) */
static int block_validate(const Instance *c, const State *s) {
    static const int limits[2] = {VR_delta_max, VR_delta_rate_max};
    int problems = 0, a, i, substeps = s->integer[INT_substeps];
    if (substeps < 1 || substeps > SUBSTEPS_MAX) {
        log_error(c, "ValueError: parameter substeps must be an integer in 1..%d, got %d",
                  SUBSTEPS_MAX, substeps);
        problems++;
    }
    for (a = 0; a < 3; a++) {
        for (i = 0; i < M_TERMS; i++)
            if (!isfinite(s->real[MOMENT[a][i]])) {
                log_error(c, "ValueError: disturbance parameter %s must be a finite number, "
                          "got %.17g", variable_name(MOMENT[a][i]), s->real[MOMENT[a][i]]);
                problems++;
            }
        if (s->real[MOMENT[a][M_PULSE_WIDTH]] < 0.0) {
            log_error(c, "ValueError: disturbance parameter %s must be >= 0, got %.17g",
                      variable_name(MOMENT[a][M_PULSE_WIDTH]), s->real[MOMENT[a][M_PULSE_WIDTH]]);
            problems++;
        }
    }
    problems += validate_vehicle(c, s);
    for (i = 0; i < 2; i++)
        if (!(s->real[limits[i]] >= 0.0)) {
            log_error(c, "ValueError: parameter %s must be >= 0 (0 = off), got %.17g",
                      variable_name(limits[i]), s->real[limits[i]]);
            problems++;
        }
    return problems;
}

/* AircraftPlant.initialize: the initial state, the kick pending unless its jump is zero
 * (Kick.done = not any(dx)), no limit acted yet; the outputs of t0 */
static void block_initialize(State *s) {
    Memory *m = &s->m;
    int i;
    memset(m, 0, sizeof *m);
    for (i = 0; i < 9; i++)
        m->x[i] = s->real[INITIAL[i]];
    m->kicked = 1;
    for (i = 0; i < 6; i++)
        if (s->real[KICK[i]] != 0.0)
            m->kicked = 0;
    publish(s, m->x, m->applied, s->start_time);
}

static void block_initial_outputs(State *s) {
    if (block_validate(NULL, s) == 0)
        block_initialize(s);
}

/* ServoLimits.apply: the commands applied over the step from t (into m->applied); 1 if a limit
 * acted for the first time on an axis (its warning logged) */
static int limit_commands(const Instance *c, State *s, double t) {
    Memory *m = &s->m;
    const double delta_max = s->real[VR_delta_max];
    double step_max, offset;
    int warned = 0, i;
    servo_step_max(s->real[VR_delta_rate_max], s->real[VR_tau], &step_max);
    for (i = 0; i < 3; i++) {
        const double cmd = s->real[COMMANDS[i]], delta = m->x[6 + i];
        double limited = cmd;
        if (step_max > 0.0) {
            servo_offset(limited, delta, &offset);
            servo_rate_limited(delta, py_max(-step_max, py_min(step_max, offset)), &limited);
        }
        if (delta_max > 0.0)
            limited = py_max(-delta_max, py_min(delta_max, limited));
        if (limited != cmd && !m->limited[i]) {
            m->limited[i] = 1;
            log_warning(c, "%s: servo limit active from t = %.6g s (command %.6g rad, applied "
                        "%.6g rad)", SERVOS[i], t, cmd, limited);
            warned = 1;
        }
        m->applied[i] = limited;
    }
    return warned;
}

/* AircraftPlant.step: the kick (Kick.due / apply), the servo limits, Aircraft.step (RK4
 * sub-steps, the moments at each stage's time), the outputs of t + h */
static int block_step(const Instance *c, State *s, double t, double h) {
    Memory *m = &s->m;
    const int substeps = s->integer[INT_substeps];
    double threshold, p[N_VEHICLE], times[4], md[3][3], next[9], t_end;
    int warned, k, j, a;
    if (!m->kicked) {
        kick_threshold(s->real[VR_kick_time], h, &threshold);
        if (t >= threshold) {
            double dx[9] = {0.0};
            for (j = 0; j < 6; j++)
                dx[j] = s->real[KICK[j]];
            kick_apply(m->x, dx, next);
            memcpy(m->x, next, sizeof next);
            m->kicked = 1;
        }
    }
    warned = limit_commands(c, s, t);
    vehicle_of(s, p);
    for (k = 0; k < substeps; k++) {
        substep_times(t, h, (double)substeps, (double)k, times);
        for (j = 0; j < 3; j++)
            for (a = 0; a < 3; a++)
                md[j][a] = moment(s, a, times[1 + j]);
        rk4_substep(p, times[0], m->x, m->applied, md[0], md[1], md[2], next);
        memcpy(m->x, next, sizeof next);
    }
    step_end(t, h, &t_end);
    publish(s, m->x, m->applied, t_end);
    return warned;
}

static int block_valid_state(const State *s) {
    const Memory *m = &s->m;
    int i;
    if (m->kicked != 0 && m->kicked != 1)
        return 0;
    for (i = 0; i < 9; i++)
        if (!isfinite(m->x[i]))
            return 0;
    for (i = 0; i < 3; i++)
        if (!isfinite(m->applied[i]) || (m->limited[i] != 0 && m->limited[i] != 1))
            return 0;
    return 1;
}

#include "runtime.c"
