/* C twin of plant/actuators/base.py: the outputs every joint-1 actuator exposes. */
#ifndef PA_ACTUATOR_H
#define PA_ACTUATOR_H

typedef struct {
    double tau;      /* torque applied to joint 1, N.m */
    double current;  /* motor current, A */
    double voltage;  /* motor terminal voltage, V */
    double power;    /* power drawn from the supply, W */
} ActuatorOutputs;

#endif
