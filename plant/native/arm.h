/* C twin of plant/arm.py: M(q) and c(q, qd) of the three-link arm in plain doubles, the
 * same operations in the same order as the Python (so the results are bit-identical). */
#ifndef PA_ARM_H
#define PA_ARM_H

/* The configuration-independent products (plant.arm.arm_constants). */
typedef struct {
    double k2, k23, k3, m33, m22_0, m11_0, g1, g2, g3;
} ArmConstants;

/* Entries of M (symmetric) and c (plant.arm.dynamics_terms). */
typedef struct {
    double m11, m12, m13, m22, m23, m33, c1, c2, c3;
} DynamicsTerms;

ArmConstants arm_constants(double l1, double l2, double l3, double m1, double m2,
                           double m3, double g_plane);
/* In-plane gravity g sin(inclination) (ArmParameters.g_plane). */
double arm_g_plane(double g, double inclination);
DynamicsTerms dynamics_terms(double q1, double q2, double q3, double qd1, double qd2,
                             double qd3, const ArmConstants *k);
double kinetic_energy_of(const DynamicsTerms *t, double qd1, double qd2, double qd3);
double potential_energy_of(double q1, double q2, double q3, const ArmConstants *k);
/* (x2, y2, x3, y3, x_tip, y_tip) into xy[6] (plant.arm.joint_positions). */
void joint_positions(double q1, double q2, double q3, double l1, double l2, double l3,
                     double xy[6]);

#endif
