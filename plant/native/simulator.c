/* C twin of plant/simulator.py (see simulator.h). The functions follow the Python methods
 * of the same names; each expression keeps the Python's order of operations. */
#include "simulator.h"

#include <math.h>
#include <string.h>

#include "constrained.h"

/* The Python's tuples of six: (q1, q2, q3, qd1, qd2, qd3). */
typedef struct {
    double v[6];
} State;

static double sign_of(double x)
{
    return x > 0.0 ? 1.0 : -1.0;
}

static ArmConstants constants_with(const PassiveArmSimulator *s, double payload_mass)
{
    return arm_constants(s->l1, s->l2, s->l3, s->m1, s->m2, s->m3 + payload_mass,
                         s->g_plane);
}

void simulator_init(PassiveArmSimulator *s, double l1, double l2, double l3, double m1,
                    double m2, double m3, double g, double inclination,
                    double brake2_capacity, double brake3_capacity, double f_uncertainty,
                    double b_uncertainty, double uncertainty_period,
                    double friction_viscous, double friction_coulomb,
                    double friction_smoothing_speed, double disturbance_std,
                    uint64_t disturbance_seed, double hf_disturbance_amplitude,
                    double hf_disturbance_frequency, double internal_step)
{
    static const double rest[3] = {0.0, 0.0, 0.0};
    memset(s, 0, sizeof *s);
    s->l1 = l1;
    s->l2 = l2;
    s->l3 = l3;
    s->m1 = m1;
    s->m2 = m2;
    s->m3 = m3;
    s->g_plane = arm_g_plane(g, inclination);
    s->brake2_capacity = brake2_capacity;
    s->brake3_capacity = brake3_capacity;
    s->uncertainty.f_uncertainty = f_uncertainty;
    s->uncertainty.b_uncertainty = b_uncertainty;
    s->uncertainty.period = uncertainty_period;
    s->friction.viscous = friction_viscous;
    s->friction.coulomb = friction_coulomb;
    s->friction.smoothing_speed = friction_smoothing_speed;
    disturbance_random_init(&s->random_source, disturbance_std, disturbance_seed);
    s->hf_torque.amplitude = hf_disturbance_amplitude;
    s->hf_torque.frequency = hf_disturbance_frequency;
    s->internal_step = internal_step;
    s->uncertain = disturbance_uncertainty_active(&s->uncertainty);
    s->hf = disturbance_sine_active(&s->hf_torque);
    s->rubbing = disturbance_friction_active(&s->friction);
    s->random_active = disturbance_random_active(&s->random_source);
    s->time_varying = s->uncertain || s->hf;
    s->time_terms_at = NAN;
    s->tau1 = 0.0;
    s->payload_mass = 0.0;
    s->constants = constants_with(s, 0.0);
    s->cap2 = s->cap3 = 0.0;
    simulator_reset(s, rest, rest);
}

static double energy_of(const PassiveArmSimulator *s, const DynamicsTerms *terms)
{
    return (kinetic_energy_of(terms, s->y[3], s->y[4], s->y[5])
            + potential_energy_of(s->y[0], s->y[1], s->y[2], &s->constants));
}

static DynamicsTerms terms_at(const PassiveArmSimulator *s, const double y[6])
{
    return dynamics_terms(y[0], y[1], y[2], y[3], y[4], y[5], &s->constants);
}

void simulator_reset(PassiveArmSimulator *s, const double q0[3], const double qd0[3])
{
    DynamicsTerms terms;
    int i;
    for (i = 0; i < 3; i++) {
        s->y[i] = q0[i];
        s->y[i + 3] = qd0[i];
    }
    s->qdd[0] = s->qdd[1] = s->qdd[2] = 0.0;
    s->locked2 = s->locked3 = 0;
    s->slip_torque2 = s->slip_torque3 = 0.0;
    s->slip_dir2 = s->slip_dir3 = 0.0;
    s->events_armed = 0;
    s->brake2_torque = s->brake3_torque = 0.0;
    s->random_torque = 0.0;
    disturbance_random_reset(&s->random_source);
    s->payload_mass = 0.0;
    s->constants = constants_with(s, 0.0);
    terms = terms_at(s, s->y);
    s->energy = energy_of(s, &terms);
}

/* -- right-hand side ----------------------------------------------------------------- */

