/* DCMotor: the native twin of fmus/models/dc_motor.py (ActuatorSlave over
 * plant/actuators/dc_motor.py), over plant/native/dc_motor.c. The refusal of too many
 * substeps is the Python core's ValueError text, values printed as python_repr() prints them. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_variables.h"
#include "python_repr.h"
#include "dc_motor.h"


static void write_outputs(const DcMotor *d, ModelValues *v)
{
    v->tau = d->out.tau;
    v->current = d->out.current;
    v->voltage = d->out.voltage;
    v->power = d->out.power;
}

static int initialize(void *core, void *values, double start_time, ModelMessage *message)
{
    ModelValues *v = values;
    MotorParameters m;
    m.resistance = v->resistance;
    m.inductance = v->inductance;
    m.torque_constant = v->torque_constant;
    m.back_emf_constant = v->back_emf_constant;
    m.rotor_inertia = v->rotor_inertia;
    m.gear_ratio = v->gear_ratio;
    m.gear_efficiency = v->gear_efficiency;
    m.voltage_max = v->voltage_max;
    m.current_max = v->current_max;
    m.current_rated = v->current_rated;
    m.friction_coulomb = v->friction_coulomb;
    m.friction_viscous = v->friction_viscous;
    m.gear_stiffness = v->gear_stiffness;
    m.gear_damping = v->gear_damping;
    m.backlash = v->backlash;
    dc_motor_init(core, &m, v->max_substep);
    dc_motor_initialize(core, v->command, v->omega, v->q);
    write_outputs(core, v);
    return MODEL_OK;
}

static int do_step(void *core, void *values, double t, double dt, ModelMessage *message)
{
    ModelValues *v = values;
    DcMotor *d = core;
    char a[PYTHON_REPR_SIZE], b[PYTHON_REPR_SIZE];
    switch (dc_motor_step(d, dt, v->command, v->omega, v->q)) {
    case DC_MOTOR_OK:
        break;
    case DC_MOTOR_BAD_STEP:
        return model_error(message, "DCMotor: step dt = %s must be finite and > 0",
                           python_repr(dt, a));
    case DC_MOTOR_TOO_MANY_SUBSTEPS:
        return model_error(message, "DCMotor: max_substep = %s s would take %.0f substeps "
                           "for a step of %s s (at most %d); use a larger max_substep or "
                           "shorter steps", python_repr(d->max_substep, a),
                           dc_motor_substeps(d, dt), python_repr(dt, b), DC_MOTOR_MAX_SUBSTEPS);
    default:
        return model_error(message, "DCMotor: the motor's discretisation over a substep of "
                           "%s s is not finite (its parameters overflow)",
                           python_repr(dt / dc_motor_substeps(d, dt), a));
    }
    write_outputs(d, v);
    return MODEL_OK;
}

const ModelClass MODEL = {"DCMotor", sizeof(ModelValues), sizeof(DcMotor), MODEL_VARIABLES,
                          MODEL_N_VARIABLES, initialize, do_step};
