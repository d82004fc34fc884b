/* C twin of plant/actuators/dc_motor.py (DCMotor). The discretisation is the Python's
 * Van Loan exponential through expm.c, so its entries differ from scipy's in the last
 * bits; the substep loop (contact state, Karnopp stick and stop, current limiting by
 * solving for the voltage, energy) is the Python's, operation for operation. */
#include <math.h>

#include "dc_motor.h"
#include "expm.h"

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

void dc_motor_init(DcMotor *d, const MotorParameters *motor, double max_substep)
{
    int k;
    d->motor = *motor;
    d->max_substep = max_substep;
    d->discretised = 0;
    d->step_key = 0.0;
    d->substeps = 0;
    d->h = 0.0;
    for (k = 0; k < 9; k++)
        d->contact.ad[k] = d->contact.bd[k] = d->free_play.ad[k] = d->free_play.bd[k] = 0.0;
    for (k = 0; k < 3; k++)
        d->contact.gx[k] = d->contact.gu[k] = d->free_play.gx[k] = d->free_play.gu[k] = 0.0;
    d->decay = 0.0;
    d->i = d->theta = d->omega_r = 0.0;
    d->out.tau = d->out.current = d->out.voltage = d->out.power = 0.0;
}

void dc_motor_initialize(DcMotor *d, double command, double omega, double q)
{
    d->i = 0.0;
    d->theta = q;
    d->omega_r = omega;
    d->out.tau = d->out.current = d->out.voltage = d->out.power = 0.0;
}

double dc_motor_gear_torque(const DcMotor *d, double theta, double omega_r, double q,
                            double omega)
{
    const MotorParameters *m = &d->motor;
    const double half = 0.5 * m->backlash;
    double deflection = theta - q;
    if (deflection > half)
        deflection -= half;
    else if (deflection < -half)
        deflection += half;
    else
        return 0.0;
    return m->gear_stiffness * deflection + m->gear_damping * (omega_r - omega);
}

double dc_motor_substeps(const DcMotor *d, double dt)
{
    const double n = ceil(dt / d->max_substep - 1e-9);
    return n > 1.0 ? n : 1.0;
}

/* Exact (Ad, Bd) over a substep h and the current's rows of its integral, from one
 * exponential of [[A, B, 0], [0, 0, 0], [I, 0, 0]] h (the Python's discretize). */
static int discretise_mode(const DcMotor *d, double h, int in_contact, DcMotorMode *mode)
{
    const MotorParameters *m = &d->motor;
    const double L = m->inductance, J = motor_reflected_inertia(m);
    const double k = in_contact ? m->gear_stiffness : 0.0;
    const double c = in_contact ? m->gear_damping : 0.0;
    const double a[3][3] = {
        {-m->resistance / L, 0.0, -motor_back_emf_per_joint_speed(m) / L},
        {0.0, 0.0, 1.0},
        {motor_torque_per_ampere(m) / J, -k / J, -(m->friction_viscous + c) / J}};
    const double b[3][3] = {{1.0 / L, 0.0, 0.0}, {0.0, -1.0, 0.0}, {0.0, c / J, -1.0 / J}};
    double z[81], e[81];
    int i, j;
    for (i = 0; i < 81; i++)
        z[i] = 0.0;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            z[9 * i + j] = a[i][j];
            z[9 * i + 3 + j] = b[i][j];
        }
        z[9 * (6 + i) + i] = 1.0;
    }
    for (i = 0; i < 81; i++)
        z[i] *= h;
    if (expm_dense(9, z, e))
        return DC_MOTOR_NOT_FINITE;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            mode->ad[3 * i + j] = e[9 * i + j];
            mode->bd[3 * i + j] = e[9 * i + 3 + j];
        }
        mode->gx[i] = e[9 * 6 + i];
        mode->gu[i] = e[9 * 6 + 3 + i];
    }
    return DC_MOTOR_OK;
}

/* The substeps of a step dt (the Python's _substeps), kept until the step length changes
 * by more than round(dt, 12) merges. */
static int discretise(DcMotor *d, double dt)
{
    const double key = step_key(dt);
    double n, h;
    DcMotorMode contact, free_play;
    if (d->discretised && key == d->step_key)
        return DC_MOTOR_OK;
    n = dc_motor_substeps(d, dt);
    if (n > DC_MOTOR_MAX_SUBSTEPS)
        return DC_MOTOR_TOO_MANY_SUBSTEPS;
    h = dt / n;
    if (discretise_mode(d, h, 1, &contact) || discretise_mode(d, h, 0, &free_play))
        return DC_MOTOR_NOT_FINITE;
    d->contact = contact;
    d->free_play = free_play;
    d->decay = exp(-h * d->motor.resistance / d->motor.inductance);
    d->substeps = (int)n;
    d->h = h;
    d->step_key = key;
    d->discretised = 1;
    return DC_MOTOR_OK;
}

