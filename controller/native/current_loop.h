/* C twin of the non-design part of controller/current_loop.py: the PI current loop with
 * back-EMF feed-forward and clamping anti-windup (CurrentLoop), the voltage output stage
 * (VoltageOutputStage), and the closed-form gains of design_current_loop (its margins,
 * measured with python-control, are reporting only and not computed here). */
#ifndef PA_CURRENT_LOOP_H
#define PA_CURRENT_LOOP_H

typedef struct {
    double kp, ki;
    double back_emf_per_joint_speed;
    double voltage_max, current_max;
    double integral;     /* state */
    int saturated;       /* state */
} CurrentLoop;

typedef struct {
    double resistance, inductance;
    double torque_per_ampere;
    double bandwidth;
    int has_design;               /* design is not None */
    double design_sample_time;    /* the period the gains are for */
    CurrentLoop loop;
} VoltageOutputStage;

/* The design_current_loop gains (delay 0). 0; 1 when bandwidth * sample_time is not
 * below pi (the Nyquist frequency); 2 when 1 - exp(-T R / L) is 0 (underflow: the Python
 * divides by it and raises ZeroDivisionError). */
int current_loop_gains(double resistance, double inductance, double sample_time,
                       double bandwidth, double *kp, double *ki);
/* The terminal voltage held over dt (CurrentLoop.step; the inputs finite). */
double current_loop_step(CurrentLoop *loop, double dt, double current_ref, double current,
                         double omega);

void voltage_output_stage_init(VoltageOutputStage *stage, double resistance,
                               double inductance, double torque_constant,
                               double back_emf_constant, double gear_ratio,
                               double gear_efficiency, double voltage_max,
                               double current_max, double bandwidth);
/* math.isclose(a, b, rel_tol) with abs_tol 0, as CPython computes it. */
int current_loop_isclose(double a, double b, double rel_tol);
/* Why VoltageOutputStage.step would raise, or 0 for none. */
enum {
    STAGE_OK = 0,
    STAGE_NYQUIST = 1,          /* design_current_loop: bandwidth at or above pi / dt */
    STAGE_DESIGN_ZERO = 2,      /* design_current_loop: 1 - exp(-T R / L) == 0 */
    STAGE_TORQUE_ZERO = 3,      /* torque_per_ampere == 0 (eta N k_t underflowed) */
    STAGE_CURRENT_REF = 4       /* CurrentLoop.step: the current reference is not finite */
};
/* One sample: the voltage held over dt into *voltage; a STAGE_ code, in the order the
 * Python meets them. On a design error nothing changed; after it the new design is kept
 * (as in the Python). */
int voltage_output_stage_step(VoltageOutputStage *stage, double dt, double tau_demand,
                              double current, double omega, double *voltage);
/* The voltage before any sample: integral plus back-EMF feed-forward, saturated. */
double voltage_output_stage_feed_forward(const VoltageOutputStage *stage, double omega);

#endif
