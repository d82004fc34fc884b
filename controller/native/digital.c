/* C twin of controller/digital.py. */
#include "digital.h"

#include <math.h>

#include "reduced.h"

static void initial_output(SlidingController *c, int joint)
{
    ControllerOutput *o = &c->output;
    brake_commands(joint, &o->brake2_cmd, &o->brake3_cmd);
    o->tau1_cmd = o->S = o->e = o->q_ref = o->d_hat = 0.0;
    sliding_law_theta(&c->law, o->theta);
    o->singular = 0;
    o->tau_demand = 0.0;
    o->saturated = 0;
    o->controlled_joint = joint;
    o->voltage_cmd = 0.0;
}

int sliding_controller_init(SlidingController *c, const SlidingControllerParameters *p,
                            int *bad)
{
    c->refused = 0.0;
    *bad = sliding_law_init(&c->law, p->law, p->lambda_s, p->tau_max, p->K, p->phi,
                            p->gamma, p->k_robust, p->theta0, p->mf_center, p->mf_width);
    if (*bad)
        return CONTROLLER_MF_ORDER;
    c->mode = p->mode;
    nominal_model_init(&c->nominal, p->l1, p->l2, p->l3, p->m1, p->m2, p->m3, p->g,
                       p->inclination, REDUCED_DEFAULT_MIN_COUPLING);
    c->reference.amplitude = p->ref_amplitude;
    c->reference.frequency = p->ref_frequency;
    c->reference.offset = p->ref_offset;
    supervisor_init(&c->supervisor, p->target_q);
    c->has_stage = p->output_mode == CONTROLLER_VOLTAGE_OUTPUT;
    voltage_output_stage_init(&c->stage, p->motor_resistance, p->motor_inductance,
                              p->motor_torque_constant, p->motor_back_emf_constant,
                              p->motor_gear_ratio, p->motor_gear_efficiency,
                              p->motor_voltage_max, p->motor_current_max,
                              p->current_loop_bandwidth);
    /* CurrentLoop's check: the product of two finite parameters may overflow. */
    if (c->has_stage && !isfinite(c->stage.loop.back_emf_per_joint_speed))
        return CONTROLLER_BACK_EMF;
    initial_output(c, c->mode == CONTROLLER_SUPERVISOR_MODE
                          ? supervisor_controlled_joint(&c->supervisor) : c->mode);
    return CONTROLLER_OK;
}

int sliding_controller_step(SlidingController *c, double t, double dt, const double q[3],
                            const double qd[3], double current)
{
    ControllerOutput out;
    double r[3], ed, f_hat, b_hat;
    int joint, nominal;
    if (c->mode == CONTROLLER_SUPERVISOR_MODE) {
        int switched;
        joint = supervisor_update(&c->supervisor, t, dt, q, qd, r, &switched);
        /* theta models the lumped uncertainty of one reduced model; another joint has
         * another one. */
        if (switched)
            sliding_law_reset(&c->law);
    } else {
        joint = c->mode;
        if (isinf(c->reference.frequency * t)) {
            c->refused = c->reference.frequency * t;
            return CONTROLLER_REFERENCE_DOMAIN;
        }
        sinusoid_reference_evaluate(&c->reference, t, r);
    }
    brake_commands(joint, &out.brake2_cmd, &out.brake3_cmd);
    out.e = q[joint - 1] - r[0];
    ed = qd[joint - 1] - r[1];
    out.q_ref = r[0];
    sliding_law_theta(&c->law, out.theta);
    nominal = nominal_model_eval(&c->nominal, joint, q, qd, &f_hat, &b_hat);
    if (nominal == 2) {
        return CONTROLLER_NOMINAL_DOMAIN;
    } else if (nominal == 1) {
        /* No loop gain to invert: the torque is held and the adaptation frozen. */
        sliding_law_hold(&c->law, out.e, ed, &out.S, &out.d_hat);
        out.tau_demand = c->output.tau_demand;
        out.singular = 1;
        out.saturated = c->output.saturated;
    } else if (b_hat == 0.0) {
        c->refused = b_hat;
        return CONTROLLER_ZERO_GAIN;
    } else {
        const LawOutput law = sliding_law_control(&c->law, out.e, ed, r[2], f_hat, b_hat,
                                                  dt);
        out.S = law.S;
        out.d_hat = law.d_hat;
        out.tau_demand = law.tau;
        out.saturated = law.saturated;
        out.singular = 0;
    }
    out.tau1_cmd = out.tau_demand;
    out.controlled_joint = joint;
    out.voltage_cmd = 0.0;
    if (c->has_stage) {
        switch (voltage_output_stage_step(&c->stage, dt, out.tau_demand, current, qd[0],
                                          &out.voltage_cmd)) {
        case STAGE_NYQUIST:
            c->refused = c->stage.bandwidth;
            return CONTROLLER_NYQUIST;
        case STAGE_DESIGN_ZERO:
            c->refused = dt;
            return CONTROLLER_DESIGN_ZERO;
        case STAGE_TORQUE_ZERO:
            c->refused = c->stage.torque_per_ampere;
            return CONTROLLER_TORQUE_ZERO;
        case STAGE_CURRENT_REF:
            c->refused = out.tau_demand / c->stage.torque_per_ampere;
            return CONTROLLER_CURRENT_REF;
        default:
            break;
        }
    }
    c->output = out;
    return CONTROLLER_OK;
}

int sliding_controller_preview(SlidingController *c, double t, const double q[3],
                               const double qd[3])
{
    /* The core is plain data: a copy is its whole state. The period 1 s only advances
     * state (adaptation, dwell), which the copy restores. */
    const SlidingController saved = *c;
    ControllerOutput out;
    double refused;
    int code;
    c->has_stage = 0;
    code = sliding_controller_step(c, t, 1.0, q, qd, 0.0);
    out = c->output;
    refused = c->refused;
    /* The stage's gains depend on the sample period, unknown before the first step. */
    if (saved.has_stage)
        out.voltage_cmd = voltage_output_stage_feed_forward(&saved.stage, qd[0]);
    *c = saved;
    c->refused = refused;
    if (code != CONTROLLER_OK)
        return code;
    c->output = out;
    return CONTROLLER_OK;
}
