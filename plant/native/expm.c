/* C twin of scipy.linalg.expm (scipy 1.17: linalg/_matfuncs.py over
 * linalg/src/_matfuncs_expm.c) for the small dense real matrices of the actuators'
 * discretisations (plant/actuators/dc_motor.py, plant/actuators/torque_loop.py).
 *
 * The same algorithm in the same order as scipy's, so that the degree and scaling chosen
 * are the same and the results agree to rounding: the degree m and the scaling s from the
 * exact 1-norms of A^4, A^6, A^8, A^10 and a power-iterated bound on the 1-norm of
 * |A|^(2m+1) (Al-Mohy & Higham 2009 as scipy implements it); U and V of the [m/m] Pade
 * approximant (Higham 2005); X = (V - U)^-1 U by an LU factorisation with partial pivoting
 * of (V - U)^T, which is what LAPACK factorises when handed a row-major array; then
 * exp(A) ~ (I + 2X)^(2^s). The products and the factorisation are plain loops where scipy
 * calls OpenBLAS (whose kernels use fused multiply-adds and their own summation order),
 * so results differ from scipy's in the last bits.
 * A triangular input is squared as scipy squares it (Higham's Code Fragment 2.1); no
 * actuator matrix is triangular (their A couples current and speed both ways). */
#include <float.h>
#include <math.h>
#include <string.h>

#include "expm.h"

#define NN (EXPM_MAX_N * EXPM_MAX_N)

/* Beyond this scaling 2^-s underflows for any finite input: refused. */
#define MAX_SCALING 1000

static const double THETA[5] = {1.495585217958292e-002, 2.539398330063230e-001,
                                9.504178996162932e-001, 2.097847961257068e+000,
                                4.250000000000000e+000};
/* Leading coefficients of the backward-error series of degrees 3, 5, 7, 9, 13. */
static const double ERROR_COEFF[5] = {1.1191048088221578e-11, 1.1167770708198077e-06,
                                      4.9826124310493469e-01, 6.5662862500000000e+05,
                                      1.2573361865339437e+19};
static const double B3[3] = {120.0, 60.0, 12.0};
static const double B5[5] = {30240.0, 15120.0, 3360.0, 420.0, 30.0};
static const double B7[7] = {17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0,
                             56.0};
static const double B9[9] = {17643225600.0, 8821612800.0, 2075673600.0, 302702400.0,
                             30270240.0, 2162160.0, 110880.0, 3960.0, 90.0};
static const double B13[13] = {64764752532480000.0, 32382376266240000.0,
                               7771770303897600.0, 1187353796428800.0, 129060195264000.0,
                               10559470521600.0, 670442572800.0, 33522128640.0,
                               1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0};

/* out = c + x y (c may be out; x, y may not); c NULL for out = x y. The sum over k comes
 * first and is added to c last, as a BLAS gemm with beta = 1 does. */
static void mat_mul(int n, const double *x, const double *y, const double *c, double *out)
{
    int i, j, k;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) {
            double sum = 0.0;
            for (k = 0; k < n; k++)
                sum += x[i * n + k] * y[k * n + j];
            out[i * n + j] = c ? c[i * n + j] + sum : sum;
        }
    }
}

/* The largest column sum of |a|, rows accumulated in order (scipy's dnorm1). */
static double norm1(int n, const double *a)
{
    double work[EXPM_MAX_N], largest = 0.0;
    int i, j;
    for (j = 0; j < n; j++)
        work[j] = fabs(a[j]);
    for (i = 1; i < n; i++)
        for (j = 0; j < n; j++)
            work[j] += fabs(a[i * n + j]);
    for (j = 0; j < n; j++)
        if (work[j] > largest)
            largest = work[j];
    return largest;
}

/* w <- (|A|^T)^count w: the 1-norm bound's power iteration (scipy's dgemv on the
 * row-major |A|, which BLAS reads as its transpose). */
static void spin(int n, const double *abs_a, double *w, int count)
{
    double next[EXPM_MAX_N];
    int c, i, j;
    for (c = 0; c < count; c++) {
        for (j = 0; j < n; j++) {
            double sum = 0.0;
            for (i = 0; i < n; i++)
                sum += abs_a[i * n + j] * w[i];
            next[j] = sum;
        }
        memcpy(w, next, (size_t)n * sizeof *w);
    }
}

static double largest_of(int n, const double *w)
{
    double largest = 0.0;
    int i;
    for (i = 0; i < n; i++)
        if (w[i] > largest)
            largest = w[i];
    return largest;
}

/* max(0, ceil(x)) as an int; NaN and -inf (a zero bound) give 0, a huge x MAX_SCALING + 1
 * (refused by the caller; C leaves the conversion of such doubles undefined). */
