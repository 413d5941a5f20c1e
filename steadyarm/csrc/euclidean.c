/*
 * The Euclidean fine step of the high-speed adjuster [0057] (see euclidean.h), for
 * EuclideanAdjuster.project: min |x - r|^2 / 2 subject to A x <= b, by Goldfarb and Idnani's
 * dual active-set method (Math. Programming 27, 1983) with the identity as Hessian.
 *
 * The face W (the working set) is kept as an orthonormal basis Q of its rows' span and the
 * upper-triangular R with A_W^T = Q R, refactored from scratch when a row is dropped (k, n <= 6:
 * a few hundred flops). A row is added only when it is independent of the face, so R stays
 * well conditioned; a row dependent on the face (or a full face, a vertex) is met by partial
 * steps that drop the face row whose multiplier reaches zero first, which is how the method
 * keeps every multiplier >= 0 and cannot stop on a face that is not the answer.
 */
#include "euclidean.h"

#include <math.h>
#include <string.h>

#include "ray.h"

#define ROW(R, i) ((R)->A + (i) * (R)->n)

/* Squared length of a row's part off the face below which the row counts as dependent on it
 * (unit rows: |z| < 1e-6, an angle of 1e-6 rad to the face's span). */
#define DEPENDENT_SQ 1e-12

/* Smallest rate at which a face multiplier must fall to bound the partial step. */
#define RATE_TOL 1e-12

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

/* v_i = (A x - b)_i over the rows' columns C (6 of length mc), summed as worst_row sums a row:
 * independent iterations, built for AVX2 and for any x86-64 like the other passes over the
 * rows. */
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("arch=haswell", "default")))
#endif
static void column_values(const double *C, const double *b, ptrdiff_t mc, const double *x,
                          double *restrict v)
{
    const double *restrict C0 = C, *restrict C1 = C + mc, *restrict C2 = C + 2 * mc,
                           *restrict C3 = C + 3 * mc, *restrict C4 = C + 4 * mc,
                           *restrict C5 = C + 5 * mc, *restrict B = b;
    const double x0 = x[0], x1 = x[1], x2 = x[2], x3 = x[3], x4 = x[4], x5 = x[5];
    for (ptrdiff_t i = 0; i < mc; i++) {
        v[i] = -B[i] + C0[i] * x0 + C1[i] * x1 + C2[i] * x2 + C3[i] * x3 + C4[i] * x4 +
               C5[i] * x5;
    }
}

double sa_worst_row(const sa_rows *R, const double *x, ptrdiff_t *arg)
{
    /* the hot loop of the adjuster: its n = 6 copy is unrolled (SA_INLINE) */
    if (R->cols == NULL || R->n != 6) {
        return R->n == 6 ? worst_row(R->A, R->b, R->m, 6, x, arg)
                         : worst_row(R->A, R->b, R->m, R->n, x, arg);
    }
    const ptrdiff_t mc = R->mc;
    column_values(R->cols, R->b, mc, x, R->work);
    double best = -INFINITY;
    ptrdiff_t at = 0;
    for (ptrdiff_t i = 0; i < mc; i++) { /* the first largest, as worst_row finds it */
        if (R->work[i] > best) {
            best = R->work[i];
            at = i;
        }
    }
    ptrdiff_t rest;
    const double v = worst_row(R->A + mc * 6, R->b + mc, R->m - mc, 6, x, &rest);
    if (v > best) {
        best = v;
        at = mc + rest;
    }
    *arg = at;
    return best;
}

/* The working set: rows[0..k) with multipliers lam, A_W^T = Q R (q_p = Q[p], R[i][p], i <= p). */
typedef struct {
    ptrdiff_t rows[SA_MAXN];
    double lam[SA_MAXN];
    double Q[SA_MAXN][SA_MAXN];
    double R[SA_MAXN][SA_MAXN];
    int k, n;
} face;

/* c = Q^T a and z = a - Q c, the part of a off the face (two Gram-Schmidt passes: "twice is
 * enough" for orthogonality to rounding). Returns |z|^2. */
