/* C twin of controller/nominal.py. */
#include "nominal.h"

#include <math.h>

#include "reduced.h"

void nominal_model_init(NominalModel *m, double l1, double l2, double l3, double m1,
                        double m2, double m3, double g, double inclination,
                        double min_coupling)
{
    m->constants = arm_constants(l1, l2, l3, m1, m2, m3, arm_g_plane(g, inclination));
    m->min_coupling = min_coupling;
}

int nominal_model_eval(const NominalModel *m, int controlled_joint, const double q[3],
                       const double qd[3], double *f_hat, double *b_hat)
{
    double coupling;
    if (isinf(q[1] + q[2]) || (m->constants.g3 != 0.0 && isinf(q[0] + q[1] + q[2])))
        return 2;
    return reduced_model_of(controlled_joint, q, qd, &m->constants, m->min_coupling, f_hat,
                            b_hat, &coupling);
}
