/*
 * The Euclidean fine step of the high-speed adjuster [0057] (see euclidean.h), for
 * EuclideanAdjuster.project.
 */
#include "euclidean.h"

#include <math.h>
#include <string.h>

#include "linalg.h"
#include "ray.h"

#define ROW(R, i) ((R)->A + (i) * (R)->n)

SA_INLINE double worst_row(const double *A, const double *b, ptrdiff_t m, int n,
                           const double *x, ptrdiff_t *arg)
{
    double best = -INFINITY;
    ptrdiff_t at = 0; /* a local: a store through arg could alias m and force a reload a row */
    for (ptrdiff_t i = 0; i < m; i++) {
        const double *a = A + i * n;
        double v = -b[i];
        for (int j = 0; j < n; j++) {
            v += a[j] * x[j];
        }
        if (v > best) {
            best = v;
            at = i;
        }
    }
    *arg = at;
    return best;
}

double sa_worst_row(const sa_rows *R, const double *x, ptrdiff_t *arg)
{
    /* the hot loop of the adjuster: its n = 6 copy is unrolled (SA_INLINE) */
    return R->n == 6 ? worst_row(R->A, R->b, R->m, 6, x, arg)
                     : worst_row(R->A, R->b, R->m, R->n, x, arg);
}

/* The Gram matrix G = A_S A_S^T of the face's k rows and rhs = A_S r - b_S. */
static void face_system(const sa_rows *R, const double *r, const ptrdiff_t *S, int k, double *G,
                        double *rhs)
{
    for (int p = 0; p < k; p++) {
        const double *ap = ROW(R, S[p]);
        double y = -R->b[S[p]];
        for (int j = 0; j < R->n; j++) {
            y += ap[j] * r[j];
        }
        rhs[p] = y;
        for (int q = p; q < k; q++) {
            const double *aq = ROW(R, S[q]);
            double gpq = 0.0;
            for (int j = 0; j < R->n; j++) {
                gpq += ap[j] * aq[j];
            }
            G[p * k + q] = gpq;
            G[q * k + p] = gpq;
        }
    }
}

/* Projection of r onto {x : A_S x = b_S}: x = r - A_S^T lam, (A_S A_S^T) lam = A_S r - b_S.
 * Returns 0, or -1 when the Gram matrix is (nearly) singular: the NumPy code takes over. */
static int face_projection(const sa_rows *R, const double *r, const ptrdiff_t *S, int k,
                           double *x, double *lam)
{
    double G[SA_MAXN * SA_MAXN], Ginv[SA_MAXN * SA_MAXN], rhs[SA_MAXN];
    face_system(R, r, S, k, G, rhs);
    if (k == 1) { /* unit rows: the hyperplane projection in closed form */
        lam[0] = rhs[0];
    } else {
        if (sa_invert(G, k, Ginv) < 0) {
            return -1;
        }
        /* unit rows: a pivot this small means nearly dependent rows, where the face's point
         * depends on rounding; the NumPy code is the reference there */
        for (int p = 0; p < k; p++) {
            if (!(fabs(G[p * k + p]) > 1e-12)) {
                return -1;
            }
        }
        for (int p = 0; p < k; p++) {
            double l = 0.0;
            for (int q = 0; q < k; q++) {
                l += Ginv[p * k + q] * rhs[q];
            }
            lam[p] = l;
        }
    }
    for (int j = 0; j < R->n; j++) {
        double v = r[j];
        for (int p = 0; p < k; p++) {
            v -= ROW(R, S[p])[j] * lam[p];
        }
        x[j] = v;
    }
    return 0;
}

/* Drops face row p; an emptied face restarts from the worst row. Returns the new size. */
static int drop_row(ptrdiff_t *S, int k, int p, ptrdiff_t worst)
{
    for (; p + 1 < k; p++) {
        S[p] = S[p + 1];
    }
    k--;
    if (k == 0) {
        S[k++] = worst;
    }
    return k;
}

static int in_face(const ptrdiff_t *S, int k, ptrdiff_t j)
{
    int found = 0;
    for (int p = 0; p < k; p++) {
        found |= S[p] == j;
    }
    return found;
}

/* The active-set iterations from the face S whose projection is x, multipliers lam. Returns 1
 * on the KKT conditions (*margin, *iterations set), 0 when it stops short (iteration cap, a full
 * face, or the worst row already in the face), -1 on dependent rows. */
static int active_set(const sa_rows *R, const double *r, ptrdiff_t *S, int k, ptrdiff_t worst,
                      ptrdiff_t max_it, double *x, double *lam, double *margin,
                      ptrdiff_t *iterations)
{
    *iterations = max_it;
    for (ptrdiff_t it = 1; it <= max_it; it++) {
        int low = 0;
        for (int p = 1; p < k; p++) {
            if (lam[p] < lam[low]) {
                low = p;
            }
        }
        if (lam[low] < -SA_ADJ_TOL) { /* drop the row with the most negative multiplier */
            k = drop_row(S, k, low, worst);
        } else {
            ptrdiff_t j;
            *margin = sa_worst_row(R, x, &j);
            if (*margin <= SA_ADJ_TOL) { /* feasible, multipliers >= 0: the exact projection */
                *iterations = it - 1;
                return 1;
            }
            if (k >= R->n || in_face(S, k, j)) {
                return 0;
            }
            S[k++] = j;
        }
        if (face_projection(R, r, S, k, x, lam) < 0) {
            return -1;
        }
    }
    return 0;
}

/* x = g + s (x - g), the ray test's s: back into the model along the ray from g (inside). Returns
 * the margin there. */
static double pull_in(const sa_rows *R, const double *g, double *x)
{
    double d[SA_MAXN];
    for (int q = 0; q < R->n; q++) {
        d[q] = x[q] - g[q];
    }
    const double s = sa_ray_scale(R->A, R->b, R->m, R->n, g, d, 1.0);
    for (int q = 0; q < R->n; q++) {
        x[q] = g[q] + s * d[q];
    }
    ptrdiff_t j;
    return sa_worst_row(R, x, &j);
}

int sa_euclidean_adjust(const sa_rows *R, const double *g, const double *r, ptrdiff_t *S, int k,
                        ptrdiff_t worst, ptrdiff_t max_iterations, double *x, double *coarse,
                        sa_euclidean_result *res)
{
    double lam[SA_MAXN], margin = 0.0;
    ptrdiff_t j;
    if (k == 0) {
        S[k++] = worst;
    }
    if (face_projection(R, r, S, k, x, lam) < 0) {
        return -1;
    }
    memcpy(coarse, x, sizeof(double) * R->n);
    /* the common case: one row's hyperplane, already the projection */
    if (k == 1 && lam[0] >= -SA_ADJ_TOL && (margin = sa_worst_row(R, x, &j)) <= SA_ADJ_TOL) {
        *res = (sa_euclidean_result){1, 0, margin};
        return 0;
    }
    const int converged =
        active_set(R, r, S, k, worst, max_iterations, x, lam, &margin, &res->iterations);
    if (converged < 0) {
        return -1;
    }
    res->exact = converged;
    if (!converged) { /* the last iterate, pulled into the model */
        margin = pull_in(R, g, x);
    }
    if (margin > SA_ADJ_TOL) { /* certify: back off along the ray from g, then g itself */
        margin = pull_in(R, g, x);
        res->exact = 0;
        if (margin > SA_ADJ_TOL) {
            memcpy(x, g, sizeof(double) * R->n);
            margin = sa_worst_row(R, x, &j);
        }
    }
    res->margin = margin;
    return 0;
}
