/* C twin of controller/sliding.py (same operations in the same order). */
#include "sliding.h"

#include <math.h>

static double sgn(double x)
{
    if (x > 0.0)
        return 1.0;
    if (x < 0.0)
        return -1.0;
    return 0.0;
}

static double sat(double x)
{
    if (x > 1.0)
        return 1.0;
    if (x < -1.0)
        return -1.0;
    return x;
}

int sliding_law_init(SlidingLaw *law, int code, double lambda_s, double tau_max, double K,
                     double phi, double gamma, double k_robust,
                     const double theta0[FUZZY_SETS], const double centers[FUZZY_SETS],
                     const double widths[FUZZY_SETS])
{
    int i, bad = 0;
    law->law = code;
    law->lambda_s = lambda_s;
    law->tau_max = tau_max;
    law->K = K;
    law->phi = phi;
    law->gamma = gamma;
    law->k_robust = k_robust;
    for (i = 0; i < FUZZY_SETS; ++i) {
        law->theta0[i] = code == LAW_AFSC ? theta0[i] : 0.0;
        law->theta[i] = law->theta0[i];
    }
    /* Only AFSC builds its FuzzySystem (make_law), so only AFSC checks the centres. */
    bad = fuzzy_init(&law->fuzzy, centers, widths);
    if (code == LAW_AFSC) {
        fuzzy_regressor(&law->fuzzy, 0.0, law->last_phi);
        return bad;
    }
    for (i = 0; i < FUZZY_SETS; ++i)
        law->last_phi[i] = 0.0;
    return 0;
}

/* r(S) and the disturbance estimate d_hat it contains. */
static double reaching_term(SlidingLaw *law, double s, double *d_hat)
{
    double y = 0.0;
    int i;
    switch (law->law) {
    case LAW_CSMC:
        *d_hat = 0.0;
        return law->K * sgn(s);
    case LAW_BOUNDARY_LAYER:
        *d_hat = 0.0;
        return law->K * sat(s / law->phi);
    default:
        fuzzy_regressor(&law->fuzzy, s, law->last_phi);
        for (i = 0; i < FUZZY_SETS; ++i)
            y += law->theta[i] * law->last_phi[i];
        *d_hat = y;
        return y + law->k_robust * sgn(s);
    }
}

static void adapt(SlidingLaw *law, double s, double dt, int deepens_saturation)
{
    double gain;
    int i;
    if (law->law != LAW_AFSC || deepens_saturation)
        return;
    /* Exact integral of theta' = gamma S phi(S) over the sample, S being held. */
    gain = law->gamma * dt * s;
    for (i = 0; i < FUZZY_SETS; ++i)
        law->theta[i] = law->theta[i] + gain * law->last_phi[i];
}

LawOutput sliding_law_control(SlidingLaw *law, double e, double ed, double qdd_ref,
                              double f_hat, double b_hat, double dt)
{
    LawOutput out;
    double r, tau;
    const double s = ed + law->lambda_s * e;
    const double tau_max = law->tau_max;
    r = reaching_term(law, s, &out.d_hat);
    tau = (-f_hat + qdd_ref - law->lambda_s * ed - r) / b_hat;
    out.saturated = tau > tau_max || tau < -tau_max;
    /* Anti-windup: no adaptation that moves the unsaturated torque further out. */
    adapt(law, s, dt, out.saturated && (tau * s * b_hat < 0.0));
    if (out.saturated)
        tau = tau > 0.0 ? tau_max : -tau_max;
    out.S = s;
    out.tau = tau;
    return out;
}

void sliding_law_hold(SlidingLaw *law, double e, double ed, double *s, double *d_hat)
{
    *s = ed + law->lambda_s * e;
    (void)reaching_term(law, *s, d_hat);
}

void sliding_law_reset(SlidingLaw *law)
{
    int i;
    for (i = 0; i < FUZZY_SETS; ++i)
        law->theta[i] = law->theta0[i];
}

void sliding_law_theta(const SlidingLaw *law, double theta[FUZZY_SETS])
{
    int i;
    for (i = 0; i < FUZZY_SETS; ++i)
        theta[i] = law->law == LAW_AFSC ? law->theta[i] : 0.0;
}
