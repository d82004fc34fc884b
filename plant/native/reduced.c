#include "reduced.h"

#include <math.h>

int reduced_model_of(int controlled_joint, const double q[3], const double qd[3],
                     const ArmConstants *k, double min_coupling, double *f, double *b,
                     double *coupling)
{
    const double qd2 = controlled_joint == 2 ? qd[1] : 0.0;
    const double qd3 = controlled_joint == 3 ? qd[2] : 0.0;
    const DynamicsTerms t = dynamics_terms(q[0], q[1], q[2], qd[0], qd2, qd3, k);
    double m_jj, c_j, det;
    if (controlled_joint == 1) {
        *f = -t.c1 / t.m11;
        *b = 1.0 / t.m11;
        *coupling = t.m11;
        return 0;
    }
    if (controlled_joint == 3) {
        *coupling = t.m13;
        m_jj = t.m33;
        c_j = t.c3;
    } else {
        *coupling = t.m12;
        m_jj = t.m22;
        c_j = t.c2;
    }
    if (!(fabs(*coupling) >= min_coupling))
        return 1;
    det = t.m11 * m_jj - *coupling * *coupling;
    *f = (*coupling * t.c1 - t.m11 * c_j) / det;
    *b = -*coupling / det;
    return 0;
}
