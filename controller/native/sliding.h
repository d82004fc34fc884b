/* C twin of controller/sliding.py: the sliding laws CSMC (eq. 3.8), boundary-layer SMC and
 * AFSC (eq. 4.15, adaptive centres theta' = gamma S phi(S)), torque saturation and the
 * conditional-integration anti-windup of the adaptation. */
#ifndef PA_SLIDING_H
#define PA_SLIDING_H

#include "fuzzy.h"

/* The law codes: the index in controller.sliding.LAWS. */
enum { LAW_CSMC = 0, LAW_BOUNDARY_LAYER = 1, LAW_AFSC = 2 };

typedef struct {
    int law;
    double lambda_s, tau_max;
    double K, phi;                       /* CSMC, boundary layer */
    double gamma, k_robust;              /* AFSC */
    FuzzySystem fuzzy;                   /* AFSC */
    double theta0[FUZZY_SETS];
    double theta[FUZZY_SETS];            /* the adaptive state (AFSC) */
    double last_phi[FUZZY_SETS];         /* phi(S) of the last reaching term (AFSC._phi) */
} SlidingLaw;

typedef struct {
    double S, d_hat, tau;
    int saturated;
} LawOutput;

/* Non-zero when the law is AFSC and mf_center_{i+1} <= mf_center_{i}: then the return
 * value is i (fuzzy_init); the other laws build no fuzzy system and never refuse. */
int sliding_law_init(SlidingLaw *law, int code, double lambda_s, double tau_max, double K,
                     double phi, double gamma, double k_robust,
                     const double theta0[FUZZY_SETS], const double centers[FUZZY_SETS],
                     const double widths[FUZZY_SETS]);
/* One sample of the law (SlidingLaw.control): b_hat away from 0. */
LawOutput sliding_law_control(SlidingLaw *law, double e, double ed, double qdd_ref,
                              double f_hat, double b_hat, double dt);
/* S and d_hat while the output is held, no adaptation (SlidingLaw.hold). */
void sliding_law_hold(SlidingLaw *law, double e, double ed, double *s, double *d_hat);
/* theta back to theta0 (AFSC), nothing for the others. */
void sliding_law_reset(SlidingLaw *law);
/* The centres reported as outputs: theta (AFSC) or zeros. */
void sliding_law_theta(const SlidingLaw *law, double theta[FUZZY_SETS]);

#endif