static int positive_ceil(double x)
{
    const double r = ceil(x);
    if (!(r > 0.0))
        return 0;
    return r > MAX_SCALING ? MAX_SCALING + 1 : (int)r;
}

/* The extra scaling the backward-error bound asks of degree m (scipy's `lm`). */
static int error_scaling(int n, const double *w, double norm_a, double coeff, double order)
{
    return positive_ceil(log2(largest_of(n, w) / norm_a / coeff) / order);
}

/* Solve m x = b for x (n x n, row-major), factorising f = m^T with partial pivoting as
 * LAPACK's dgetrf does and solving with its transpose as dgetrs('T'). 1 if singular. */
static int solve(int n, const double *m, const double *b, double *x)
{
    double f[NN];
    int pivot[EXPM_MAX_N];
    int i, j, k, c;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            f[i * n + j] = m[j * n + i];
    for (j = 0; j < n; j++) {
        int p = j;
        double largest = fabs(f[j * n + j]);
        for (i = j + 1; i < n; i++) {
            if (fabs(f[i * n + j]) > largest) {
                largest = fabs(f[i * n + j]);
                p = i;
            }
        }
        if (!(largest > 0.0) || !isfinite(largest))
            return 1;
        pivot[j] = p;
        if (p != j) {
            for (k = 0; k < n; k++) {
                const double t = f[j * n + k];
                f[j * n + k] = f[p * n + k];
                f[p * n + k] = t;
            }
        }
        if (largest >= DBL_MIN) {
            const double r = 1.0 / f[j * n + j];
            for (i = j + 1; i < n; i++)
                f[i * n + j] *= r;
        } else {
            for (i = j + 1; i < n; i++)
                f[i * n + j] /= f[j * n + j];
        }
        for (i = j + 1; i < n; i++)
            for (k = j + 1; k < n; k++)
                f[i * n + k] -= f[i * n + j] * f[j * n + k];
    }
    /* f = P^T L U, so m = f^T gives U^T L^T P x = b. */
    for (c = 0; c < n; c++) {
        for (i = 0; i < n; i++) {
            double t = b[i * n + c];
            for (k = 0; k < i; k++)
                t -= f[k * n + i] * x[k * n + c];
            x[i * n + c] = t / f[i * n + i];
        }
        for (i = n - 1; i >= 0; i--) {
            double t = x[i * n + c];
            for (k = i + 1; k < n; k++)
                t -= f[k * n + i] * x[k * n + c];
            x[i * n + c] = t;
        }
    }
    for (j = n - 1; j >= 0; j--) {
        if (pivot[j] != j) {
            for (c = 0; c < n; c++) {
                const double t = x[j * n + c];
                x[j * n + c] = x[pivot[j] * n + c];
                x[pivot[j] * n + c] = t;
            }
        }
    }
    return 0;
}

static void add_diagonal(int n, double *a, double value)
{
    int i;
    for (i = 0; i < n; i++)
        a[i * n + i] += value;
}

/* The degree m and scaling s for a (finite, not diagonal), as scipy's
 * pick_pade_structure; am gets A, A^2, A^4, A^6 (scaled by 2^-s, 4^-s, 16^-s, 64^-s at
 * degree 13) and A^8 (from degree 7 up; A^10 at degree 13). 1 if the scaling would
 * underflow every entry. */
