/*
 * The Euclidean fine step of the high-speed adjuster [0057] on unit rows A tau <= b, g inside: a
 * primal active-set method started from the stored optimum's active rows (the coarse step,
 * [0056]), exact when it stops on the KKT conditions; otherwise its last iterate is pulled into
 * the model along the ray from g and certified. Serves EuclideanAdjuster.project (its NumPy
 * fine step takes over where this returns -1).
 */
#ifndef STEADYARM_EUCLIDEAN_H
#define STEADYARM_EUCLIDEAN_H

#include "view.h"

#define SA_ADJ_TOL 1e-9 /* the adjuster's feasibility and multiplier tolerance */

typedef struct {
    const double *A, *b; /* (m, n) rows and (m,) offsets, C-contiguous */
    ptrdiff_t m;
    int n; /* <= SA_MAXN */
} sa_rows;

/* max_i (A x - b)_i, and its row in *arg (0 when m = 0). */
double sa_worst_row(const sa_rows *R, const double *x, ptrdiff_t *arg);

typedef struct {
    int exact;            /* stopped on the KKT conditions: x is the exact projection */
    ptrdiff_t iterations; /* active-set iterations; max_iterations when not converged */
    double margin;        /* max(A x - b) at the answer */
} sa_euclidean_result;

/* The step for the request r, outside (sa_worst_row(r) > 0, its row `worst`), from the face S
 * (k <= n row indices, in range; k = 0: start from `worst`); S is the working set, changed. x
 * gets the answer, coarse the first face's projection. Returns 0, or -1 when a face's rows are
 * (nearly) linearly dependent: the NumPy code's least squares takes over. */
int sa_euclidean_adjust(const sa_rows *R, const double *g, const double *r, ptrdiff_t *S, int k,
                        ptrdiff_t worst, ptrdiff_t max_iterations, double *x, double *coarse,
                        sa_euclidean_result *res);

#endif
