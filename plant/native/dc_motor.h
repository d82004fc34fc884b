/* C twin of plant/actuators/dc_motor.py: a voltage-driven permanent-magnet DC motor with a
 * current-limiting drive and a compliant gear with backlash on joint 1, integrated over
 * substeps by its exact (matrix-exponential) discretisation, with Karnopp stick/stop of
 * the Coulomb friction. */
#ifndef PA_DC_MOTOR_H
#define PA_DC_MOTOR_H

#include "actuator.h"
#include "motor.h"

#define DC_MOTOR_MAX_SUBSTEPS 1000000
#define DC_MOTOR_DEFAULT_MAX_SUBSTEP 5e-4

/* One contact state's discretisation over a substep h: Ad (3 x 3), Bd (3 x 3) of
 * x = (i, theta - q, omega_r), u = (V, omega, tau_offset), and the current's rows of the
 * integral over the substep (Gx, Gu), flattened row by row as the Python's tuple. */
typedef struct {
    double ad[9], bd[9], gx[3], gu[3];
} DcMotorMode;

typedef struct {
    MotorParameters motor;
    double max_substep;
    /* The discretisation of the last step length (the Python caches one per
     * round(dt, 12)): substep count and length, both contact states, exp(-h R / L). */
    int discretised;
    double step_key;               /* round(dt, 12) of it, in picoseconds */
    int substeps;
    double h;
    DcMotorMode contact, free_play;
    double decay;
    double i, theta, omega_r;      /* current, rotor angle and speed (at the joint) */
    ActuatorOutputs out;
} DcMotor;

enum { DC_MOTOR_OK = 0, DC_MOTOR_BAD_STEP, DC_MOTOR_TOO_MANY_SUBSTEPS, DC_MOTOR_NOT_FINITE };

void dc_motor_init(DcMotor *d, const MotorParameters *motor, double max_substep);
/* Rotor at rest relative to the joint (no gear deflection), no current, zero outputs. */
void dc_motor_initialize(DcMotor *d, double command, double omega, double q);
/* Advance over [t, t + dt] with the voltage command, joint speed omega and angle q (at
 * t) held. DC_MOTOR_BAD_STEP if dt is not finite and > 0; DC_MOTOR_TOO_MANY_SUBSTEPS
 * if it would take more than DC_MOTOR_MAX_SUBSTEPS substeps (their count is then
 * dc_motor_substeps(d, dt)); DC_MOTOR_NOT_FINITE if the discretisation is not finite.
 * On an error the state is unchanged. */
int dc_motor_step(DcMotor *d, double dt, double command, double omega, double q);
/* The substep count a step of dt takes: max(1, ceil(dt / max_substep - 1e-9)). */
double dc_motor_substeps(const DcMotor *d, double dt);
/* The torque (N.m) the gear applies to the joint at a rotor and joint state. */
double dc_motor_gear_torque(const DcMotor *d, double theta, double omega_r, double q,
                            double omega);

#endif
