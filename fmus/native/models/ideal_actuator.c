/* IdealActuator: the native twin of fmus/models/ideal_actuator.py. */
#include "model_variables.h"
#include "ideal_actuator.h"

static int initialize(void *core, void *values, double start_time, ModelMessage *message)
{
    ModelValues *v = values;
    ideal_actuator_init(core, v->tau_max);
    v->tau = v->current = v->voltage = v->power = 0.0;
    return MODEL_OK;
}

static int do_step(void *core, void *values, double t, double dt, ModelMessage *message)
{
    ModelValues *v = values;
    IdealActuator *a = core;
    ideal_actuator_step(a, v->command, v->omega);
    v->tau = a->out.tau;
    v->current = a->out.current;
    v->voltage = a->out.voltage;
    v->power = a->out.power;
    return MODEL_OK;
}

const ModelClass MODEL = {"IdealActuator", sizeof(ModelValues), sizeof(IdealActuator),
                          MODEL_VARIABLES, MODEL_N_VARIABLES, initialize, do_step};
