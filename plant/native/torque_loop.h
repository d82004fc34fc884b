/* C twin of plant/actuators/torque_loop.py: a current-controlled drive whose joint torque
 * follows the saturated command through wn^2 / (s^2 + 2 zeta wn s + wn^2), discretised
 * exactly (zero-order hold) per step length; the motor behind it gives the electrical
 * outputs. */
#ifndef PA_TORQUE_LOOP_H
#define PA_TORQUE_LOOP_H

#include "actuator.h"
#include "motor.h"

typedef struct {
    double natural_frequency, damping_ratio, tau_max;
    MotorParameters motor;
    /* control.ss(tf): the controllable canonical form x' = a x + b u, tau = c x */
    double a[2][2], b[2], c[2];
    double rate_x[2], rate_u;      /* d tau/dt = rate_x x + rate_u u (c a, c b) */
    /* The zero-order-hold discretisation of the last step length (the Python caches one
     * per round(dt, 12)). */
    int discretised;
    double step_key;               /* round(dt, 12) of it, in picoseconds */
    double ad[2][2], bd[2];
    double x[2];
    ActuatorOutputs out;
} TorqueLoop;

enum { TORQUE_LOOP_OK = 0, TORQUE_LOOP_BAD_STEP, TORQUE_LOOP_NOT_FINITE };

/* Build the loop at rest (no torque, zero outputs); only the motor's resistance,
 * inductance, torque and back-EMF constants, gear ratio and efficiency are used. */
void torque_loop_init(TorqueLoop *t, double natural_frequency, double damping_ratio,
                      double tau_max, const MotorParameters *motor);
/* Advance over a step of dt with the command (N.m) held at joint speed omega (rad/s).
 * TORQUE_LOOP_BAD_STEP if dt is not finite and > 0, TORQUE_LOOP_NOT_FINITE if the
 * loop's discretisation for dt is not finite; the state is then unchanged. */
int torque_loop_step(TorqueLoop *t, double dt, double command, double omega);

#endif
