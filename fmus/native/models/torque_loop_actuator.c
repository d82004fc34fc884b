/* TorqueLoopActuator: the native twin of fmus/models/torque_loop_actuator.py
 * (ActuatorSlave over plant/actuators/torque_loop.py), over plant/native/torque_loop.c.
 * The motor behind the loop has RE40_HD160's constants but for the six declared ones. */
#include <math.h>

#include "model_variables.h"
#include "torque_loop.h"

static void write_outputs(const TorqueLoop *t, ModelValues *v)
{
    v->tau = t->out.tau;
    v->current = t->out.current;
    v->voltage = t->out.voltage;
    v->power = t->out.power;
}

static int initialize(void *core, void *values, double start_time, ModelMessage *message)
{
    ModelValues *v = values;
    MotorParameters m;
    motor_defaults(&m);
    m.resistance = v->resistance;
    m.inductance = v->inductance;
    m.torque_constant = v->torque_constant;
    m.back_emf_constant = v->back_emf_constant;
    m.gear_ratio = v->gear_ratio;
    m.gear_efficiency = v->gear_efficiency;
    /* Python's wn ** 2 raises OverflowError where C's pow gives inf. */
    if (!isfinite(pow(v->natural_frequency, 2.0)))
        return model_error(message, "TorqueLoopActuator: natural_frequency = %g rad/s: "
                           "its square overflows", v->natural_frequency);
    torque_loop_init(core, v->natural_frequency, v->damping_ratio, v->tau_max, &m);
    write_outputs(core, v);
    return MODEL_OK;
}

static int do_step(void *core, void *values, double t, double dt, ModelMessage *message)
{
    ModelValues *v = values;
    TorqueLoop *loop = core;
    switch (torque_loop_step(loop, dt, v->command, v->omega)) {
    case TORQUE_LOOP_OK:
        break;
    case TORQUE_LOOP_BAD_STEP:
        return model_error(message, "TorqueLoopActuator: step dt = %g must be finite "
                           "and > 0", dt);
    default:
        return model_error(message, "TorqueLoopActuator: the loop's discretisation for a "
                           "step of %g s is not finite (natural_frequency = %g "
                           "rad/s, damping_ratio = %g)", dt, v->natural_frequency,
                           v->damping_ratio);
    }
    write_outputs(loop, v);
    return MODEL_OK;
}

const ModelClass MODEL = {"TorqueLoopActuator", sizeof(ModelValues), sizeof(TorqueLoop),
                          MODEL_VARIABLES, MODEL_N_VARIABLES, initialize, do_step};