int dc_motor_step(DcMotor *d, double dt, double command, double omega, double q)
{
    const MotorParameters *m = &d->motor;
    const double v_max = m->voltage_max, i_max = m->current_max;
    const double resistance = m->resistance, half_gap = 0.5 * m->backlash;
    const double spring = m->gear_stiffness, coulomb = m->friction_coulomb;
    const double torque_gain = motor_torque_per_ampere(m);
    double v_cmd, i, theta, omega_r, energy, volt_seconds, h, decay;
    int k, n, status;

    if (!(dt > 0.0 && isfinite(dt)))
        return DC_MOTOR_BAD_STEP;
    status = discretise(d, dt);
    if (status != DC_MOTOR_OK)
        return status;
    n = d->substeps;
    h = d->h;
    decay = d->decay;
    v_cmd = py_max(-v_max, py_min(v_max, command));
    i = d->i;
    theta = d->theta;
    omega_r = d->omega_r;
    energy = volt_seconds = 0.0;
    for (k = 0; k < n; k++) {
        const double q_k = q + omega * ((double)k * h);
        const double dz = theta - q_k;
        const DcMotorMode *mode;
        const double *ad, *bd, *gx, *gu;
        double offset, friction, tau_in, free_i, v, i_end, d_end, w_end;
        if (dz > half_gap || half_gap == 0.0) {
            mode = &d->contact;
            offset = -spring * half_gap;
        } else if (dz < -half_gap) {
            mode = &d->contact;
            offset = spring * half_gap;
        } else {
            mode = &d->free_play;
            offset = 0.0;
        }
        if (omega_r != 0.0) {
            friction = copysign(coulomb, omega_r);
        } else {
            const double driving = torque_gain * i
                                   - dc_motor_gear_torque(d, theta, 0.0, q_k, omega);
            if (fabs(driving) <= coulomb) {
                /* Stuck rotor (static friction holds): only the current moves, exactly,
                 * without back-EMF. */
                const double gain = (1.0 - decay) / resistance;
                double i_inf;
                v = v_cmd;
                i_end = v * gain + i * decay;
                if (fabs(i_end) > i_max) {
                    v = py_max(-v_max, py_min(v_max, (copysign(i_max, i_end) - i * decay)
                                                         / gain));
                    i_end = v * gain + i * decay;
                }
                i_inf = v / resistance;
                energy += v * (i_inf * h + (i - i_inf) * (1.0 - decay)
                               * motor_electrical_time_constant(m));
                volt_seconds += v * h;
                i = i_end;
                continue;
            }
            friction = copysign(coulomb, driving);
        }
        ad = mode->ad;
        bd = mode->bd;
        gx = mode->gx;
        gu = mode->gu;
        tau_in = friction + offset;
        /* i_end = free_i + bd0 V is linear in V: the current limit is solved exactly. */
        free_i = ad[0] * i + ad[1] * dz + ad[2] * omega_r + bd[1] * omega + bd[2] * tau_in;
        v = v_cmd;
        i_end = free_i + bd[0] * v;
        if (fabs(i_end) > i_max) {
            v = py_max(-v_max, py_min(v_max, (copysign(i_max, i_end) - free_i) / bd[0]));
            i_end = free_i + bd[0] * v;
        }
        d_end = ad[3] * i + ad[4] * dz + ad[5] * omega_r + bd[3] * v + bd[4] * omega
                + bd[5] * tau_in;
        w_end = ad[6] * i + ad[7] * dz + ad[8] * omega_r + bd[6] * v + bd[7] * omega
                + bd[8] * tau_in;
        energy += v * (gx[0] * i + gx[1] * dz + gx[2] * omega_r + gu[0] * v + gu[1] * omega
                       + gu[2] * tau_in);
        volt_seconds += v * h;
        if (w_end * omega_r < 0.0)
            w_end = 0.0;  /* stop at zero (Karnopp), not reverse with the wrong friction */
        i = i_end;
        omega_r = w_end;
        theta = d_end + q_k + omega * h;
    }
    d->i = i;
    d->theta = theta;
    d->omega_r = omega_r;
    d->out.current = i;
    d->out.tau = dc_motor_gear_torque(d, theta, omega_r, q + omega * dt, omega);
    d->out.voltage = volt_seconds / dt;
    d->out.power = energy / dt;
    return DC_MOTOR_OK;
}
