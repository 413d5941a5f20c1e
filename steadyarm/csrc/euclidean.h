/*
 * The Euclidean fine step of the high-speed adjuster [0057] on unit rows A tau <= b, g inside:
 * the nearest point of the model to the request r, by the dual active-set method of Goldfarb
 * and Idnani (H = I) started from the stored optimum's active rows (the coarse step, [0056]).
 * Every iterate keeps its multipliers >= 0, each step adds the most violated row or drops the
 * row whose multiplier reaches zero first (so a full face, a vertex or a row dependent on the
 * face are ordinary steps), and it is exact when no row is violated. If it has not converged
 * within max_iterations (rows added, each one pass over the rows), the nearer to r of two points
 * pulled into the model along the ray from g (the last iterate and the coarse point) is
 * returned, certified, flagged not exact. Serves EuclideanAdjuster.project, and with the rows
 * formed in the same call (sa_euclidean_limit) EuclideanAdjuster.adjust.
 */
#ifndef STEADYARM_EUCLIDEAN_H
#define STEADYARM_EUCLIDEAN_H

#include "torque_rows.h"
#include "view.h"

#define SA_ADJ_TOL 1e-9 /* the adjuster's feasibility and multiplier tolerance */

/* Most stored rows read for the warm start: a vertex of the model can have more active rows
 * than joints; the start keeps at most n independent ones. */
#define SA_ADJ_MAX_START (4 * SA_MAXN)

typedef struct {
    const double *A, *b; /* (m, n) rows and (m,) offsets, C-contiguous */
    ptrdiff_t m;
    int n; /* <= SA_MAXN */
    /* Optional (NULL: unused), n = 6 only: the first mc rows of A once more, column by column
     * (cols[j mc + i] = A[i][j]), and mc doubles of scratch; the pass over the rows then
     * vectorises (same sums in the same order: the same values). */
    const double *cols;
    double *work;
    ptrdiff_t mc;
} sa_rows;

/* max_i (A x - b)_i, and its row in *arg (0 when m = 0). */
double sa_worst_row(const sa_rows *R, const double *x, ptrdiff_t *arg);

typedef struct {
    int exact;            /* stopped on the KKT conditions: x is the exact projection */
    ptrdiff_t iterations; /* rows added (the method's major iterations), <= max_iterations */
    double margin;        /* max(A x - b) at the answer */
} sa_euclidean_result;

/* The step for the request r, outside (sa_worst_row(r) > 0 at row `worst`), from the stored
 * rows start[0..k) (k <= SA_ADJ_MAX_START in-range indices, any order, duplicates and dependent
 * rows allowed; k = 0: start from `worst`). x gets the answer, coarse the projection of r onto
 * the first face (the start's independent rows). */
void sa_euclidean_adjust(const sa_rows *R, const double *g, const double *r,
                         const ptrdiff_t *start, int k, ptrdiff_t worst,
                         ptrdiff_t max_iterations, double *x, double *coarse,
                         sa_euclidean_result *res);

/* The Euclidean tick's rows on six joints, for EuclideanAdjuster.adjust: the model's rows at
 * this pose as sa_torque_rows forms them, from H^T in one vectorised pass that also gives each
 * row's value at g and at the request r (then sa_euclidean_adjust runs on them when g is inside
 * and r is not). */
typedef struct {
    double g_margin; /* max(A g - b): > 0, g outside the model */
    double r_margin; /* max(A r - b), at row `worst`: > 0, r outside */
    ptrdiff_t worst;
} sa_euclidean_rows_result;

/* The share of the interaction torque tau - g kept along the request's r - g:
 * (tau - g).(r - g) / |r - g|^2 clipped to [0, 1]; 0 when r = g. Reference: the scale of
 * ArmLimiter._contact_command. */
double sa_interaction_scale(const double *g, const double *r, const double *tau, ptrdiff_t n);

/* rows->H is H^T, C-contiguous (6, m), h and sign contiguous (as sa_task_limit reads them).
 * A (mt, 6) and b (mt,) are C-contiguous, mt >= m: the base rows go to the first m, the rows
 * past m are the actuator rows, as given; N gets the wrench map. scratch: 9 m doubles. Returns
 * 0 (nothing written) when sa_pose_map_at does. */
int sa_euclidean_rows(const sa_pose *pose, const sa_base_rows *rows, const double *r,
                      ptrdiff_t mt, double *A, double *b, sa_mat N, double *scratch,
                      sa_euclidean_rows_result *out);

#endif
