/* C twin of plant/reduced.py: q''_controlled = f + b tau1 with the other passive joints
 * locked (paper eq. 2.5, 2.8, 2.10). */
#ifndef PA_REDUCED_H
#define PA_REDUCED_H

#include "arm.h"

#define REDUCED_DEFAULT_MIN_COUPLING 1e-3

/* f, b of the reduced model. Returns 0, or 1 when |m31| (joint 3) or |m21| (joint 2) is
 * below min_coupling (plant.reduced.CouplingSingularityError; *coupling then holds it). */
int reduced_model_of(int controlled_joint, const double q[3], const double qd[3],
                     const ArmConstants *k, double min_coupling, double *f, double *b,
                     double *coupling);

#endif
