/* C twin of controller/digital.py: the digital SlidingController. One sample per call:
 * the measurements at t, the controlled joint and its reference (a fixed joint tracking
 * the sinusoid, or the point-to-point supervisor), the nominal reduced model, the sliding
 * law, the brakes, and the torque or (through the current loop) voltage output, all held
 * over [t, t + dt]. Where the coupling to the controlled joint is lost the torque is held
 * and the adaptation frozen. */
#ifndef PA_DIGITAL_H
#define PA_DIGITAL_H

#include "current_loop.h"
#include "nominal.h"
#include "reference.h"
#include "sliding.h"
#include "supervisor.h"

enum { CONTROLLER_SUPERVISOR_MODE = 0, CONTROLLER_VOLTAGE_OUTPUT = 1 };

/* The declared parameters of controller.digital.PARAMETERS, by name. */
typedef struct {
    int law, mode;
    double lambda_s, tau_max, K, phi, gamma, k_robust;
    double theta0[FUZZY_SETS], mf_center[FUZZY_SETS], mf_width[FUZZY_SETS];
    double l1, l2, l3, m1, m2, m3, g, inclination;
    double ref_amplitude, ref_frequency, ref_offset;
    double target_q[3];
    int output_mode;
    double motor_resistance, motor_inductance, motor_torque_constant,
        motor_back_emf_constant, motor_gear_ratio, motor_gear_efficiency,
        motor_voltage_max, motor_current_max, current_loop_bandwidth;
} SlidingControllerParameters;

/* ControllerOutput: the outputs of one sample, held over it. */
typedef struct {
    double tau1_cmd, brake2_cmd, brake3_cmd, S, e, q_ref, d_hat;
    double theta[FUZZY_SETS];  /* the centres that gave d_hat (before the adaptation) */
    int singular;
    double tau_demand;
    int saturated;
    int controlled_joint;
    double voltage_cmd;
} ControllerOutput;

typedef struct {
    int mode;
    SlidingLaw law;
    NominalModel nominal;
    SinusoidReference reference;
    PointToPointSupervisor supervisor;
    int has_stage;               /* voltage output */
    VoltageOutputStage stage;
    ControllerOutput output;     /* held output (its tau_demand is held while singular) */
    double refused;              /* the value the last error code is about */
} SlidingController;

/* Why initialisation or a step refuses, as the Python raises ValueError. */
enum {
    CONTROLLER_OK = 0,
    CONTROLLER_MF_ORDER,      /* AFSC: mf_center_{bad+1} <= mf_center_{bad} */
    CONTROLLER_BACK_EMF,      /* motor_back_emf_constant * motor_gear_ratio not finite */
    CONTROLLER_NYQUIST,       /* current_loop_bandwidth * dt >= pi */
    CONTROLLER_CURRENT_REF,   /* the current reference is not finite */
    /* Where the Python raises other than ValueError (its FMU then fails naming the
     * exception only); the C refuses there too, naming the value. */
    CONTROLLER_REFERENCE_DOMAIN, /* ref_frequency * t is infinite: math.sin refuses it */
    CONTROLLER_NOMINAL_DOMAIN, /* q2 + q3 (or q1 + q2 + q3) infinite: math.cos refuses it */
    CONTROLLER_ZERO_GAIN,     /* b_hat == 0 (overflowed nominal arm): ZeroDivisionError */
    CONTROLLER_DESIGN_ZERO,   /* 1 - exp(-dt R / L) == 0: ZeroDivisionError */
    CONTROLLER_TORQUE_ZERO    /* eta N k_t == 0: ZeroDivisionError */
};

/* SlidingController.from_parameters (values in their declared ranges). A CONTROLLER_
 * code; for CONTROLLER_MF_ORDER, *bad is the index i of mf_center_{i+1}. */
int sliding_controller_init(SlidingController *c, const SlidingControllerParameters *p,
                            int *bad);
/* SlidingController.step: the outputs into c->output (unchanged on an error code, the
 * refused value then in c->refused: the bandwidth, the current reference, ref_frequency *
 * t, b_hat, dt or torque_per_ampere). */
int sliding_controller_step(SlidingController *c, double t, double dt, const double q[3],
                            const double qd[3], double current);
/* SlidingController.preview: the outputs of a sample at t into c->output, no other state
 * moved; a voltage output gives its feed-forward voltage. A CONTROLLER_ code (those of a
 * step without the output stage). */
int sliding_controller_preview(SlidingController *c, double t, const double q[3],
                                const double qd[3]);

#endif
