/* C twin of plant/sensors/base.py: what every joint sensor measures. */
#ifndef PA_SENSOR_H
#define PA_SENSOR_H

#define SENSOR_JOINTS 3
/* The measured q1, q2, q3 (rad) and qd1, qd2, qd3 (rad/s), in the Python's order. */
#define SENSOR_VALUES (2 * SENSOR_JOINTS)

#endif