static int pade_structure(int n, const double *a, double am[5][NN], int *degree, int *scaling)
{
    double abs_a[NN], w[EXPM_MAX_N];
    double norm_a, d4, d6, d8 = 0.0, d10, eta0, eta2 = 0.0;
    const int nn = n * n;
    int i, k, m, s = 0;

    for (k = 0; k < nn; k++)
        abs_a[k] = fabs(a[k]);
    for (i = 0; i < n; i++)
        w[i] = 1.0;
    spin(n, abs_a, w, 1);
    norm_a = largest_of(n, w);
    memcpy(am[0], a, (size_t)nn * sizeof *a);
    mat_mul(n, am[0], am[0], NULL, am[1]);
    mat_mul(n, am[1], am[1], NULL, am[2]);
    mat_mul(n, am[1], am[2], NULL, am[3]);
    d4 = pow(norm1(n, am[2]), 0.25);
    d6 = pow(norm1(n, am[3]), 1.0 / 6.0);
    eta0 = fmax(d4, d6);
    spin(n, abs_a, w, 6);
    m = 3;
    if (!(eta0 < THETA[0] && error_scaling(n, w, norm_a, ERROR_COEFF[0], 6) == 0)) {
        spin(n, abs_a, w, 4);
        m = 5;
    }
    if (m == 5 && !(eta0 < THETA[1] && error_scaling(n, w, norm_a, ERROR_COEFF[1], 10) == 0)) {
        mat_mul(n, am[2], am[2], NULL, am[4]);
        d8 = pow(norm1(n, am[4]), 0.125);
        eta2 = fmax(d6, d8);
        spin(n, abs_a, w, 4);
        m = 7;
    }
    if (m == 7 && !(eta2 < THETA[2] && error_scaling(n, w, norm_a, ERROR_COEFF[2], 14) == 0)) {
        spin(n, abs_a, w, 4);
        m = 9;
    }
    if (m == 9 && !(eta2 < THETA[3] && error_scaling(n, w, norm_a, ERROR_COEFF[3], 18) == 0)) {
        mat_mul(n, am[2], am[3], NULL, am[4]);
        d10 = pow(norm1(n, am[4]), 0.1);
        s = positive_ceil(log2(fmin(eta2, fmax(d8, d10)) / THETA[4]));
        if (s > MAX_SCALING)
            return 1;
        if (s != 0) {
            const double scale = pow(2.0, -s);
            const double spun = pow(2.0, -19.0 * s);  /* w has spun 19 times */
            for (k = 0; k < nn; k++)
                abs_a[k] *= scale;
            for (i = 0; i < n; i++)
                w[i] *= spun;
            norm_a *= scale;
        }
        spin(n, abs_a, w, 8);
        s += error_scaling(n, w, norm_a, ERROR_COEFF[4], 26.0);
        if (s > MAX_SCALING)
            return 1;
        m = 13;
        if (s != 0) {
            const double s0 = pow(2.0, -s), s1 = pow(4.0, -s), s2 = pow(16.0, -s),
                         s3 = pow(64.0, -s);
            for (k = 0; k < nn; k++) {
                am[0][k] *= s0;
                am[1][k] *= s1;
                am[2][k] *= s2;
                am[3][k] *= s3;
            }
        }
    }

    *degree = m;
    *scaling = s;
    return 0;
}

static int finite_and_not_diagonal(int n, const double *a, int *diagonal)
{
    int i, j;
    *diagonal = 1;
    for (i = 0; i < n * n; i++)
        if (!isfinite(a[i]))
            return 0;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            if (i != j && a[i * n + j] != 0.0)
                *diagonal = 0;
    return 1;
}

int expm_pade_structure(int n, const double *a, int *degree, int *scaling)
{
    double am[5][NN];
    int diagonal;
    if (n < 1 || n > EXPM_MAX_N || !finite_and_not_diagonal(n, a, &diagonal))
        return 1;
    if (diagonal) {
        *degree = *scaling = 0;
        return 0;
    }
    return pade_structure(n, a, am, degree, scaling);
}

/* Squaring a triangular input (s > 0 times, into e; t is scratch) as scipy does
 * (Higham's Code Fragment 2.1): after each squaring the diagonal is exp of A's, scaled,
 * and the first off-diagonal its exact divided difference, so they carry no squaring
 * error. */
static void square_triangular(int n, const double *a, int s, int upper_triangle, double *e,
                              double *t)
{
    const int nn = n * n;
    int i, j;
    for (j = 0; j < n; j++)
        e[j * n + j] = exp(a[j * n + j] * pow(2.0, -s));
    for (i = s - 1; i >= 0; i--) {
        const double scale = pow(2.0, -i);
        mat_mul(n, e, e, NULL, t);
        memcpy(e, t, (size_t)nn * sizeof *e);
        for (j = 0; j < n; j++)
            e[j * n + j] = exp(a[j * n + j] * scale);
        for (j = 0; j + 1 < n; j++) {
            /* scipy's _exp_sinch of the scaled diagonal, times the scaled off-diagonal */
            const double x0 = a[j * n + j] * scale, x1 = a[(j + 1) * n + j + 1] * scale;
            const double off = upper_triangle ? a[j * n + j + 1] : a[(j + 1) * n + j];
            const double sinch = x1 - x0 != 0.0 ? (exp(x1) - exp(x0)) / (x1 - x0) : exp(x0);
            e[upper_triangle ? j * n + j + 1 : (j + 1) * n + j] = sinch * (off * scale);
        }
    }
}