static double off_face(const face *F, const double *a, double *c, double *z)
{
    memcpy(z, a, sizeof(double) * F->n);
    for (int p = 0; p < F->k; p++) {
        c[p] = 0.0;
    }
    for (int pass = 0; pass < 2; pass++) {
        for (int p = 0; p < F->k; p++) {
            double d = 0.0;
            for (int j = 0; j < F->n; j++) {
                d += F->Q[p][j] * z[j];
            }
            for (int j = 0; j < F->n; j++) {
                z[j] -= d * F->Q[p][j];
            }
            c[p] += d;
        }
    }
    double zz = 0.0;
    for (int j = 0; j < F->n; j++) {
        zz += z[j] * z[j];
    }
    return zz;
}

/* Appends row i with multiplier l, from its off_face parts c, z and |z|^2 = zz (> 0). */
static void push_row(face *F, ptrdiff_t i, double l, const double *c, const double *z,
                     double zz)
{
    const int k = F->k;
    const double nz = sqrt(zz);
    for (int j = 0; j < F->n; j++) {
        F->Q[k][j] = z[j] / nz;
    }
    for (int p = 0; p < k; p++) {
        F->R[p][k] = c[p];
    }
    F->R[k][k] = nz;
    F->rows[k] = i;
    F->lam[k] = l;
    F->k = k + 1;
}

/* Removes face row p (its multiplier goes with it) and refactors the rest, still independent. */
static void drop_row(face *F, const sa_rows *R, int p)
{
    double c[SA_MAXN], z[SA_MAXN];
    ptrdiff_t rows[SA_MAXN];
    double lam[SA_MAXN];
    int k = 0;
    for (int q = 0; q < F->k; q++) {
        if (q != p) {
            rows[k] = F->rows[q];
            lam[k++] = F->lam[q];
        }
    }
    F->k = 0;
    for (int q = 0; q < k; q++) {
        const double zz = off_face(F, ROW(R, rows[q]), c, z);
        push_row(F, rows[q], lam[q], c, z, zz);
    }
}

/* y = R^-1 c (back substitution on the face's k x k triangle). */
static void solve_upper(const face *F, const double *c, double *y)
{
    for (int p = F->k - 1; p >= 0; p--) {
        double v = c[p];
        for (int q = p + 1; q < F->k; q++) {
            v -= F->R[p][q] * y[q];
        }
        y[p] = v / F->R[p][p];
    }
}

/* x = the projection of r onto the face {A_W x = b_W}, lam its multipliers: x = r - A_W^T lam
 * with R^T R lam = A_W r - b_W, so x = r - Q y for R^T y = A_W r - b_W. */
static void face_projection(face *F, const sa_rows *R, const double *r, double *x)
{
    double y[SA_MAXN];
    for (int p = 0; p < F->k; p++) { /* forward substitution on R^T */
        const double *a = ROW(R, F->rows[p]);
        double v = -R->b[F->rows[p]];
        for (int j = 0; j < F->n; j++) {
            v += a[j] * r[j];
        }
        for (int q = 0; q < p; q++) {
            v -= F->R[q][p] * y[q];
        }
        y[p] = v / F->R[p][p];
    }
    solve_upper(F, y, F->lam);
    memcpy(x, r, sizeof(double) * F->n);
    for (int p = 0; p < F->k; p++) {
        for (int j = 0; j < F->n; j++) {
            x[j] -= y[p] * F->Q[p][j];
        }
    }
}

static int in_face(const face *F, ptrdiff_t i)
{
    for (int p = 0; p < F->k; p++) {
        if (F->rows[p] == i) {
            return 1;
        }
    }
    return 0;
}

/* The start: the stored rows' independent ones (in order), projected onto; then the most
 * negative multiplier dropped until none is (at most n drops), so the method starts dual
 * feasible. */