static void update_time_terms(PassiveArmSimulator *s, double t)
{
    s->time_terms_at = t;
    disturbance_uncertainty_factors(&s->uncertainty, t, &s->c_factor, &s->tau_factor);
    s->hf_value = s->hf ? disturbance_sine_torque(&s->hf_torque, t) : 0.0;
}

/* (qdd1, qdd2, qdd3, reaction2, reaction3) in the current locking mode into out[5];
 * `known`: dynamics_terms at this state when already computed. */
static void accelerations(PassiveArmSimulator *s, double t, const double y[6],
                          const DynamicsTerms *known, double out[5])
{
    const DynamicsTerms terms = known != NULL ? *known : terms_at(s, y);
    double c1 = terms.c1, c2 = terms.c2, c3 = terms.c3;
    double tau1 = s->tau1 + s->random_torque;
    double tau2 = s->slip_torque2;
    double tau3 = s->slip_torque3;
    if (s->time_varying) {
        double c_factor;
        if (t != s->time_terms_at)
            update_time_terms(s, t);
        c_factor = s->c_factor;
        c1 *= c_factor;
        c2 *= c_factor;
        c3 *= c_factor;
        tau1 = s->tau1 * s->tau_factor + s->random_torque + s->hf_value;
    }
    if (s->rubbing) {
        /* A locked joint does not turn: its friction is zero (and in its reaction). */
        tau1 += disturbance_friction_torque(&s->friction, y[3]);
        if (!s->locked2)
            tau2 += disturbance_friction_torque(&s->friction, y[4]);
        if (!s->locked3)
            tau3 += disturbance_friction_torque(&s->friction, y[5]);
    }
    constrained_accelerations(terms.m11, terms.m12, terms.m13, terms.m22, terms.m23,
                              terms.m33, tau1 - c1, tau2 - c2, tau3 - c3, s->locked2,
                              s->locked3, out);
}

static State rk4(PassiveArmSimulator *s, double t, double h, const State *y)
{
    const double q1 = y->v[0], q2 = y->v[1], q3 = y->v[2];
    const double v1 = y->v[3], v2 = y->v[4], v3 = y->v[5];
    const double hh = 0.5 * h;
    double a[5], b[5], c[5], d[5], stage[6];
    double u1, u2, u3, w1, w2, w3, z1, z2, z3, h6;
    State out;
    accelerations(s, t, y->v, NULL, a);
    u1 = v1 + hh * a[0];
    u2 = v2 + hh * a[1];
    u3 = v3 + hh * a[2];
    stage[0] = q1 + hh * v1;
    stage[1] = q2 + hh * v2;
    stage[2] = q3 + hh * v3;
    stage[3] = u1;
    stage[4] = u2;
    stage[5] = u3;
    accelerations(s, t + hh, stage, NULL, b);
    w1 = v1 + hh * b[0];
    w2 = v2 + hh * b[1];
    w3 = v3 + hh * b[2];
    stage[0] = q1 + hh * u1;
    stage[1] = q2 + hh * u2;
    stage[2] = q3 + hh * u3;
    stage[3] = w1;
    stage[4] = w2;
    stage[5] = w3;
    accelerations(s, t + hh, stage, NULL, c);
    z1 = v1 + h * c[0];
    z2 = v2 + h * c[1];
    z3 = v3 + h * c[2];
    stage[0] = q1 + h * w1;
    stage[1] = q2 + h * w2;
    stage[2] = q3 + h * w3;
    stage[3] = z1;
    stage[4] = z2;
    stage[5] = z3;
    accelerations(s, t + h, stage, NULL, d);
    h6 = h / 6.0;
    out.v[0] = q1 + h6 * (v1 + 2.0 * (u1 + w1) + z1);
    out.v[1] = q2 + h6 * (v2 + 2.0 * (u2 + w2) + z2);
    out.v[2] = q3 + h6 * (v3 + 2.0 * (u3 + w3) + z3);
    out.v[3] = v1 + h6 * (a[0] + 2.0 * (b[0] + c[0]) + d[0]);
    out.v[4] = v2 + h6 * (a[1] + 2.0 * (b[1] + c[1]) + d[1]);
    out.v[5] = v3 + h6 * (a[2] + 2.0 * (b[2] + c[2]) + d[2]);
    return out;
}

/* -- brakes -------------------------------------------------------------------------- */

