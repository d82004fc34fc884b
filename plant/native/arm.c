#include "arm.h"

#include <math.h>

ArmConstants arm_constants(double l1, double l2, double l3, double m1, double m2,
                           double m3, double g_plane)
{
    ArmConstants k;
    k.m33 = m3 * l3 * l3;
    k.k2 = l1 * l2 * (m2 + m3);
    k.k23 = l1 * l3 * m3;
    k.k3 = l2 * l3 * m3;
    k.m22_0 = (m2 + m3) * l2 * l2 + k.m33;
    k.m11_0 = (m1 + m2 + m3) * l1 * l1;
    k.g1 = g_plane * (m1 + m2 + m3) * l1;
    k.g2 = g_plane * (m2 + m3) * l2;
    k.g3 = g_plane * m3 * l3;
    return k;
}

double arm_g_plane(double g, double inclination)
{
    return g * sin(inclination);
}

DynamicsTerms dynamics_terms(double q1, double q2, double q3, double qd1, double qd2,
                             double qd3, const ArmConstants *k)
{
    DynamicsTerms t;
    const double q23 = q2 + q3;
    const double k2_cos2 = k->k2 * cos(q2);
    const double k3_cos3 = k->k3 * cos(q3);
    const double k23_cos23 = k->k23 * cos(q23);
    const double h2 = k->k2 * sin(q2);
    const double h23 = k->k23 * sin(q23);
    const double h3 = k->k3 * sin(q3);
    const double w1_sq = qd1 * qd1;
    const double w12 = qd1 + qd2;
    const double w12_sq = w12 * w12;
    const double w123 = w12 + qd3;
    const double w123_sq = w123 * w123;
    const double h3_outer = h3 * (w123_sq - w12_sq);

    t.m33 = k->m33;
    t.m23 = k->m33 + k3_cos3;
    t.m13 = t.m23 + k23_cos23;
    t.m22 = k->m22_0 + 2.0 * k3_cos3;
    t.m12 = t.m22 + k2_cos2 + k23_cos23;
    t.m11 = t.m12 + k->m11_0 + k2_cos2 + k23_cos23;
    t.c3 = h23 * w1_sq + h3 * w12_sq;
    t.c2 = (h2 + h23) * w1_sq - h3_outer;
    t.c1 = -h2 * (w12_sq - w1_sq) - h23 * (w123_sq - w1_sq) - h3_outer;
    if (k->g3 != 0.0) {
        const double q12 = q1 + q2;
        const double gravity3 = k->g3 * cos(q12 + q3);
        const double gravity2 = gravity3 + k->g2 * cos(q12);
        t.c3 += gravity3;
        t.c2 += gravity2;
        t.c1 += gravity2 + k->g1 * cos(q1);
    }
    return t;
}

double kinetic_energy_of(const DynamicsTerms *t, double qd1, double qd2, double qd3)
{
    return (0.5 * (t->m11 * qd1 * qd1 + t->m22 * qd2 * qd2 + t->m33 * qd3 * qd3)
            + t->m12 * qd1 * qd2 + t->m13 * qd1 * qd3 + t->m23 * qd2 * qd3);
}

double potential_energy_of(double q1, double q2, double q3, const ArmConstants *k)
{
    double q12;
    if (k->g3 == 0.0)
        return 0.0;
    q12 = q1 + q2;
    return k->g1 * sin(q1) + k->g2 * sin(q12) + k->g3 * sin(q12 + q3);
}

void joint_positions(double q1, double q2, double q3, double l1, double l2, double l3,
                     double xy[6])
{
    const double a12 = q1 + q2;
    const double a123 = a12 + q3;
    xy[0] = l1 * cos(q1);
    xy[1] = l1 * sin(q1);
    xy[2] = xy[0] + l2 * cos(a12);
    xy[3] = xy[1] + l2 * sin(a12);
    xy[4] = xy[2] + l3 * cos(a123);
    xy[5] = xy[3] + l3 * sin(a123);
}
