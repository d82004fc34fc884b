/* EncoderSensor: the native twin of fmus/models/encoder_sensor.py over
 * plant/native/encoder_sensor.c. The refusal's text is the Python core's ValueError text
 * (its numbers printed with %.17g, as the Python formats them). */
#include "model_variables.h"
#include "encoder_sensor.h"

static void write_outputs(const EncoderSensor *e, ModelValues *v)
{
    v->q1_meas = e->measured[0];
    v->q2_meas = e->measured[1];
    v->q3_meas = e->measured[2];
    v->qd1_meas = e->measured[3];
    v->qd2_meas = e->measured[4];
    v->qd3_meas = e->measured[5];
}

static int refuse(const EncoderSensorFault *f, ModelMessage *message)
{
    return model_error(message, "EncoderSensor: input q%d = %.17g rad is %.17g counts of "
                       "joint %d's encoder, beyond the %.17g a reading can hold", f->joint,
                       f->angle, f->count, f->joint, ENCODER_SENSOR_MAX_COUNT);
}

static int initialize(void *core, void *values, double start_time, ModelMessage *message)
{
    ModelValues *v = values;
    EncoderSensor *e = core;
    const int32_t counts[SENSOR_JOINTS] = {v->counts_per_rev_1, v->counts_per_rev_2,
                                           v->counts_per_rev_3};
    const double q[SENSOR_JOINTS] = {v->q1, v->q2, v->q3};
    const double qd[SENSOR_JOINTS] = {v->qd1, v->qd2, v->qd3};
    EncoderSensorFault fault;
    encoder_sensor_init(e, counts, v->speed_estimate, v->speed_cutoff, v->noise_std,
                        v->noise_seed, v->delay_samples);
    if (encoder_sensor_initialize(e, q, qd, &fault))
        return refuse(&fault, message);
    write_outputs(e, v);
    return MODEL_OK;
}

static int do_step(void *core, void *values, double t, double dt, ModelMessage *message)
{
    ModelValues *v = values;
    EncoderSensor *e = core;
    const double q[SENSOR_JOINTS] = {v->q1, v->q2, v->q3};
    const double qd[SENSOR_JOINTS] = {v->qd1, v->qd2, v->qd3};
    EncoderSensorFault fault;
    if (encoder_sensor_step(e, dt, q, qd, &fault))
        return refuse(&fault, message);
    write_outputs(e, v);
    return MODEL_OK;
}

const ModelClass MODEL = {"EncoderSensor", sizeof(ModelValues), sizeof(EncoderSensor),
                          MODEL_VARIABLES, MODEL_N_VARIABLES, initialize, do_step};