static int holding_finite(const PassiveArmSimulator *s, int joint)
{
    if (joint == 2)
        return s->locked2 && s->cap2 < HUGE_VAL;
    return s->locked3 && s->cap3 < HUGE_VAL;
}

/* Decide lock / slip / free for both brakes at state y; y changes only by the impulse of
 * an ideal brake engaging on a moving joint. */
static void update_modes(PassiveArmSimulator *s, double t, State *y)
{
    const double cap2 = s->cap2, cap3 = s->cap3;
    int impulse = 0, joint, pass;
    if ((cap2 == 0.0 || (cap2 == HUGE_VAL && s->locked2))
        && (cap3 == 0.0 || (cap3 == HUGE_VAL && s->locked3))) {
        /* Released or ideally locked: nothing can change within the step. */
        s->locked2 = s->locked2 && cap2 != 0.0;
        s->locked3 = s->locked3 && cap3 != 0.0;
        s->slip_dir2 = s->slip_dir3 = 0.0;
        s->slip_torque2 = s->slip_torque3 = 0.0;
        s->events_armed = 0;
        return;
    }
    for (joint = 2; joint <= 3; joint++) {
        const double capacity = joint == 2 ? s->cap2 : s->cap3;
        const double speed = y->v[joint + 2];
        int locked = joint == 2 ? s->locked2 : s->locked3;
        double slip_dir = 0.0;
        if (capacity == 0.0) {
            locked = 0;
        } else if (!locked) {
            if (speed == 0.0) {
                locked = 1;
            } else if (capacity == HUGE_VAL) {
                locked = impulse = 1;
            } else {
                slip_dir = sign_of(speed);
            }
        }
        if (joint == 2) {
            s->locked2 = locked;
            s->slip_dir2 = slip_dir;
            s->slip_torque2 = slip_dir != 0.0 ? -capacity * slip_dir : 0.0;
        } else {
            s->locked3 = locked;
            s->slip_dir3 = slip_dir;
            s->slip_torque3 = slip_dir != 0.0 ? -capacity * slip_dir : 0.0;
        }
    }
    if (impulse) {
        const DynamicsTerms m = terms_at(s, y->v);
        double qd[3];
        constrained_locking_velocities(m.m11, m.m12, m.m13, m.m22, m.m23, m.m33, y->v[3],
                                       y->v[4], y->v[5], s->locked2, s->locked3, qd);
        y->v[3] = qd[0];
        y->v[4] = qd[1];
        y->v[5] = qd[2];
    }
    for (pass = 0; pass < 2; pass++) {
        double excess2 = 0.0, excess3 = 0.0, r[5];
        if (!(holding_finite(s, 2) || holding_finite(s, 3)))
            break;
        accelerations(s, t, y->v, NULL, r);
        if (holding_finite(s, 2))
            excess2 = fabs(r[3]) / s->cap2;
        if (holding_finite(s, 3))
            excess3 = fabs(r[4]) / s->cap3;
        if (excess2 <= 1.0 && excess3 <= 1.0)
            break;
        if (excess2 >= excess3) {
            s->locked2 = 0;
            s->slip_dir2 = -sign_of(r[3]);
            s->slip_torque2 = s->cap2 * sign_of(r[3]);
        } else {
            s->locked3 = 0;
            s->slip_dir3 = -sign_of(r[4]);
            s->slip_torque3 = s->cap3 * sign_of(r[4]);
        }
    }
    s->events_armed = (s->slip_dir2 != 0.0 || s->slip_dir3 != 0.0 || holding_finite(s, 2)
                       || holding_finite(s, 3));
}

enum { EVENT_SLIP, EVENT_HOLD };

/* The event function at t and y; the event fires when it is < 0. Slip: the slipping
 * joint's speed times its direction of motion. Hold: the locked joint's capacity minus
 * the magnitude of the reaction it must supply. */
static double event_value(PassiveArmSimulator *s, int kind, int joint, double t,
                          const State *y)
{
    double r[5];
    if (kind == EVENT_SLIP)
        return (joint == 2 ? s->slip_dir2 : s->slip_dir3) * y->v[joint + 2];
    accelerations(s, t, y->v, NULL, r);
    if (joint == 2)
        return s->cap2 - fabs(r[3]);
    return s->cap3 - fabs(r[4]);
}

