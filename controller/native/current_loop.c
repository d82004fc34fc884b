/* C twin of controller/current_loop.py (CurrentLoop, VoltageOutputStage and the gains of
 * design_current_loop), the same operations in the same order. */
#include "current_loop.h"

#include <math.h>

#define PA_PI 3.141592653589793

/* Python's min(a, b) and max(a, b): the first argument unless the second is strictly
 * smaller (greater). */
static double py_min(double a, double b) { return b < a ? b : a; }
static double py_max(double a, double b) { return b > a ? b : a; }

int current_loop_gains(double resistance, double inductance, double sample_time,
                       double bandwidth, double *kp, double *ki)
{
    const double R = resistance, L = inductance, T = sample_time, wc = bandwidth;
    double one_minus_a, loop_gain;
    if (!(wc * T < PA_PI))
        return 1;
    /* The PI zero on the armature pole a = exp(-T R / L) leaves g / (z - 1), whose
     * crossover is at wc where g = 2 sin(wc T / 2). */
    one_minus_a = -expm1(-T * R / L);
    if (one_minus_a == 0.0)
        return 2;
    loop_gain = 2.0 * sin(0.5 * wc * T);
    *kp = loop_gain * R / one_minus_a;
    *ki = *kp * one_minus_a / T;
    return 0;
}

double current_loop_step(CurrentLoop *loop, double dt, double current_ref, double current,
                         double omega)
{
    const double i_max = loop->current_max, v_max = loop->voltage_max;
    const double error = py_max(-i_max, py_min(i_max, current_ref)) - current;
    const double unsaturated = (loop->kp * error + loop->integral
                                + loop->back_emf_per_joint_speed * omega);
    const double voltage = py_max(-v_max, py_min(v_max, unsaturated));
    loop->saturated = voltage != unsaturated;
    /* Clamping: no integration that would deepen the saturation. */
    if (!(loop->saturated && error * unsaturated > 0.0))
        loop->integral += loop->ki * dt * error;
    return voltage;
}

void voltage_output_stage_init(VoltageOutputStage *stage, double resistance,
                               double inductance, double torque_constant,
                               double back_emf_constant, double gear_ratio,
                               double gear_efficiency, double voltage_max,
                               double current_max, double bandwidth)
{
    stage->resistance = resistance;
    stage->inductance = inductance;
    stage->torque_per_ampere = gear_efficiency * gear_ratio * torque_constant;
    stage->bandwidth = bandwidth;
    stage->has_design = 0;
    stage->design_sample_time = 0.0;
    stage->loop.kp = 1.0;
    stage->loop.ki = 0.0;
    stage->loop.back_emf_per_joint_speed = back_emf_constant * gear_ratio;
    stage->loop.voltage_max = voltage_max;
    stage->loop.current_max = current_max;
    stage->loop.integral = 0.0;
    stage->loop.saturated = 0;
}

int current_loop_isclose(double a, double b, double rel_tol)
{
    double diff;
    if (a == b)
        return 1;
    if (isinf(a) || isinf(b))
        return 0;
    diff = fabs(b - a);
    return diff <= fabs(rel_tol * b) || diff <= fabs(rel_tol * a);
}

int voltage_output_stage_step(VoltageOutputStage *stage, double dt, double tau_demand,
                              double current, double omega, double *voltage)
{
    double current_ref;
    /* Callers that pass t_{k+1} - t_k vary dt in its last bits; redesign only when the
     * sample period really changes. */
    if (!stage->has_design || !current_loop_isclose(stage->design_sample_time, dt, 1e-9)) {
        double kp, ki;
        switch (current_loop_gains(stage->resistance, stage->inductance, dt,
                                   stage->bandwidth, &kp, &ki)) {
        case 1:
            return STAGE_NYQUIST;
        case 2:
            return STAGE_DESIGN_ZERO;
        default:
            break;
        }
        stage->has_design = 1;
        stage->design_sample_time = dt;
        stage->loop.kp = kp;
        stage->loop.ki = ki;
    }
    if (stage->torque_per_ampere == 0.0)
        return STAGE_TORQUE_ZERO;
    current_ref = tau_demand / stage->torque_per_ampere;
    /* current and omega are checked inputs: only the reference can be non-finite (a
     * torque_per_ampere underflowed to 0), which CurrentLoop.step refuses. */
    if (!isfinite(current_ref))
        return STAGE_CURRENT_REF;
    *voltage = current_loop_step(&stage->loop, dt, current_ref, current, omega);
    return STAGE_OK;
}

double voltage_output_stage_feed_forward(const VoltageOutputStage *stage, double omega)
{
    const CurrentLoop *loop = &stage->loop;
    return py_max(-loop->voltage_max,
                  py_min(loop->voltage_max,
                         loop->integral + loop->back_emf_per_joint_speed * omega));
}
