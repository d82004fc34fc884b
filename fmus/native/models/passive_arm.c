/* PassiveArm: the native twin of fmus/models/passive_arm.py over plant/native/simulator.c.
 * The refusals' texts are the Python core's ValueError texts, values printed as Python's
 * python_repr() prints them. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_variables.h"
#include "python_repr.h"
#include "simulator.h"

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
    char a[PYTHON_REPR_SIZE];
    switch (status) {
    case SIMULATOR_BAD_T:
        return model_error(message, "t = %s must be finite", python_repr(t, a));
    case SIMULATOR_BAD_TAU1:
        return model_error(message, "tau1 = %s must be finite", python_repr(v->tau1, a));
    case SIMULATOR_BAD_BRAKE2:
        return model_error(message, "brake2 = %s must be in [0, 1]", python_repr(v->brake2, a));
    case SIMULATOR_BAD_BRAKE3:
        return model_error(message, "brake3 = %s must be in [0, 1]", python_repr(v->brake3, a));
    default:
        return model_error(message, "payload_mass = %s must be finite and >= 0",
                           python_repr(v->payload_mass, a));
    }
}

static int initialize(void *core, void *values, double start_time, ModelMessage *message)
{
    ModelValues *v = values;
    PassiveArmSimulator *s = core;
    const double q0[3] = {v->q1_0, v->q2_0, v->q3_0};
    const double qd0[3] = {v->qd1_0, v->qd2_0, v->qd3_0};
    SimulatorStatus status;
    char a[PYTHON_REPR_SIZE];
    if (v->brake2_capacity < 0.0)
        return model_error(message, "parameter brake2_capacity = %s must be >= 0 "
                           "(0: ideal brake)", python_repr(v->brake2_capacity, a));
    if (v->brake3_capacity < 0.0)
        return model_error(message, "parameter brake3_capacity = %s must be >= 0 "
                           "(0: ideal brake)", python_repr(v->brake3_capacity, a));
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
    char a[PYTHON_REPR_SIZE], b[PYTHON_REPR_SIZE], c[PYTHON_REPR_SIZE], d[PYTHON_REPR_SIZE],
        e[PYTHON_REPR_SIZE], f[PYTHON_REPR_SIZE], g[PYTHON_REPR_SIZE];
    const SimulatorStatus status = simulator_step(s, t, dt, v->tau1, v->brake2, v->brake3,
                                                  v->payload_mass);
    switch (status) {
    case SIMULATOR_OK:
        write_outputs(s, v);
        return MODEL_OK;
    case SIMULATOR_BAD_DT:
        return model_error(message, "dt = %s must be finite and > 0", python_repr(dt, a));
    case SIMULATOR_STEP_TOO_SHORT:
        return model_error(message, "internal_step = %s s is larger than the communication "
                           "step dt = %s s", python_repr(s->internal_step, a), python_repr(dt, b));
    case SIMULATOR_TOO_MANY_STEPS:
        return model_error(message, "internal_step = %s s would take %.0f RK4 steps for "
                           "this communication step of %s s (at most %d); use a "
                           "larger internal_step or shorter steps", python_repr(s->internal_step, a),
                           simulator_internal_steps(s, dt), python_repr(dt, b),
                           SIMULATOR_MAX_INTERNAL_STEPS);
    case SIMULATOR_DIVERGED:
        return model_error(message, "the motion diverged by t = %s s: q = (%s, %s, %s), "
                           "qd = (%s, %s, %s) (non-finite energy)", python_repr(t + dt, a),
                           python_repr(s->y[0], b), python_repr(s->y[1], c), python_repr(s->y[2], d),
                           python_repr(s->y[3], e), python_repr(s->y[4], f), python_repr(s->y[5], g));
    default:
        return refuse_input(status, v, t, message);
    }
}

const ModelClass MODEL = {"PassiveArm", sizeof(ModelValues), sizeof(PassiveArmSimulator),
                          MODEL_VARIABLES, MODEL_N_VARIABLES, initialize, do_step};
