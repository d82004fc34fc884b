#include "ideal_actuator.h"

void ideal_actuator_init(IdealActuator *a, double tau_max)
{
    a->tau_max = tau_max;
    a->out.tau = a->out.current = a->out.voltage = a->out.power = 0.0;
}

void ideal_actuator_step(IdealActuator *a, double command, double omega)
{
    /* max(-tau_max, min(tau_max, command)) as in Python */
    const double upper = command < a->tau_max ? command : a->tau_max;
    a->out.tau = upper > -a->tau_max ? upper : -a->tau_max;
    a->out.power = a->out.tau * omega;
}
