/* C twin of controller/fuzzy.py: five Gaussian input sets on S, singleton outputs,
 * centre-average defuzzifier (paper eq. 4.3). */
#ifndef PA_FUZZY_H
#define PA_FUZZY_H

#define FUZZY_SETS 5

typedef struct {
    double centers[FUZZY_SETS];
    double widths[FUZZY_SETS];
    double scales[FUZZY_SETS]; /* 1 / width, as FuzzySystem._center_scale */
} FuzzySystem;

/* Index i >= 1 of the first centre not above its predecessor (the Python's ValueError
 * "mf_center_{i+1} must be greater than mf_center_{i}"), or 0 when they ascend. */
int fuzzy_init(FuzzySystem *f, const double centers[FUZZY_SETS],
               const double widths[FUZZY_SETS]);
/* Normalised firing strengths phi(S), summing to 1 (FuzzySystem.regressor). */
void fuzzy_regressor(const FuzzySystem *f, double s, double phi[FUZZY_SETS]);
/* theta^T phi(S) (FuzzySystem.output). */
double fuzzy_output(const FuzzySystem *f, const double theta[FUZZY_SETS], double s);

#endif
