/* C twin of controller/nominal.py: the reduced models of the nominal arm,
 * q''_controlled = f_hat + b_hat tau1. */
#ifndef PA_NOMINAL_H
#define PA_NOMINAL_H

#include "arm.h"

typedef struct {
    ArmConstants constants;
    double min_coupling;
} NominalModel;

void nominal_model_init(NominalModel *m, double l1, double l2, double l3, double m1,
                        double m2, double m3, double g, double inclination,
                        double min_coupling);
/* 0 and (f_hat, b_hat); 1 where the coupling to the controlled joint is lost
 * (plant.reduced.CouplingSingularityError); 2 where a sum of finite angles overflows to
 * an infinity, whose cosine Python's math.cos refuses (ValueError: math domain error). */
int nominal_model_eval(const NominalModel *m, int controlled_joint, const double q[3],
                       const double qd[3], double *f_hat, double *b_hat);

#endif
