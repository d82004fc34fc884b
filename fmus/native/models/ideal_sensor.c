/* IdealSensor: the native twin of fmus/models/ideal_sensor.py. */
#include "model_variables.h"
#include "ideal_sensor.h"

static void measure(IdealSensor *s, ModelValues *v)
{
    const double q[SENSOR_JOINTS] = {v->q1, v->q2, v->q3};
    const double qd[SENSOR_JOINTS] = {v->qd1, v->qd2, v->qd3};
    ideal_sensor_measure(s, q, qd);
    v->q1_meas = s->measured[0];
    v->q2_meas = s->measured[1];
    v->q3_meas = s->measured[2];
    v->qd1_meas = s->measured[3];
    v->qd2_meas = s->measured[4];
    v->qd3_meas = s->measured[5];
}

static int initialize(void *core, void *values, double start_time, ModelMessage *message)
{
    measure(core, values);
    return MODEL_OK;
}

static int do_step(void *core, void *values, double t, double dt, ModelMessage *message)
{
    measure(core, values);
    return MODEL_OK;
}

const ModelClass MODEL = {"IdealSensor", sizeof(ModelValues), sizeof(IdealSensor),
                          MODEL_VARIABLES, MODEL_N_VARIABLES, initialize, do_step};
