/* PassiveArm: the native twin of fmus/models/passive_arm.py over plant/native/simulator.c.
 * The refusals' texts are the Python core's ValueError texts, values printed as Python's
 * repr() prints them. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_variables.h"
#include "simulator.h"

#define REPR_SIZE 32

/* repr(x) of a Python float: the shortest digits that read back as x, in fixed notation
 * for decimal exponents -4 .. 15 (with ".0" when whole), else d.ddde+XX. */
static const char *repr(double x, char out[REPR_SIZE])
{
    char buffer[REPR_SIZE], digits[20];
    const char *p;
    int precision, exponent, n = 0, i, at = 0;
    if (isnan(x))
        return strcpy(out, "nan");
    if (isinf(x))
        return strcpy(out, x > 0.0 ? "inf" : "-inf");
    if (x == 0.0)
        return strcpy(out, signbit(x) ? "-0.0" : "0.0");
    for (precision = 1; precision < 17; precision++) {
        snprintf(buffer, sizeof buffer, "%.*e", precision - 1, x);
        if (strtod(buffer, NULL) == x)
            break;
    }
    snprintf(buffer, sizeof buffer, "%.*e", precision - 1, x);
    p = buffer;
    if (*p == '-')
        out[at++] = *p++;
    for (; *p != 'e'; p++)
        if (*p != '.')
            digits[n++] = *p;
    exponent = atoi(p + 1);
    while (n > 1 && digits[n - 1] == '0')
        n--;
    if (exponent < -4 || exponent >= 16) {
        out[at++] = digits[0];
        if (n > 1) {
            out[at++] = '.';
            for (i = 1; i < n; i++)
                out[at++] = digits[i];
        }
        snprintf(out + at, (size_t)(REPR_SIZE - at), "e%c%02d", exponent < 0 ? '-' : '+',
                 abs(exponent));
        return out;
    }
    if (exponent < 0) {
        out[at++] = '0';
        out[at++] = '.';
        for (i = -1; i > exponent; i--)
            out[at++] = '0';
        for (i = 0; i < n; i++)
            out[at++] = digits[i];
    } else {
        for (i = 0; i <= exponent; i++)
            out[at++] = i < n ? digits[i] : '0';
        out[at++] = '.';
        if (n <= exponent + 1)
            out[at++] = '0';
        for (i = exponent + 1; i < n; i++)
            out[at++] = digits[i];
    }
    out[at] = '\0';
    return out;
}

static void write_outputs(const PassiveArmSimulator *s, ModelValues *v)
{
    v->q1 = s->y[0];
    v->q2 = s->y[1];
    v->q3 = s->y[2];
    v->qd1 = s->y[3];
    v->qd2 = s->y[4];
    v->qd3 = s->y[5];
    v->qdd1 = s->qdd[0];
    v->qdd2 = s->qdd[1];
    v->qdd3 = s->qdd[2];
    v->brake2_torque = s->brake2_torque;
    v->brake3_torque = s->brake3_torque;
    simulator_tip(s, &v->x_tip, &v->y_tip);
    v->energy = s->energy;
}

static int refuse_input(SimulatorStatus status, const ModelValues *v, double t,
                        ModelMessage *message)
{
    char a[REPR_SIZE];
    switch (status) {
    case SIMULATOR_BAD_T:
        return model_error(message, "t = %s must be finite", repr(t, a));
    case SIMULATOR_BAD_TAU1:
        return model_error(message, "tau1 = %s must be finite", repr(v->tau1, a));
    case SIMULATOR_BAD_BRAKE2:
        return model_error(message, "brake2 = %s must be in [0, 1]", repr(v->brake2, a));
    case SIMULATOR_BAD_BRAKE3:
        return model_error(message, "brake3 = %s must be in [0, 1]", repr(v->brake3, a));
    default:
        return model_error(message, "payload_mass = %s must be finite and >= 0",
                           repr(v->payload_mass, a));
    }
}

