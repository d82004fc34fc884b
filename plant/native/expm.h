/* Matrix exponential of a small dense matrix: the C counterpart of scipy.linalg.expm
 * (scaling and squaring with Pade approximants of degree 3, 5, 7, 9 or 13 picked as
 * Al-Mohy & Higham 2009 do), which the actuators' exact discretisations use in Python
 * (plant/actuators/dc_motor.py directly, plant/actuators/torque_loop.py through
 * control.sample_system's zero-order hold). */
#ifndef PA_EXPM_H
#define PA_EXPM_H

/* Largest order handled (the DC motor's Van Loan matrix is 9 x 9). */
#define EXPM_MAX_N 9

/* e = exp(a), both n x n row-major, 1 <= n <= EXPM_MAX_N (a and e may not overlap).
 * Returns 0, or 1 when a is not finite or the Pade denominator is singular (then e is
 * unspecified). */
int expm_dense(int n, const double *a, double *e);

/* The Pade degree (3, 5, 7, 9 or 13) and the scaling s (exp(A) = exp(A 2^-s)^(2^s))
 * expm_dense uses for a, as scipy's pick_pade_structure picks them; 0 and 0 for a
 * diagonal a (exponentiated entry by entry). Returns 0, or 1 as expm_dense would. */
int expm_pade_structure(int n, const double *a, int *degree, int *scaling);

#endif
