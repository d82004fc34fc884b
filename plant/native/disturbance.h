/* C twin of plant/disturbance.py: the uncertainty of eq. 5.2-5.4, joint friction, and the
 * sinusoidal and random torques on joint 1. The random torque is the project's own
 * SplitMix64/Box-Muller stream (described in plant/disturbance.py), so it draws the same
 * numbers as the Python bit for bit. */
#ifndef PA_DISTURBANCE_H
#define PA_DISTURBANCE_H

#include <stdint.h>

/* 2.0 * math.pi as a double. */
#define DISTURBANCE_TWO_PI 6.283185307179586

/* c scaled by 1 + f sin(2 pi t / period), tau1 by 1 + b sin(2 pi t / period). */
typedef struct {
    double f_uncertainty, b_uncertainty, period;
} DisturbanceUncertainty;

int disturbance_uncertainty_active(const DisturbanceUncertainty *u);
void disturbance_uncertainty_factors(const DisturbanceUncertainty *u, double t,
                                     double *c_factor, double *tau_factor);

/* -viscous qd - coulomb tanh(qd / smoothing_speed) on every joint. */
typedef struct {
    double viscous, coulomb, smoothing_speed;
} DisturbanceFriction;

int disturbance_friction_active(const DisturbanceFriction *f);
double disturbance_friction_torque(const DisturbanceFriction *f, double qd);

/* amplitude sin(2 pi frequency t) on joint 1 (plant.disturbance.HighFrequencyTorque). */
typedef struct {
    double amplitude, frequency;
} DisturbanceSine;

int disturbance_sine_active(const DisturbanceSine *s);
double disturbance_sine_torque(const DisturbanceSine *s, double t);

/* std times a normal draw per call (plant.disturbance.RandomTorque). The position is the
 * seed and the index of the next draw: draw k depends on nothing else. */
typedef struct {
    double std;
    uint64_t base_seed;   /* the parameter: reset restarts its stream */
    uint64_t seed;     /* of the stream being read (the Python's _stream_seed) */
    uint64_t state0;   /* SplitMix64 state before word 0: mix(seed + gamma) */
    uint64_t index;    /* of the next draw */
} DisturbanceRandom;

/* SplitMix64's output function (Steele, Lea and Flood 2014). */
uint64_t disturbance_splitmix64_mix(uint64_t z);
void disturbance_random_init(DisturbanceRandom *r, double std, uint64_t seed);
int disturbance_random_active(const DisturbanceRandom *r);
/* Restart the stream of the parameter's seed. */
void disturbance_random_reset(DisturbanceRandom *r);
/* Go to draw `index` of the stream of `seed` (an FMU state's position). */
void disturbance_random_seek(DisturbanceRandom *r, uint64_t seed, uint64_t index);
double disturbance_random_draw(DisturbanceRandom *r);

#endif