static void warm_start(face *F, const sa_rows *R, const double *r, const ptrdiff_t *start,
                       int k, ptrdiff_t worst, double *x, double *coarse)
{
    double c[SA_MAXN], z[SA_MAXN];
    F->k = 0;
    F->n = R->n;
    for (int p = 0; p < k && F->k < R->n; p++) {
        if (in_face(F, start[p])) {
            continue;
        }
        const double zz = off_face(F, ROW(R, start[p]), c, z);
        if (zz > DEPENDENT_SQ) {
            push_row(F, start[p], 0.0, c, z, zz);
        }
    }
    if (F->k == 0) {
        const double zz = off_face(F, ROW(R, worst), c, z);
        push_row(F, worst, 0.0, c, z, zz);
    }
    face_projection(F, R, r, x);
    memcpy(coarse, x, sizeof(double) * R->n);
    while (F->k > 0) {
        int low = 0;
        for (int p = 1; p < F->k; p++) {
            low = F->lam[p] < F->lam[low] ? p : low;
        }
        if (F->lam[low] >= -SA_ADJ_TOL) {
            break;
        }
        drop_row(F, R, low);
        face_projection(F, R, r, x); /* k = 0: x = r, the unconstrained optimum */
    }
}

/* Goldfarb-Idnani from a dual-feasible face. An iteration (the method's major one) adds the
 * most violated row p: it steps against p's part off the face (z) while the face multipliers
 * fall at the rates R^-1 Q^T a_p; a multiplier that reaches zero first drops its row (a partial
 * step, then the same p again, with no new pass over the rows). Each iteration costs one pass
 * over the m rows, the partial steps O(n^3) each; every drop removes a row the start or an
 * iteration brought in, so there are at most n + max_it of them (bounded again against
 * rounding). Returns 1 on the KKT conditions (*margin set), 0 after max_it iterations or on a
 * row no step can meet (only rounding: the model contains g). */
