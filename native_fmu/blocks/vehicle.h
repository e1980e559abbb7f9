/*
 * vehicle.h: the vehicle parameters both native aircraft blocks declare (gptc_fmi/vehicle.py
 * declare_vehicle: the fields of gptc.aircraft.AircraftParameters), inlined into their glue
 * (native_fmu/catalog.py) after the block's variables header and its generated header (which
 * defines VEHICLE_VRS, their value references in the order of gptc.aircraft_symbolic.PARAMS,
 * and the traced inertia_determinant).
 */

#ifndef GPTC_NATIVE_VEHICLE_H
#define GPTC_NATIVE_VEHICLE_H

static const int VEHICLE[N_VEHICLE] = VEHICLE_VRS;

/* gptc_fmi.vehicle.vehicle_of: the parameter vector p of the traced functions */
static void vehicle_of(const State *s, double p[N_VEHICLE]) {
    int i;
    for (i = 0; i < N_VEHICLE; i++)
        p[i] = s->real[VEHICLE[i]];
}

/* gptc.aircraft.AircraftParameters.__post_init__, stage by stage as the Python raises its
 * first problem (one Error line per problem of the first stage that has any; c may be NULL:
 * quiet); the number of problems */
static int validate_vehicle(const Instance *c, const State *s) {
    static const int positive[7] = {VR_S, VR_L, VR_Jxx, VR_Jyy, VR_Jzz, VR_qbar, VR_tau};
    static const int control[3] = {VR_Cmx_delta, VR_Cmy_delta, VR_Cmz_delta};
    double det;
    int problems = 0, i;
    for (i = 0; i < N_VEHICLE; i++)
        if (!isfinite(s->real[VEHICLE[i]])) {
            log_error(c, "ValueError: parameter %s must be a finite number, got %.17g",
                      variable_name(VEHICLE[i]), s->real[VEHICLE[i]]);
            problems++;
        }
    if (problems)
        return problems;
    for (i = 0; i < 7; i++)
        if (s->real[positive[i]] <= 0.0) {
            log_error(c, "ValueError: parameter %s must be > 0, got %.17g",
                      variable_name(positive[i]), s->real[positive[i]]);
            problems++;
        }
    if (problems)
        return problems;
    inertia_determinant(s->real[VR_Jxx], s->real[VR_Jxy], s->real[VR_Jyy], &det);
    if (det <= 0.0) {
        log_error(c, "ValueError: inertia not positive definite: Jxx*Jyy - Jxy^2 = %.17g <= 0",
                  det);
        return 1;
    }
    for (i = 0; i < 3; i++)
        if (s->real[control[i]] == 0.0) {
            log_error(c, "ValueError: parameter %s must be non-zero (no control authority)",
                      variable_name(control[i]));
            problems++;
        }
    return problems;
}

#endif /* GPTC_NATIVE_VEHICLE_H */