/* The event function at step length h_trial from (t, y), and the state there. */
static double trial(PassiveArmSimulator *s, int kind, int joint, double t, double h_trial,
                    const State *y, State *y_trial)
{
    *y_trial = h_trial > 0.0 ? rk4(s, t, h_trial, y) : *y;
    return event_value(s, kind, joint, t + h_trial, y_trial);
}

/* First root of the event function on (0, h_end] by the Illinois method (the Python's
 * _locate_crossing): the step length just past the crossing, its state in *y_event. */
static double locate_crossing(PassiveArmSimulator *s, int kind, int joint, double t,
                              const State *y, double h_end, double g_end,
                              const State *y_end, double tolerance, State *y_event)
{
    double lo = 0.0, g_lo, hi = h_end, g_hi = g_end;
    State y_hi = *y_end, y_scratch;
    int side = 0, i;
    g_lo = trial(s, kind, joint, t, 0.0, y, &y_scratch);
    if (g_lo <= 0.0) {
        /* On the boundary at the start: move lo to where the event function is positive. */
        int found = 0;
        for (i = 0; i < 60; i++) {
            const double mid = 0.5 * hi;
            State y_mid;
            const double g_mid = trial(s, kind, joint, t, mid, y, &y_mid);
            if (g_mid > 0.0) {
                lo = mid;
                g_lo = g_mid;
                found = 1;
                break;
            }
            hi = mid;
            g_hi = g_mid;
            y_hi = y_mid;
        }
        if (!found) {
            *y_event = y_hi;
            return hi;
        }
    }
    for (i = 0; i < SIMULATOR_MAX_LOCATE_ITERATIONS; i++) {
        double x, g_x;
        State y_x;
        if (hi - lo <= tolerance)
            break;
        x = hi - g_hi * (hi - lo) / (g_hi - g_lo);
        if (!(lo < x && x < hi))
            x = 0.5 * (lo + hi);
        g_x = trial(s, kind, joint, t, x, y, &y_x);
        if (g_x < 0.0) {
            hi = x;
            g_hi = g_x;
            y_hi = y_x;
            if (side == -1)
                g_lo *= 0.5;
            side = -1;
        } else {
            lo = x;
            g_lo = g_x;
            if (side == 1)
                g_hi *= 0.5;
            side = 1;
        }
    }
    *y_event = y_hi;
    return hi;
}

/* The first event in (0, h]: 1 with its step length and state, 0 if none. */
static int earliest_event(PassiveArmSimulator *s, double t, double h, const State *y,
                          const State *y_end, double *h_earliest, State *y_earliest)
{
    int found = 0, joint;
    for (joint = 2; joint <= 3; joint++) {
        /* The armed events in the Python's order: joint 2's, then joint 3's. */
        const double slip_dir = joint == 2 ? s->slip_dir2 : s->slip_dir3;
        int kind;
        double value_end, h_event;
        State y_event;
        if (slip_dir != 0.0)
            kind = EVENT_SLIP;
        else if (holding_finite(s, joint))
            kind = EVENT_HOLD;
        else
            continue;
        value_end = event_value(s, kind, joint, t + h, y_end);
        if (value_end >= 0.0)
            continue;
        h_event = locate_crossing(s, kind, joint, t, y, h, value_end, y_end,
                                  SIMULATOR_EVENT_TIME_TOLERANCE * s->internal_step,
                                  &y_event);
        if (kind == EVENT_SLIP) {
            /* The joint stops here; update_modes then locks it or reverses the slip. */
            y_event.v[joint + 2] = 0.0;
        }
        if (!found || h_event < *h_earliest) {
            found = 1;
            *h_earliest = h_event;
            *y_earliest = y_event;
        }
    }
    return found;
}

/* -- stepping ------------------------------------------------------------------------ */

static void internal_step(PassiveArmSimulator *s, double t, double h)
{
    State y, y_end;
    double remaining = h;
    int events = 0;
    if (s->random_active)
        s->random_torque = disturbance_random_draw(&s->random_source);
    memcpy(y.v, s->y, sizeof y.v);
    update_modes(s, t, &y);
    for (;;) {
        double h_event;
        State y_event;
        y_end = rk4(s, t, remaining, &y);
        if (!s->events_armed || events == SIMULATOR_MAX_EVENTS_PER_STEP)
            break;
        if (!earliest_event(s, t, remaining, &y, &y_end, &h_event, &y_event))
            break;
        y = y_event;
        events += 1;
        t += h_event;
        remaining -= h_event;
        update_modes(s, t, &y);
        if (remaining <= SIMULATOR_EVENT_TIME_TOLERANCE * s->internal_step) {
            y_end = y;
            break;
        }
    }
    memcpy(s->y, y_end.v, sizeof s->y);
}

