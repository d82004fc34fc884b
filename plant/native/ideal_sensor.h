/* C twin of plant/sensors/ideal.py: the measurement is the plant's value at the sample. */
#ifndef PA_IDEAL_SENSOR_H
#define PA_IDEAL_SENSOR_H

#include "sensor.h"

typedef struct {
    double measured[SENSOR_VALUES];
} IdealSensor;

/* Outputs at the start: the start inputs; a step: the inputs at its start, held. */
void ideal_sensor_measure(IdealSensor *s, const double q[SENSOR_JOINTS],
                          const double qd[SENSOR_JOINTS]);

#endif
