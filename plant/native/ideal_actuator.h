/* C twin of plant/actuators/ideal.py: tau = sat(command, +-tau_max), lossless. */
#ifndef PA_IDEAL_ACTUATOR_H
#define PA_IDEAL_ACTUATOR_H

#include "actuator.h"

typedef struct {
    double tau_max;
    ActuatorOutputs out;
} IdealActuator;

void ideal_actuator_init(IdealActuator *a, double tau_max);
void ideal_actuator_step(IdealActuator *a, double command, double omega);

#endif