static void update_outputs(PassiveArmSimulator *s, double t)
{
    const DynamicsTerms terms = terms_at(s, s->y);
    double r[5];
    accelerations(s, t, s->y, &terms, r);
    s->qdd[0] = r[0];
    s->qdd[1] = r[1];
    s->qdd[2] = r[2];
    s->brake2_torque = s->locked2 ? r[3] : s->slip_torque2;
    s->brake3_torque = s->locked3 ? r[4] : s->slip_torque3;
    s->energy = energy_of(s, &terms);
}

static SimulatorStatus set_inputs(PassiveArmSimulator *s, double t, double tau1,
                                  double brake2, double brake3, double payload_mass)
{
    if (!(-HUGE_VAL < t && t < HUGE_VAL))
        return SIMULATOR_BAD_T;
    if (!(-HUGE_VAL < tau1 && tau1 < HUGE_VAL))
        return SIMULATOR_BAD_TAU1;
    if (!(0.0 <= brake2 && brake2 <= 1.0))
        return SIMULATOR_BAD_BRAKE2;
    if (!(0.0 <= brake3 && brake3 <= 1.0))
        return SIMULATOR_BAD_BRAKE3;
    if (!(0.0 <= payload_mass && payload_mass < HUGE_VAL))
        return SIMULATOR_BAD_PAYLOAD;
    s->tau1 = tau1;
    if (payload_mass != s->payload_mass) {
        s->payload_mass = payload_mass;
        s->constants = constants_with(s, payload_mass);
    }
    s->cap2 = brake2 > 0.0 ? s->brake2_capacity * brake2 : 0.0;
    s->cap3 = brake3 > 0.0 ? s->brake3_capacity * brake3 : 0.0;
    return SIMULATOR_OK;
}

SimulatorStatus simulator_initialize(PassiveArmSimulator *s, double t, double tau1,
                                     double brake2, double brake3, double payload_mass)
{
    State y;
    const SimulatorStatus status = set_inputs(s, t, tau1, brake2, brake3, payload_mass);
    if (status != SIMULATOR_OK)
        return status;
    memcpy(y.v, s->y, sizeof y.v);
    update_modes(s, t, &y);
    memcpy(s->y, y.v, sizeof s->y);
    update_outputs(s, t);
    return SIMULATOR_OK;
}

double simulator_internal_steps(const PassiveArmSimulator *s, double dt)
{
    return ceil(dt / s->internal_step - SIMULATOR_STEP_RATIO_TOLERANCE);
}

SimulatorStatus simulator_step(PassiveArmSimulator *s, double t, double dt, double tau1,
                               double brake2, double brake3, double payload_mass)
{
    const double h = s->internal_step;
    double n_steps, k;
    SimulatorStatus status;
    if (!(0.0 < dt && dt < HUGE_VAL))
        return SIMULATOR_BAD_DT;
    if (dt < h * (1.0 - SIMULATOR_STEP_RATIO_TOLERANCE))
        return SIMULATOR_STEP_TOO_SHORT;
    n_steps = simulator_internal_steps(s, dt);
    if (n_steps > SIMULATOR_MAX_INTERNAL_STEPS)
        return SIMULATOR_TOO_MANY_STEPS;
    status = set_inputs(s, t, tau1, brake2, brake3, payload_mass);
    if (status != SIMULATOR_OK)
        return status;
    /* k and n_steps are whole numbers below 2^53: k * h is the Python's int * float. */
    for (k = 0.0; k < n_steps - 1.0; k += 1.0)
        internal_step(s, t + k * h, h);
    internal_step(s, t + (n_steps - 1.0) * h, dt - (n_steps - 1.0) * h);
    update_outputs(s, t + dt);
    if (!isfinite(s->energy))
        return SIMULATOR_DIVERGED;
    return SIMULATOR_OK;
}

void simulator_tip(const PassiveArmSimulator *s, double *x, double *y)
{
    double xy[6];
    joint_positions(s->y[0], s->y[1], s->y[2], s->l1, s->l2, s->l3, xy);
    *x = xy[4];
    *y = xy[5];
}
