/* C twin of plant/sensors/encoder.py (see encoder_sensor.h): the same operations in the
 * same order, so the readings and estimates are the Python's bit for bit. */
#include "encoder_sensor.h"

#include <math.h>

void encoder_sensor_init(EncoderSensor *e, const int32_t counts[SENSOR_JOINTS],
                         int32_t speed_estimate, double speed_cutoff, double noise_std,
                         int32_t noise_seed, int32_t delay_samples)
{
    int i;
    for (i = 0; i < SENSOR_JOINTS; i++)
        e->resolution[i] = DISTURBANCE_TWO_PI / (double)counts[i];
    e->speed_estimate = speed_estimate;
    e->speed_cutoff = speed_cutoff;
    e->noise_std = noise_std;
    e->delay_samples = delay_samples;
    disturbance_random_init(&e->noise, noise_std, (uint64_t)noise_seed);
    e->started = 0;
    e->period = 0.0;
    e->head = 0;
    for (i = 0; i < SENSOR_JOINTS; i++)
        e->previous[i] = e->speed[i] = 0.0;
}

static int readings(EncoderSensor *e, const double q[SENSOR_JOINTS], int noisy,
                    double out[SENSOR_JOINTS], EncoderSensorFault *fault)
{
    const int draw = noisy && e->noise_std != 0.0;
    int i;
    for (i = 0; i < SENSOR_JOINTS; i++) {
        const double x = draw ? q[i] + disturbance_random_draw(&e->noise) : q[i];
        const double delta = e->resolution[i];
        const double count = x / delta;
        double whole;
        if (!(fabs(count) < ENCODER_SENSOR_MAX_COUNT)) {
            fault->joint = i + 1;
            fault->angle = q[i];
            fault->count = count;
            return 1;
        }
        whole = floor(count);
        /* Python's math.floor returns the int 0 for -0.0, and 0 * delta is +0.0. */
        if (whole == 0.0)
            whole = 0.0;
        out[i] = whole * delta;
    }
    return 0;
}

int encoder_sensor_initialize(EncoderSensor *e, const double q[SENSOR_JOINTS],
                              const double qd[SENSOR_JOINTS], EncoderSensorFault *fault)
{
    double angles[SENSOR_JOINTS];
    int i;
    if (readings(e, q, 0, angles, fault))
        return 1;
    for (i = 0; i < SENSOR_JOINTS; i++) {
        e->measured[i] = angles[i];
        e->measured[SENSOR_JOINTS + i] = qd[i];
        e->previous[i] = e->speed[i] = 0.0;
    }
    disturbance_random_reset(&e->noise);
    e->started = 0;
    e->period = 0.0;
    e->head = 0;
    return 0;
}

int encoder_sensor_step(EncoderSensor *e, double dt, const double q[SENSOR_JOINTS],
                        const double qd[SENSOR_JOINTS], EncoderSensorFault *fault)
{
    double angles[SENSOR_JOINTS], speeds[SENSOR_JOINTS], sample[SENSOR_VALUES];
    int i, k;
    if (readings(e, q, 1, angles, fault))
        return 1;
    if (!e->started) {
        for (i = 0; i < SENSOR_JOINTS; i++)
            speeds[i] = qd[i];
    } else if (e->speed_estimate == ENCODER_SENSOR_PLAIN) {
        for (i = 0; i < SENSOR_JOINTS; i++)
            speeds[i] = (angles[i] - e->previous[i]) / e->period;
    } else {
        const double x = DISTURBANCE_TWO_PI * e->speed_cutoff * e->period;
        const double a = exp(-x), b = -expm1(-x);
        for (i = 0; i < SENSOR_JOINTS; i++)
            speeds[i] = a * e->speed[i] + b * ((angles[i] - e->previous[i]) / e->period);
    }
    for (i = 0; i < SENSOR_JOINTS; i++) {
        e->previous[i] = angles[i];
        e->speed[i] = speeds[i];
        sample[i] = angles[i];
        sample[SENSOR_JOINTS + i] = speeds[i];
    }
    e->period = dt;
    if (!e->started) {
        /* The line starts full of the first measurement (Python: [sample] * delay). */
        for (k = 0; k < e->delay_samples; k++)
            for (i = 0; i < SENSOR_VALUES; i++)
                e->line[k][i] = sample[i];
        e->head = 0;
        e->started = 1;
    }
    if (e->delay_samples > 0) {
        /* FIFO of delay_samples: the oldest goes out, the new one takes its place. */
        for (i = 0; i < SENSOR_VALUES; i++) {
            const double oldest = e->line[e->head][i];
            e->line[e->head][i] = sample[i];
            sample[i] = oldest;
        }
        e->head = (e->head + 1) % e->delay_samples;
    }
    for (i = 0; i < SENSOR_VALUES; i++)
        e->measured[i] = sample[i];
    return 0;
}