static int initialize(void *core, void *values, double start_time, ModelMessage *message)
{
    ModelValues *v = values;
    PassiveArmSimulator *s = core;
    const double q0[3] = {v->q1_0, v->q2_0, v->q3_0};
    const double qd0[3] = {v->qd1_0, v->qd2_0, v->qd3_0};
    SimulatorStatus status;
    char a[REPR_SIZE];
    if (v->brake2_capacity < 0.0)
        return model_error(message, "parameter brake2_capacity = %s must be >= 0 "
                           "(0: ideal brake)", repr(v->brake2_capacity, a));
    if (v->brake3_capacity < 0.0)
        return model_error(message, "parameter brake3_capacity = %s must be >= 0 "
                           "(0: ideal brake)", repr(v->brake3_capacity, a));
    /* A capacity of 0 is an ideal brake, as in the Python FMU's _capacity. */
    simulator_init(s, v->l1, v->l2, v->l3, v->m1, v->m2, v->m3, v->g, v->inclination,
                   v->brake2_capacity == 0.0 ? HUGE_VAL : v->brake2_capacity,
                   v->brake3_capacity == 0.0 ? HUGE_VAL : v->brake3_capacity,
                   v->f_uncertainty, v->b_uncertainty, v->uncertainty_period,
                   v->friction_viscous, v->friction_coulomb, v->friction_smoothing_speed,
                   v->disturbance_std, (uint64_t)v->disturbance_seed,
                   v->hf_disturbance_amplitude, v->hf_disturbance_frequency,
                   v->internal_step);
    simulator_reset(s, q0, qd0);
    /* Outputs exact at initialisation: the engaged brakes lock, nothing moves. */
    status = simulator_initialize(s, start_time, v->tau1, v->brake2, v->brake3,
                                  v->payload_mass);
    if (status != SIMULATOR_OK)
        return refuse_input(status, v, start_time, message);
    write_outputs(s, v);
    return MODEL_OK;
}

static int do_step(void *core, void *values, double t, double dt, ModelMessage *message)
{
    ModelValues *v = values;
    PassiveArmSimulator *s = core;
    char a[REPR_SIZE], b[REPR_SIZE], c[REPR_SIZE], d[REPR_SIZE], e[REPR_SIZE],
        f[REPR_SIZE], g[REPR_SIZE];
    const SimulatorStatus status = simulator_step(s, t, dt, v->tau1, v->brake2, v->brake3,
                                                  v->payload_mass);
    switch (status) {
    case SIMULATOR_OK:
        write_outputs(s, v);
        return MODEL_OK;
    case SIMULATOR_BAD_DT:
        return model_error(message, "dt = %s must be finite and > 0", repr(dt, a));
    case SIMULATOR_STEP_TOO_SHORT:
        return model_error(message, "internal_step = %s s is larger than the communication "
                           "step dt = %s s", repr(s->internal_step, a), repr(dt, b));
    case SIMULATOR_TOO_MANY_STEPS:
        return model_error(message, "internal_step = %s s would take %.0f RK4 steps for "
                           "this communication step of %s s (at most %d); use a "
                           "larger internal_step or shorter steps", repr(s->internal_step, a),
                           simulator_internal_steps(s, dt), repr(dt, b),
                           SIMULATOR_MAX_INTERNAL_STEPS);
    case SIMULATOR_DIVERGED:
        return model_error(message, "the motion diverged by t = %s s: q = (%s, %s, %s), "
                           "qd = (%s, %s, %s) (non-finite energy)", repr(t + dt, a),
                           repr(s->y[0], b), repr(s->y[1], c), repr(s->y[2], d),
                           repr(s->y[3], e), repr(s->y[4], f), repr(s->y[5], g));
    default:
        return refuse_input(status, v, t, message);
    }
}

const ModelClass MODEL = {"PassiveArm", sizeof(ModelValues), sizeof(PassiveArmSimulator),
                          MODEL_VARIABLES, MODEL_N_VARIABLES, initialize, do_step};
