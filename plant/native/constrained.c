/* C twin of plant/constrained.py (see constrained.h). */
#include "constrained.h"

void constrained_accelerations(double m11, double m12, double m13, double m22, double m23,
                               double m33, double r1, double r2, double r3, int locked2,
                               int locked3, double out[5])
{
    if (locked2 && locked3) {
        const double qdd1 = r1 / m11;
        out[0] = qdd1;
        out[1] = 0.0;
        out[2] = 0.0;
        out[3] = m12 * qdd1 - r2;
        out[4] = m13 * qdd1 - r3;
    } else if (locked2) {
        const double det = m11 * m33 - m13 * m13;
        const double qdd1 = (m33 * r1 - m13 * r3) / det;
        const double qdd3 = (m11 * r3 - m13 * r1) / det;
        out[0] = qdd1;
        out[1] = 0.0;
        out[2] = qdd3;
        out[3] = m12 * qdd1 + m23 * qdd3 - r2;
        out[4] = 0.0;
    } else if (locked3) {
        const double det = m11 * m22 - m12 * m12;
        const double qdd1 = (m22 * r1 - m12 * r2) / det;
        const double qdd2 = (m11 * r2 - m12 * r1) / det;
        out[0] = qdd1;
        out[1] = qdd2;
        out[2] = 0.0;
        out[3] = 0.0;
        out[4] = m13 * qdd1 + m23 * qdd2 - r3;
    } else {
        /* The adjugate of the symmetric M, then Cramer's rule, as in the Python. */
        const double a11 = m22 * m33 - m23 * m23;
        const double a12 = m13 * m23 - m12 * m33;
        const double a13 = m12 * m23 - m13 * m22;
        const double a22 = m11 * m33 - m13 * m13;
        const double a23 = m12 * m13 - m11 * m23;
        const double a33 = m11 * m22 - m12 * m12;
        const double det = m11 * a11 + m12 * a12 + m13 * a13;
        out[0] = (a11 * r1 + a12 * r2 + a13 * r3) / det;
        out[1] = (a12 * r1 + a22 * r2 + a23 * r3) / det;
        out[2] = (a13 * r1 + a23 * r2 + a33 * r3) / det;
        out[3] = 0.0;
        out[4] = 0.0;
    }
}

void constrained_locking_velocities(double m11, double m12, double m13, double m22,
                                    double m23, double m33, double qd1, double qd2,
                                    double qd3, int locked2, int locked3, double out[3])
{
    const double p1 = m11 * qd1 + m12 * qd2 + m13 * qd3;
    if (locked2 && locked3) {
        out[0] = p1 / m11;
        out[1] = 0.0;
        out[2] = 0.0;
    } else if (locked2) {
        const double p3 = m13 * qd1 + m23 * qd2 + m33 * qd3;
        const double det = m11 * m33 - m13 * m13;
        out[0] = (m33 * p1 - m13 * p3) / det;
        out[1] = 0.0;
        out[2] = (m11 * p3 - m13 * p1) / det;
    } else if (locked3) {
        const double p2 = m12 * qd1 + m22 * qd2 + m23 * qd3;
        const double det = m11 * m22 - m12 * m12;
        out[0] = (m22 * p1 - m12 * p2) / det;
        out[1] = (m11 * p2 - m12 * p1) / det;
        out[2] = 0.0;
    } else {
        out[0] = qd1;
        out[1] = qd2;
        out[2] = qd3;
    }
}
