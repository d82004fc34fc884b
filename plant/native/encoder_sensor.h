/* C twin of plant/sensors/encoder.py: quantised angles, speeds by a filtered or plain
 * difference of the readings, noise from the project's random stream (disturbance.h, the
 * same draws as the Python) and a transport delay of whole samples. The delay line is a
 * fixed array, so the struct is plain data and an FMU state is its copy. */
#ifndef PA_ENCODER_SENSOR_H
#define PA_ENCODER_SENSOR_H

#include <stdint.h>

#include "disturbance.h"
#include "sensor.h"

/* plant.sensors.encoder.MAX_DELAY_SAMPLES */
#define ENCODER_SENSOR_MAX_DELAY 100
/* plant.sensors.encoder.MAX_COUNT: 2^53 */
#define ENCODER_SENSOR_MAX_COUNT 9007199254740992.0

enum { ENCODER_SENSOR_FILTERED = 0, ENCODER_SENSOR_PLAIN = 1 };

typedef struct {
    double resolution[SENSOR_JOINTS];      /* 2 pi / counts per revolution */
    int32_t speed_estimate;
    double speed_cutoff;                   /* Hz */
    double noise_std;                      /* rad */
    int32_t delay_samples;
    DisturbanceRandom noise;
    int32_t started;                       /* the first sample was taken */
    double period;                         /* s since the previous sample */
    double previous[SENSOR_JOINTS];        /* readings of the previous sample */
    double speed[SENSOR_JOINTS];           /* estimates of the previous sample */
    double line[ENCODER_SENSOR_MAX_DELAY][SENSOR_VALUES];
    int32_t head;                          /* oldest sample of the delay line */
    double measured[SENSOR_VALUES];
} EncoderSensor;

/* Why a reading was refused: the joint (1..3), its angle and its count. */
typedef struct {
    int joint;
    double angle, count;
} EncoderSensorFault;

void encoder_sensor_init(EncoderSensor *e, const int32_t counts[SENSOR_JOINTS],
                         int32_t speed_estimate, double speed_cutoff, double noise_std,
                         int32_t noise_seed, int32_t delay_samples);
/* The outputs at the start (readings without noise, the start speeds), no sample yet;
 * 1 with `fault` set when a reading is out of range, else 0. */
int encoder_sensor_initialize(EncoderSensor *e, const double q[SENSOR_JOINTS],
                              const double qd[SENSOR_JOINTS], EncoderSensorFault *fault);
/* The sample at the start of a step of `dt` s; 1 with `fault` set as above, else 0. */
int encoder_sensor_step(EncoderSensor *e, double dt, const double q[SENSOR_JOINTS],
                        const double qd[SENSOR_JOINTS], EncoderSensorFault *fault);

#endif