static int dual_active_set(face *F, const sa_rows *R, ptrdiff_t max_it, ptrdiff_t *iterations,
                           double *x, double *margin)
{
    double c[SA_MAXN], z[SA_MAXN], rate[SA_MAXN];
    ptrdiff_t p = 0;
    double u = 0.0; /* the multiplier row p has gathered */
    int adding = 0;
    ptrdiff_t drops = 0;
    for (;;) {
        if (!adding) {
            *margin = sa_worst_row(R, x, &p);
            if (*margin <= SA_ADJ_TOL) {
                return 1;
            }
            if (*iterations >= max_it) {
                return 0;
            }
            ++*iterations;
            u = 0.0;
            adding = 1;
        } else if (++drops > max_it + 2 * SA_MAXN) {
            return 0;
        }
        const double *ap = ROW(R, p);
        const double zz = off_face(F, ap, c, z);
        solve_upper(F, c, rate);
        double t_drop = INFINITY;
        int l = -1;
        for (int q = 0; q < F->k; q++) {
            if (rate[q] > RATE_TOL && F->lam[q] / rate[q] < t_drop) {
                t_drop = F->lam[q] / rate[q];
                l = q;
            }
        }
        double viol = -R->b[p];
        for (int j = 0; j < F->n; j++) {
            viol += ap[j] * x[j];
        }
        const double t_full = zz > DEPENDENT_SQ ? viol / zz : INFINITY;
        if (l < 0 && !(t_full < INFINITY)) {
            return 0;
        }
        const double t = t_full <= t_drop ? t_full : t_drop;
        for (int j = 0; j < F->n; j++) { /* u_p grows by t: x = r - A_W^T lam - u_p a_p */
            x[j] -= t * z[j];
        }
        for (int q = 0; q < F->k; q++) {
            F->lam[q] -= t * rate[q];
        }
        u += t;
        if (t_full <= t_drop) {
            push_row(F, p, u, c, z, zz);
            adding = 0;
        } else {
            drop_row(F, R, l);
        }
    }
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

static double distance_sq(const double *x, const double *r, int n)
{
    double s = 0.0;
    for (int j = 0; j < n; j++) {
        s += (x[j] - r[j]) * (x[j] - r[j]);
    }
    return s;
}

void sa_euclidean_adjust(const sa_rows *R, const double *g, const double *r,
                         const ptrdiff_t *start, int k, ptrdiff_t worst,
                         ptrdiff_t max_iterations, double *x, double *coarse,
                         sa_euclidean_result *res)
{
    face F;
    double margin = INFINITY;
    ptrdiff_t j;
    warm_start(&F, R, r, start, k, worst, x, coarse);
    res->iterations = 0;
    res->exact = dual_active_set(&F, R, max_iterations, &res->iterations, x, &margin);
    if (!res->exact) {
        /* Both candidates pulled in are inside; of points inside, the nearer to r is the nearer
         * bound on the distance to the answer p: |y - p|^2 <= |y - r|^2 - |p - r|^2. */
        double other[SA_MAXN];
        memcpy(other, coarse, sizeof(double) * R->n);
        margin = pull_in(R, g, x);
        const double m2 = pull_in(R, g, other);
        if (m2 <= SA_ADJ_TOL &&
            (margin > SA_ADJ_TOL || distance_sq(other, r, R->n) < distance_sq(x, r, R->n))) {
            memcpy(x, other, sizeof(double) * R->n);
            margin = m2;
        }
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
}

/* ---------------------------------------------------------------------------------------- */

/* Row i of H S N (H^T read column by column: H0..H5) and what the rows need of it: its squared
 * length, its values at g and along d = r - g, and its slack at g (the weight's share H_i w_g
 * taken in). The sums keep sa_torque_rows' order. */
#define SA_BASE_ROW(i)                                                                        \
    const double x0 = H0[i], x1 = H1[i], x2 = H2[i], x3 = H3[i], x4 = H4[i], x5 = H5[i];      \
    const double c0 = SA_COL(0), c1 = SA_COL(1), c2 = SA_COL(2), c3 = SA_COL(3),              \
                 c4 = SA_COL(4), c5 = SA_COL(5);                                              \
    const double nn = 0.0 + c0 * c0 + c1 * c1 + c2 * c2 + c3 * c3 + c4 * c4 + c5 * c5;       \
    const double ag = 0.0 + c0 * G[0] + c1 * G[1] + c2 * G[2] + c3 * G[3] + c4 * G[4] +      \
                      c5 * G[5];                                                              \
    const double ad = c0 * D[0] + c1 * D[1] + c2 * D[2] + c3 * D[3] + c4 * D[4] + c5 * D[5]; \
    const double pg = x0 * W[0] + x1 * W[1] + x2 * W[2] + x3 * W[3] + x4 * W[4] + x5 * W[5];  \
    const double slack = fraction * (hoff[i] + sign[i] * pg)
#define SA_COL(j)                                                                             \
    (x0 * S[j] + x1 * S[6 + j] + x2 * S[12 + j] + x3 * S[18 + j] + x4 * S[24 + j] +            \
     x5 * S[30 + j])

/* The base rows at this pose, one independent iteration per row (built for AVX2 and for any
 * x86-64, like the task limit's pass): row i of H S N divided by its length into the columns
 * C0..C5, its offset into b, (A g - b)_i and (A r - b)_i, and the length into len. A row
 * shorter than 1e-12 (divided by 1 instead: a zero row stays zero) is left to tiny_row: the
 * test would be a branch here, and the loop would not vectorise. */
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("arch=haswell", "default")))
#endif
static void unit_rows(const double *Ht, const double *hoff, const double *sign, ptrdiff_t m,
                      const double *SN, const double *wg, const double *g, const double *d,
                      double fraction, double *restrict C0, double *restrict C1,
                      double *restrict C2, double *restrict C3, double *restrict C4,
                      double *restrict C5, double *restrict b, double *restrict at_g,
                      double *restrict at_r, double *restrict len)
{
    const double *restrict H0 = Ht, *restrict H1 = Ht + m, *restrict H2 = Ht + 2 * m,
                           *restrict H3 = Ht + 3 * m, *restrict H4 = Ht + 4 * m,
                           *restrict H5 = Ht + 5 * m;
    double S[36], G[6], D[6], W[6]; /* locals: the loop keeps them in registers */
    memcpy(S, SN, sizeof S);
    memcpy(G, g, sizeof G);
    memcpy(D, d, sizeof D);
    memcpy(W, wg, sizeof W);
    for (ptrdiff_t i = 0; i < m; i++) {
        SA_BASE_ROW(i);
        const double norm = sqrt(nn);
        const double inv = 1.0 / norm;
        C0[i] = c0 * inv;
        C1[i] = c1 * inv;
        C2[i] = c2 * inv;
        C3[i] = c3 * inv;
        C4[i] = c4 * inv;
        C5[i] = c5 * inv;
        b[i] = (ag + slack) * inv; /* the slack is measured about g: b = A g + slack */
        at_g[i] = -slack * inv;
        at_r[i] = (ad - slack) * inv; /* A r - b = A (r - g) - slack */
        len[i] = norm;
    }
}

