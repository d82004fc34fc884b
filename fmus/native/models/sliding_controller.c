/* SlidingController: the native twin of fmus/models/sliding_controller.py over the core
 * controller/native/digital.{h,c}. As the Python's create_core, initialisation builds the
 * controller and previews the first sample (outputs exact at initialisation, no state
 * moved); every step samples the inputs at t and holds the outputs over the step. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_variables.h"
#include "python_repr.h"
#include "digital.h"


static void parameters_of(const ModelValues *v, SlidingControllerParameters *p)
{
    p->law = v->law;
    p->mode = v->mode;
    p->lambda_s = v->lambda_s;
    p->tau_max = v->tau_max;
    p->K = v->K;
    p->phi = v->phi;
    p->gamma = v->gamma;
    p->k_robust = v->k_robust;
    p->theta0[0] = v->theta0_1;
    p->theta0[1] = v->theta0_2;
    p->theta0[2] = v->theta0_3;
    p->theta0[3] = v->theta0_4;
    p->theta0[4] = v->theta0_5;
    p->mf_center[0] = v->mf_center_1;
    p->mf_center[1] = v->mf_center_2;
    p->mf_center[2] = v->mf_center_3;
    p->mf_center[3] = v->mf_center_4;
    p->mf_center[4] = v->mf_center_5;
    p->mf_width[0] = v->mf_width_1;
    p->mf_width[1] = v->mf_width_2;
    p->mf_width[2] = v->mf_width_3;
    p->mf_width[3] = v->mf_width_4;
    p->mf_width[4] = v->mf_width_5;
    p->l1 = v->l1;
    p->l2 = v->l2;
    p->l3 = v->l3;
    p->m1 = v->m1;
    p->m2 = v->m2;
    p->m3 = v->m3;
    p->g = v->g;
    p->inclination = v->inclination;
    p->ref_amplitude = v->ref_amplitude;
    p->ref_frequency = v->ref_frequency;
    p->ref_offset = v->ref_offset;
    p->target_q[0] = v->target_q1;
    p->target_q[1] = v->target_q2;
    p->target_q[2] = v->target_q3;
    p->output_mode = v->output_mode;
    p->motor_resistance = v->motor_resistance;
    p->motor_inductance = v->motor_inductance;
    p->motor_torque_constant = v->motor_torque_constant;
    p->motor_back_emf_constant = v->motor_back_emf_constant;
    p->motor_gear_ratio = v->motor_gear_ratio;
    p->motor_gear_efficiency = v->motor_gear_efficiency;
    p->motor_voltage_max = v->motor_voltage_max;
    p->motor_current_max = v->motor_current_max;
    p->current_loop_bandwidth = v->current_loop_bandwidth;
}

static void measurements_of(const ModelValues *v, double q[3], double qd[3])
{
    q[0] = v->q1;
    q[1] = v->q2;
    q[2] = v->q3;
    qd[0] = v->qd1;
    qd[1] = v->qd2;
    qd[2] = v->qd3;
}

/* update_outputs */
static void update_outputs(ModelValues *v, const ControllerOutput *out)
{
    v->tau1_cmd = out->tau1_cmd;
    v->voltage_cmd = out->voltage_cmd;
    v->brake2_cmd = out->brake2_cmd;
    v->brake3_cmd = out->brake3_cmd;
    v->S = out->S;
    v->e = out->e;
    v->q_ref = out->q_ref;
    v->d_hat = out->d_hat;
    v->theta_1 = out->theta[0];
    v->theta_2 = out->theta[1];
    v->theta_3 = out->theta[2];
    v->theta_4 = out->theta[3];
    v->theta_5 = out->theta[4];
    v->singular = out->singular;
}

/* The message of a refused sample (SlidingController.step), as the Python's ValueError
 * says it; where the Python raises another exception (its FMU then reports only
 * "ZeroDivisionError: float division by zero" or "math domain error") the message names
 * the values the C refused. */
