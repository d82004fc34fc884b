/* C twin of controller/fuzzy.py. The sums run left to right from 0.0 as Python 3.11's
 * sum() of floats does (no compensation), so the regressor is bit-identical. */
#include "fuzzy.h"

#include <math.h>

/* Below this sum of memberships the ratios lose precision (subnormal floats). */
#define FUZZY_TINY 1e-200

int fuzzy_init(FuzzySystem *f, const double centers[FUZZY_SETS],
               const double widths[FUZZY_SETS])
{
    int i;
    for (i = 0; i < FUZZY_SETS; ++i) {
        f->centers[i] = centers[i];
        f->widths[i] = widths[i];
        f->scales[i] = 1.0 / widths[i];
    }
    for (i = 1; i < FUZZY_SETS; ++i)
        if (!(centers[i] > centers[i - 1]))
            return i;
    return 0;
}

void fuzzy_regressor(const FuzzySystem *f, double s, double phi[FUZZY_SETS])
{
    double strengths[FUZZY_SETS];
    double total = 0.0;
    int i;
    for (i = 0; i < FUZZY_SETS; ++i) {
        const double u = (s - f->centers[i]) * f->scales[i];
        strengths[i] = exp(-0.5 * u * u);
        total += strengths[i];
    }
    if (total < FUZZY_TINY) {
        /* Relative to the strongest set, so far outside every set it stays a regressor
         * instead of 0/0; ** 2 in the Python is pow(). */
        double exponents[FUZZY_SETS];
        double smallest;
        for (i = 0; i < FUZZY_SETS; ++i)
            exponents[i] = 0.5 * pow((s - f->centers[i]) * f->scales[i], 2.0);
        smallest = exponents[0];
        for (i = 1; i < FUZZY_SETS; ++i)
            if (exponents[i] < smallest)
                smallest = exponents[i];
        total = 0.0;
        for (i = 0; i < FUZZY_SETS; ++i) {
            strengths[i] = exp(smallest - exponents[i]);
            total += strengths[i];
        }
    }
    for (i = 0; i < FUZZY_SETS; ++i)
        phi[i] = strengths[i] / total;
}

double fuzzy_output(const FuzzySystem *f, const double theta[FUZZY_SETS], double s)
{
    double phi[FUZZY_SETS];
    double y = 0.0;
    int i;
    fuzzy_regressor(f, s, phi);
    for (i = 0; i < FUZZY_SETS; ++i)
        y += theta[i] * phi[i];
    return y;
}
