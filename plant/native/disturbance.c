/* C twin of plant/disturbance.py (see disturbance.h). */
#include "disturbance.h"

#include <math.h>

#define SPLITMIX_GAMMA UINT64_C(0x9E3779B97F4A7C15)
#define SPLITMIX_MUL1 UINT64_C(0xBF58476D1CE4E5B9)
#define SPLITMIX_MUL2 UINT64_C(0x94D049BB133111EB)
#define TWO_TO_MINUS_53 (1.0 / 9007199254740992.0)

int disturbance_uncertainty_active(const DisturbanceUncertainty *u)
{
    return u->f_uncertainty != 0.0 || u->b_uncertainty != 0.0;
}

void disturbance_uncertainty_factors(const DisturbanceUncertainty *u, double t,
                                     double *c_factor, double *tau_factor)
{
    const double s = sin(DISTURBANCE_TWO_PI * t / u->period);
    *c_factor = 1.0 + u->f_uncertainty * s;
    *tau_factor = 1.0 + u->b_uncertainty * s;
}

int disturbance_friction_active(const DisturbanceFriction *f)
{
    return f->viscous != 0.0 || f->coulomb != 0.0;
}

double disturbance_friction_torque(const DisturbanceFriction *f, double qd)
{
    return -f->viscous * qd - f->coulomb * tanh(qd / f->smoothing_speed);
}

int disturbance_sine_active(const DisturbanceSine *s)
{
    return s->amplitude != 0.0;
}

double disturbance_sine_torque(const DisturbanceSine *s, double t)
{
    return s->amplitude * sin(DISTURBANCE_TWO_PI * s->frequency * t);
}

uint64_t disturbance_splitmix64_mix(uint64_t z)
{
    z = (z ^ (z >> 30)) * SPLITMIX_MUL1;
    z = (z ^ (z >> 27)) * SPLITMIX_MUL2;
    return z ^ (z >> 31);
}

void disturbance_random_init(DisturbanceRandom *r, double std, uint64_t seed)
{
    r->std = std;
    r->base_seed = seed;
    disturbance_random_reset(r);
}

void disturbance_random_reset(DisturbanceRandom *r)
{
    disturbance_random_seek(r, r->base_seed, 0);
}

int disturbance_random_active(const DisturbanceRandom *r)
{
    return r->std != 0.0;
}

void disturbance_random_seek(DisturbanceRandom *r, uint64_t seed, uint64_t index)
{
    r->seed = seed;
    r->state0 = disturbance_splitmix64_mix(seed + SPLITMIX_GAMMA);
    r->index = index;
}

double disturbance_random_draw(DisturbanceRandom *r)
{
    /* Words 2k and 2k + 1 are mix(state0 + (2k + 1) gamma) and mix(state0 + (2k + 2)
     * gamma): SplitMix64's state after 2k + 1 and 2k + 2 increments. */
    const uint64_t step = 2u * r->index + 1u;
    const uint64_t w1 = disturbance_splitmix64_mix(r->state0 + step * SPLITMIX_GAMMA);
    const uint64_t w2 =
        disturbance_splitmix64_mix(r->state0 + (step + 1u) * SPLITMIX_GAMMA);
    const double u1 = ((double)(w1 >> 11) + 0.5) * TWO_TO_MINUS_53;
    const double u2 = (double)(w2 >> 11) * TWO_TO_MINUS_53;
    r->index += 1u;
    return r->std * (sqrt(-2.0 * log(u1)) * cos(DISTURBANCE_TWO_PI * u2));
}