static int refusal(const SlidingController *c, const ModelValues *v, int code, double t,
                   double dt, ModelMessage *message)
{
    char a[PYTHON_REPR_SIZE], b[PYTHON_REPR_SIZE], d[PYTHON_REPR_SIZE];
    switch (code) {
    case CONTROLLER_NYQUIST:
        return model_error(message, "bandwidth = %s rad/s must be below the Nyquist "
                           "frequency pi / sample_time = %s rad/s", python_repr(c->refused, a),
                           python_repr(3.141592653589793 / dt, b));
    case CONTROLLER_CURRENT_REF:
        return model_error(message, "current loop: current_ref = %s is not finite",
                           python_repr(c->refused, a));
    case CONTROLLER_REFERENCE_DOMAIN:
        return model_error(message, "math domain error: sin(ref_frequency * t) with "
                           "ref_frequency * t = %s (ref_frequency = %s, t = %s)",
                           python_repr(c->refused, a), python_repr(v->ref_frequency, b),
                           python_repr(t, d));
    case CONTROLLER_NOMINAL_DOMAIN:
        return model_error(message, "math domain error: the nominal model's cosines of q1 "
                           "+ q2 + q3 with q1 = %s, q2 = %s, q3 = %s", python_repr(v->q1, a),
                           python_repr(v->q2, b), python_repr(v->q3, d));
    case CONTROLLER_ZERO_GAIN:
        return model_error(message, "float division by zero: nominal model b_hat = %s for "
                           "joint %d", python_repr(c->refused, a),
                           c->mode == CONTROLLER_SUPERVISOR_MODE
                               ? supervisor_controlled_joint(&c->supervisor) : c->mode);
    case CONTROLLER_DESIGN_ZERO:
        return model_error(message, "float division by zero: current loop design 1 - "
                           "exp(-sample_time * motor_resistance / motor_inductance) = 0.0 "
                           "at sample_time = %s", python_repr(c->refused, a));
    case CONTROLLER_TORQUE_ZERO:
        return model_error(message, "float division by zero: motor_gear_efficiency * "
                           "motor_gear_ratio * motor_torque_constant = %s",
                           python_repr(c->refused, a));
    default:
        return MODEL_OK;
    }
}

static int initialize(void *core, void *values, double start_time, ModelMessage *message)
{
    ModelValues *v = values;
    SlidingController *c = core;
    SlidingControllerParameters p;
    double q[3], qd[3];
    char a[PYTHON_REPR_SIZE], b[PYTHON_REPR_SIZE];
    int bad, code;
    parameters_of(v, &p);
    switch (sliding_controller_init(c, &p, &bad)) {
    case CONTROLLER_MF_ORDER:
        return model_error(message, "mf_center_%d = %s must be greater than mf_center_%d = "
                           "%s (sets ascend in S)", bad + 1, python_repr(p.mf_center[bad], a),
                           bad, python_repr(p.mf_center[bad - 1], b));
    case CONTROLLER_BACK_EMF:
        return model_error(message, "back_emf_per_joint_speed = %s must be finite and >= 0",
                           python_repr(c->stage.loop.back_emf_per_joint_speed, a));
    default:
        break;
    }
    measurements_of(v, q, qd);
    /* Outputs exact at initialisation: the control of the first sample, no state moved. */
    code = sliding_controller_preview(c, start_time, q, qd);
    if (code != CONTROLLER_OK)
        return refusal(c, v, code, start_time, 1.0, message);
    update_outputs(v, &c->output);
    return MODEL_OK;
}

static int do_step(void *core, void *values, double t, double dt, ModelMessage *message)
{
    ModelValues *v = values;
    SlidingController *c = core;
    double q[3], qd[3];
    int code;
    measurements_of(v, q, qd);
    code = sliding_controller_step(c, t, dt, q, qd, v->current);
    if (code != CONTROLLER_OK)
        return refusal(c, v, code, t, dt, message);
    update_outputs(v, &c->output);
    return MODEL_OK;
}

const ModelClass MODEL = {"SlidingController", sizeof(ModelValues),
                          sizeof(SlidingController), MODEL_VARIABLES, MODEL_N_VARIABLES,
                          initialize, do_step};
