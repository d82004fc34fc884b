/* C twin of plant/actuators/motor.py (MotorParameters, RE40_HD160); the derived constants
 * are computed with the properties' operations, in their order. */
#include <math.h>

#include "motor.h"

void motor_defaults(MotorParameters *m)
{
    m->resistance = 1.16;
    m->inductance = 0.33e-3;
    m->torque_constant = 60.3e-3;
    m->back_emf_constant = 60.3e-3;
    m->rotor_inertia = 142e-7;
    m->gear_ratio = 160.0;
    m->gear_efficiency = 0.75;
    m->voltage_max = 48.0;
    m->current_max = 12.0;
    m->current_rated = 3.2;
    m->friction_coulomb = 0.8;
    m->friction_viscous = 0.5;
    m->gear_stiffness = 2.5e4;
    m->gear_damping = 5.0;
    m->backlash = 0.0;
}

double motor_torque_per_ampere(const MotorParameters *m)
{
    return m->gear_efficiency * m->gear_ratio * m->torque_constant;
}

double motor_back_emf_per_joint_speed(const MotorParameters *m)
{
    return m->back_emf_constant * m->gear_ratio;
}

double motor_reflected_inertia(const MotorParameters *m)
{
    return m->rotor_inertia * pow(m->gear_ratio, 2.0);
}

double motor_electrical_time_constant(const MotorParameters *m)
{
    return m->inductance / m->resistance;
}

double motor_gear_natural_frequency(const MotorParameters *m)
{
    return sqrt(m->gear_stiffness / motor_reflected_inertia(m));
}

double motor_stall_torque(const MotorParameters *m, double voltage)
{
    /* max(-i_max, min(i_max, V / R)) with Python's min/max */
    const double ratio = voltage / m->resistance;
    const double upper = ratio < m->current_max ? ratio : m->current_max;
    const double current = upper > -m->current_max ? upper : -m->current_max;
    return motor_torque_per_ampere(m) * current;
}

double motor_no_load_speed(const MotorParameters *m, double voltage)
{
    const double gain = motor_torque_per_ampere(m);
    const double drive = gain * voltage / m->resistance - m->friction_coulomb;
    const double damping = gain * motor_back_emf_per_joint_speed(m) / m->resistance
                           + m->friction_viscous;
    const double speed = drive / damping;
    return speed > 0.0 ? speed : 0.0;
}
