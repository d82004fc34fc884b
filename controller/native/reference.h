/* C twin of controller/reference.py: the sinusoid and the rest-to-rest quintic move,
 * each with its analytic velocity and acceleration. */
#ifndef PA_REFERENCE_H
#define PA_REFERENCE_H

typedef struct {
    double amplitude, frequency, offset;
} SinusoidReference;

typedef struct {
    double start, target, start_time, duration;
} QuinticReference;

/* (q_ref, qd_ref, qdd_ref) at t into r[3]. */
void sinusoid_reference_evaluate(const SinusoidReference *ref, double t, double r[3]);
void quintic_reference_evaluate(const QuinticReference *ref, double t, double r[3]);
/* start_time + duration, computed as the Python property does (every call). */
double quintic_reference_end_time(const QuinticReference *ref);

#endif
