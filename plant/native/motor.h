/* C twin of plant/actuators/motor.py: the datasheet constants of a joint-1 drive (DC servo
 * motor, its drive's limits and a gearbox) and the constants derived from them. */
#ifndef PA_MOTOR_H
#define PA_MOTOR_H

typedef struct {
    double resistance;         /* R, Ohm */
    double inductance;         /* L, H */
    double torque_constant;    /* k_t, N.m/A */
    double back_emf_constant;  /* k_e, V.s/rad */
    double rotor_inertia;      /* J_m, kg.m2 */
    double gear_ratio;         /* N, motor speed / joint speed */
    double gear_efficiency;    /* eta in (0, 1] */
    double voltage_max;        /* supply voltage, V */
    double current_max;        /* peak current of the drive, A */
    double current_rated;      /* continuous current, A (reported only) */
    double friction_coulomb;   /* at the joint, N.m */
    double friction_viscous;   /* at the joint, N.m.s/rad */
    double gear_stiffness;     /* at the joint, N.m/rad */
    double gear_damping;       /* at the joint, N.m.s/rad */
    double backlash;           /* total, at the joint, rad */
} MotorParameters;

/* RE40_HD160, the default drive (maxon RE 40 class behind a ratio-160 harmonic drive). */
void motor_defaults(MotorParameters *m);

double motor_torque_per_ampere(const MotorParameters *m);         /* eta N k_t */
double motor_back_emf_per_joint_speed(const MotorParameters *m);  /* k_e N */
double motor_reflected_inertia(const MotorParameters *m);         /* J_m N^2 */
double motor_electrical_time_constant(const MotorParameters *m);  /* L / R */
double motor_gear_natural_frequency(const MotorParameters *m);    /* sqrt(k_g / J_m N^2) */
/* Steady joint torque with the joint held, without Coulomb friction (N.m). */
double motor_stall_torque(const MotorParameters *m, double voltage);
/* Steady joint speed with no load torque (rad/s), current below the limit. */
double motor_no_load_speed(const MotorParameters *m, double voltage);

#endif
