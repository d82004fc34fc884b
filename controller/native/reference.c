/* C twin of controller/reference.py (same operations in the same order). */
#include "reference.h"

#include <math.h>

void sinusoid_reference_evaluate(const SinusoidReference *ref, double t, double r[3])
{
    const double w = ref->frequency;
    const double a_sin = ref->amplitude * sin(w * t);
    r[0] = ref->offset + a_sin;
    r[1] = ref->amplitude * w * cos(w * t);
    r[2] = -w * w * a_sin;
}

double quintic_reference_end_time(const QuinticReference *ref)
{
    return ref->start_time + ref->duration;
}

void quintic_reference_evaluate(const QuinticReference *ref, double t, double r[3])
{
    const double tau = (t - ref->start_time) / ref->duration;
    double dist, tau2, position, velocity, acceleration;
    if (tau <= 0.0) {
        r[0] = ref->start;
        r[1] = r[2] = 0.0;
        return;
    }
    if (tau >= 1.0) {
        r[0] = ref->target;
        r[1] = r[2] = 0.0;
        return;
    }
    dist = ref->target - ref->start;
    tau2 = tau * tau;
    position = tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2);
    velocity = 30.0 * tau2 * (1.0 - 2.0 * tau + tau2);
    acceleration = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau2);
    r[0] = ref->start + dist * position;
    r[1] = dist * velocity / ref->duration;
    r[2] = dist * acceleration / (ref->duration * ref->duration);
}
