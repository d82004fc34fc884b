/* C twin of plant/sensors/ideal.py (see ideal_sensor.h). */
#include "ideal_sensor.h"

void ideal_sensor_measure(IdealSensor *s, const double q[SENSOR_JOINTS],
                          const double qd[SENSOR_JOINTS])
{
    int i;
    for (i = 0; i < SENSOR_JOINTS; i++) {
        s->measured[i] = q[i];
        s->measured[SENSOR_JOINTS + i] = qd[i];
    }
}