/* Row i as unit_rows forms it, for a row shorter than 1e-12: not divided (inv = 1). */
static void tiny_row(const double *Ht, const double *hoff, const double *sign, ptrdiff_t m,
                     const double *S, const double *W, const double *G, const double *D,
                     double fraction, ptrdiff_t i, double *cols, double *b, double *at_g,
                     double *at_r)
{
    const double *H0 = Ht, *H1 = Ht + m, *H2 = Ht + 2 * m, *H3 = Ht + 3 * m, *H4 = Ht + 4 * m,
                 *H5 = Ht + 5 * m;
    SA_BASE_ROW(i);
    (void)nn;
    const double c[6] = {c0, c1, c2, c3, c4, c5};
    for (int j = 0; j < 6; j++) {
        cols[j * m + i] = c[j];
    }
    b[i] = ag + slack;
    at_g[i] = -slack;
    at_r[i] = ad - slack;
}
#undef SA_COL
#undef SA_BASE_ROW

int sa_euclidean_rows(const sa_pose *pose, const sa_base_rows *rows, const double *r,
                      ptrdiff_t mt, double *A, double *b, sa_mat N, double *scratch,
                      sa_euclidean_rows_result *out)
{
    sa_pose_map map;
    if (!sa_pose_map_at(pose, &map)) {
        return 0;
    }
    const ptrdiff_t m = rows->H.n1;
    double g[6], d[6];
    for (int j = 0; j < 6; j++) {
        g[j] = SA_AT(pose->g, j);
        d[j] = r[j] - g[j];
    }
    double *cols = scratch, *at_g = scratch + 6 * m, *at_r = scratch + 7 * m,
           *len = scratch + 8 * m;
    const double *Ht = rows->H.p, *hoff = rows->h.p, *sign = rows->sign.p;
    /* the columns as six pointers: offsets of one pointer would defeat the alias analysis */
    unit_rows(Ht, hoff, sign, m, map.SN, map.wg, g, d, rows->fraction, cols, cols + m,
              cols + 2 * m, cols + 3 * m, cols + 4 * m, cols + 5 * m, b, at_g, at_r, len);
    double gm = -INFINITY, rm = -INFINITY;
    ptrdiff_t worst = 0;
    for (ptrdiff_t i = 0; i < m; i++) { /* into A's rows, and the largest values */
        if (len[i] < 1e-12) {
            tiny_row(Ht, hoff, sign, m, map.SN, map.wg, g, d, rows->fraction, i, cols, b, at_g,
                     at_r);
        }
        for (int j = 0; j < 6; j++) {
            A[i * 6 + j] = cols[j * m + i];
        }
        gm = at_g[i] > gm ? at_g[i] : gm;
        if (at_r[i] > rm) {
            rm = at_r[i];
            worst = i;
        }
    }
    for (ptrdiff_t i = m; i < mt; i++) { /* the actuator rows, as given */
        const double *a = A + i * 6;
        double vg = -b[i], vr = -b[i];
        for (int j = 0; j < 6; j++) {
            vg += a[j] * g[j];
            vr += a[j] * r[j];
        }
        gm = vg > gm ? vg : gm;
        if (vr > rm) {
            rm = vr;
            worst = i;
        }
    }
    sa_pose_map_N(pose, &map, N);
    *out = (sa_euclidean_rows_result){.g_margin = gm, .r_margin = rm, .worst = worst};
    return 1;
}

double sa_interaction_scale(const double *g, const double *r, const double *tau, ptrdiff_t n)
{
    double along = 0.0, dd = 0.0;
    for (ptrdiff_t i = 0; i < n; i++) {
        const double d = r[i] - g[i];
        along += (tau[i] - g[i]) * d;
        dd += d * d;
    }
    if (!(dd > 0.0)) {
        return 0.0;
    }
    const double x = along / dd;
    return x > 0.0 ? (x < 1.0 ? x : 1.0) : 0.0; /* NaN -> 0 */
}
