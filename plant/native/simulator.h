/* C twin of plant/simulator.py: the three-link passive arm with brakes (stick-slip) at
 * joints 2 and 3, friction, uncertainty and disturbances, RK4 at internal_step inside each
 * communication step with the brake events located inside the RK4 step. The same
 * floating-point operations in the same order as the Python, so the same bits.
 *
 * Plain data: an FMU state is a byte copy of PassiveArmSimulator. It holds more than the
 * Python's get_state() (the modes, inputs and caches the Python recomputes before use),
 * which are recomputed from the same values at the next step, so a restore continues the
 * same way in both. */
#ifndef PA_SIMULATOR_H
#define PA_SIMULATOR_H

#include <stdint.h>

#include "arm.h"
#include "disturbance.h"

#define SIMULATOR_MAX_EVENTS_PER_STEP 50
#define SIMULATOR_EVENT_TIME_TOLERANCE 1e-12
#define SIMULATOR_MAX_LOCATE_ITERATIONS 100
#define SIMULATOR_STEP_RATIO_TOLERANCE 1e-9
#define SIMULATOR_MAX_INTERNAL_STEPS 1000000

/* What simulator_step / simulator_initialize refused (plant.simulator's ValueErrors). */
typedef enum {
    SIMULATOR_OK = 0,
    SIMULATOR_BAD_DT,             /* dt not finite and > 0 */
    SIMULATOR_STEP_TOO_SHORT,     /* dt < internal_step */
    SIMULATOR_TOO_MANY_STEPS,     /* more than SIMULATOR_MAX_INTERNAL_STEPS RK4 steps */
    SIMULATOR_BAD_T,              /* t not finite */
    SIMULATOR_BAD_TAU1,           /* not finite */
    SIMULATOR_BAD_BRAKE2,         /* not in [0, 1] */
    SIMULATOR_BAD_BRAKE3,         /* not in [0, 1] */
    SIMULATOR_BAD_PAYLOAD,        /* not finite and >= 0 */
    SIMULATOR_DIVERGED            /* non-finite energy after the step */
} SimulatorStatus;

typedef struct {
    /* Parameters. */
    double l1, l2, l3, m1, m2, m3, g_plane;
    double brake2_capacity, brake3_capacity;   /* HUGE_VAL: ideal brake */
    DisturbanceUncertainty uncertainty;
    DisturbanceFriction friction;
    DisturbanceSine hf_torque;
    DisturbanceRandom random_source;
    double internal_step;
    int uncertain, hf, rubbing, random_active, time_varying;
    /* Uncertainty factors and sinusoidal torque at time_terms_at (a cache). */
    double time_terms_at, c_factor, tau_factor, hf_value;
    /* Inputs of the current step. */
    double tau1, payload_mass, cap2, cap3;
    ArmConstants constants;
    /* State: (q1, q2, q3, qd1, qd2, qd3), locking modes and the last outputs. */
    double y[6];
    double qdd[3];
    int locked2, locked3, events_armed;
    double slip_torque2, slip_torque3, slip_dir2, slip_dir3;
    double brake2_torque, brake3_torque, random_torque, energy;
} PassiveArmSimulator;

/* PassiveArmSimulator(params, ...) then reset() at rest. The parameters are taken as
 * checked (the FMI layer checks their declared ranges); capacities >= 0, HUGE_VAL ideal. */
void simulator_init(PassiveArmSimulator *s, double l1, double l2, double l3, double m1,
                    double m2, double m3, double g, double inclination,
                    double brake2_capacity, double brake3_capacity, double f_uncertainty,
                    double b_uncertainty, double uncertainty_period,
                    double friction_viscous, double friction_coulomb,
                    double friction_smoothing_speed, double disturbance_std,
                    uint64_t disturbance_seed, double hf_disturbance_amplitude,
                    double hf_disturbance_frequency, double internal_step);
/* Start from angles q0 and speeds qd0, brakes released, the random stream restarted. */
void simulator_reset(PassiveArmSimulator *s, const double q0[3], const double qd0[3]);
/* Apply the inputs at t without advancing and compute the outputs. */
SimulatorStatus simulator_initialize(PassiveArmSimulator *s, double t, double tau1,
                                     double brake2, double brake3, double payload_mass);
/* Advance from t to t + dt with the inputs held. */
SimulatorStatus simulator_step(PassiveArmSimulator *s, double t, double dt, double tau1,
                               double brake2, double brake3, double payload_mass);
/* The number of RK4 steps a communication step dt takes (for the refusal's message). */
double simulator_internal_steps(const PassiveArmSimulator *s, double dt);
/* Tip position (x, y). */
void simulator_tip(const PassiveArmSimulator *s, double *x, double *y);

#endif
