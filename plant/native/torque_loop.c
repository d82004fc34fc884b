/* C twin of plant/actuators/torque_loop.py (TorqueLoopActuator). The realization is
 * python-control's for this transfer function without slycot (scipy's tf2ss: the
 * controllable canonical form), discretised as control.sample_system(..., 'zoh') does it:
 * expm of [[A, B], [0, 0]] dt, through expm.c, so Ad and Bd differ from scipy's in the
 * last bits; the step is the Python's float recursion, operation for operation. */
#include <math.h>

#include "expm.h"
#include "torque_loop.h"

/* Python's min(a, b) and max(a, b) */
static double py_min(double a, double b) { return b < a ? b : a; }
static double py_max(double a, double b) { return b > a ? b : a; }

/* Python's round(dt, 12) as a count of picoseconds; it can differ only for a dt within a
 * rounding of dt * 1e12 from a half picosecond. */
static double step_key(double dt)
{
    const double ps = dt * 1e12;
    return ps < 4503599627370496.0 ? floor(ps + 0.5) : ps;
}

void torque_loop_init(TorqueLoop *t, double natural_frequency, double damping_ratio,
                      double tau_max, const MotorParameters *motor)
{
    const double wn = natural_frequency, zeta = damping_ratio;
    /* tf([wn^2], [1, 2 zeta wn, wn^2]) -> A = [[-den1, -den2], [1, 0]], B = [1, 0],
     * C = [num1 - num0 den1, num2 - num0 den2] with num0 = num1 = 0. */
    const double den1 = 2.0 * zeta * wn, den2 = pow(wn, 2.0), num2 = pow(wn, 2.0);
    t->natural_frequency = natural_frequency;
    t->damping_ratio = damping_ratio;
    t->tau_max = tau_max;
    t->motor = *motor;
    t->a[0][0] = -den1;
    t->a[0][1] = -den2;
    t->a[1][0] = 1.0;
    t->a[1][1] = 0.0;
    t->b[0] = 1.0;
    t->b[1] = 0.0;
    t->c[0] = 0.0 - 0.0 * den1;
    t->c[1] = num2 - 0.0 * den2;
    t->rate_x[0] = t->c[0] * t->a[0][0] + t->c[1] * t->a[1][0];
    t->rate_x[1] = t->c[0] * t->a[0][1] + t->c[1] * t->a[1][1];
    t->rate_u = t->c[0] * t->b[0] + t->c[1] * t->b[1];
    t->discretised = 0;
    t->step_key = 0.0;
    t->ad[0][0] = t->ad[0][1] = t->ad[1][0] = t->ad[1][1] = 0.0;
    t->bd[0] = t->bd[1] = 0.0;
    t->x[0] = t->x[1] = 0.0;
    t->out.tau = t->out.current = t->out.voltage = t->out.power = 0.0;
}

/* Zero-order hold: expm([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, 1]] (scipy's cont2discrete). */
static int discretise(TorqueLoop *t, double dt)
{
    double z[9], e[9];
    int i, j;
    for (i = 0; i < 2; i++) {
        for (j = 0; j < 2; j++)
            z[3 * i + j] = dt * t->a[i][j];
        z[3 * i + 2] = dt * t->b[i];
    }
    z[6] = z[7] = z[8] = dt * 0.0;
    if (expm_dense(3, z, e))
        return TORQUE_LOOP_NOT_FINITE;
    for (i = 0; i < 2; i++) {
        for (j = 0; j < 2; j++)
            t->ad[i][j] = e[3 * i + j];
        t->bd[i] = e[3 * i + 2];
    }
    return TORQUE_LOOP_OK;
}

int torque_loop_step(TorqueLoop *t, double dt, double command, double omega)
{
    const MotorParameters *m = &t->motor;
    double u, x0, x1, rate, gain;
    if (!(dt > 0.0 && isfinite(dt)))
        return TORQUE_LOOP_BAD_STEP;
    if (!t->discretised || step_key(dt) != t->step_key) {
        if (discretise(t, dt) != TORQUE_LOOP_OK) {
            t->discretised = 0;
            return TORQUE_LOOP_NOT_FINITE;
        }
        t->discretised = 1;
        t->step_key = step_key(dt);
    }
    u = py_max(-t->tau_max, py_min(t->tau_max, command));
    x0 = t->ad[0][0] * t->x[0] + t->ad[0][1] * t->x[1] + t->bd[0] * u;
    x1 = t->ad[1][0] * t->x[0] + t->ad[1][1] * t->x[1] + t->bd[1] * u;
    t->x[0] = x0;
    t->x[1] = x1;
    t->out.tau = py_max(-t->tau_max, py_min(t->tau_max, t->c[0] * x0 + t->c[1] * x1));
    rate = t->rate_x[0] * x0 + t->rate_x[1] * x1 + t->rate_u * u;
    gain = motor_torque_per_ampere(m);
    t->out.current = t->out.tau / gain;
    t->out.voltage = m->resistance * t->out.current + m->inductance * rate / gain
                     + motor_back_emf_per_joint_speed(m) * omega;
    t->out.power = t->out.voltage * t->out.current;
    return TORQUE_LOOP_OK;
}