int expm_dense(int n, const double *a, double *e)
{
    double am[5][NN], u[NN], v[NN], t[NN];
    const int nn = n * n;
    int i, j, k, m, s, diagonal, lower = 0, upper = 0;

    if (n < 1 || n > EXPM_MAX_N || !finite_and_not_diagonal(n, a, &diagonal))
        return 1;
    if (diagonal) {
        for (k = 0; k < nn; k++)
            e[k] = 0.0;
        for (i = 0; i < n; i++)
            e[i * n + i] = exp(a[i * n + i]);
        return 0;
    }
    if (pade_structure(n, a, am, &m, &s))
        return 1;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) {
            if (a[i * n + j] != 0.0) {
                if (i - j > lower)
                    lower = i - j;
                if (j - i > upper)
                    upper = j - i;
            }
        }
    }

    /* U (odd part) and V (even part) of the Pade approximant (scipy's pade_UV_calc). */
    switch (m) {
    case 3:
        for (k = 0; k < nn; k++)
            u[k] = B3[1] * am[0][k];
        mat_mul(n, am[0], am[1], u, u);
        for (k = 0; k < nn; k++)
            v[k] = B3[2] * am[1][k];
        add_diagonal(n, v, B3[0]);
        break;
    case 5:
        for (k = 0; k < nn; k++) {
            t[k] = am[2][k] + B5[3] * am[1][k];
            v[k] = B5[4] * am[2][k] + B5[2] * am[1][k];
        }
        add_diagonal(n, t, B5[1]);
        add_diagonal(n, v, B5[0]);
        mat_mul(n, am[0], t, NULL, u);
        break;
    case 7:
        for (k = 0; k < nn; k++) {
            t[k] = am[3][k] + B7[5] * am[2][k] + B7[3] * am[1][k];
            v[k] = B7[6] * am[3][k] + B7[4] * am[2][k] + B7[2] * am[1][k];
        }
        add_diagonal(n, t, B7[1]);
        add_diagonal(n, v, B7[0]);
        mat_mul(n, am[0], t, NULL, u);
        break;
    case 9:
        for (k = 0; k < nn; k++) {
            t[k] = am[4][k] + B9[7] * am[3][k] + B9[5] * am[2][k] + B9[3] * am[1][k];
            v[k] = B9[8] * am[4][k] + B9[6] * am[3][k] + B9[4] * am[2][k]
                   + B9[2] * am[1][k];
        }
        add_diagonal(n, t, B9[1]);
        add_diagonal(n, v, B9[0]);
        mat_mul(n, am[0], t, NULL, u);
        break;
    default: {
        /* U = A (A6 M + N), V = A6 Q + R with M, N, Q, R sums of A2, A4, A6. */
        double *a6 = am[3], *q = am[4], *mm = t;
        for (k = 0; k < nn; k++) {
            const double a2 = am[1][k], a4 = am[2][k], a6k = a6[k];
            u[k] = B13[7] * a6k + B13[5] * a4 + B13[3] * a2;   /* N */
            q[k] = B13[12] * a6k + B13[10] * a4 + B13[8] * a2;
            v[k] = B13[6] * a6k + B13[4] * a4 + B13[2] * a2;   /* R */
            mm[k] = a6k + B13[11] * a4 + B13[9] * a2;
        }
        add_diagonal(n, u, B13[1]);
        add_diagonal(n, v, B13[0]);
        mat_mul(n, a6, q, v, v);
        mat_mul(n, a6, mm, u, u);
        /* scipy accumulates A (A6 M + N) onto the buffer that still holds A6 (its gemm's
         * beta is 1), so its U, hence exp(A), carries an extra A6 (in exact arithmetic
         * ~1e-15 relative at the actuators' matrices, 3e-14 seen on a generic 4 x 4).
         * Kept: the Python twins compute with scipy's numbers. */
        memcpy(t, u, (size_t)nn * sizeof *u);
        mat_mul(n, am[0], t, a6, u);
        break;
    }
    }

    /* (V - U)^-1 (V + U) = I + 2 (V - U)^-1 U */
    for (k = 0; k < nn; k++)
        v[k] = v[k] - u[k];
    if (solve(n, v, u, e))
        return 1;
    for (k = 0; k < nn; k++)
        e[k] *= 2.0;
    add_diagonal(n, e, 1.0);
    if (s != 0 && (lower == 0 || upper == 0)) {
        square_triangular(n, a, s, lower == 0, e, t);
    } else {
        for (i = 0; i < s; i++) {
            mat_mul(n, e, e, NULL, t);
            memcpy(e, t, (size_t)nn * sizeof *e);
        }
    }
    /* scipy returns a triangular input's exponential with the other triangle zeroed */
    if (lower == 0 || upper == 0)
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++)
                if (lower == 0 ? j < i : j > i)
                    e[i * n + j] = 0.0;
    for (k = 0; k < nn; k++)
        if (!isfinite(e[k]))
            return 1;
    return 0;
}
