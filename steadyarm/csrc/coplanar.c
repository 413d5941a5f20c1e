/*
 * Direct facet enumeration of coplanar point contacts (see coplanar.h); the reference is
 * steadyarm/stabilizer/coplanar_points.py, whose names (xi, g, N, pos, L, U, phi) this follows.
 * Candidates go one at a time, in the reference's order, through consider(): world axes, unit
 * length, deduplication (hash of the rounded entries), polar cone, rank 5.
 */
#include "coplanar.h"
#include "spatial.h"
#include "symmetric6.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#define TOL 1e-9       /* the reference's _TOL: ties, determinants, cone, rank */
#define ROUND 1e8      /* deduplication on 8 decimals */
#define MINOR_TOL 1e-12 /* an arc's 4 x 5 system with no null vector */
#define PI 3.14159265358979323846
#define TWO_PI (2.0 * PI)

/* ---- scratch layout -------------------------------------------------------------------- */

typedef struct {
    ptrdiff_t planes, ties, arcs, rows, slots;
    size_t G, GT, N, pos, U, tie_xi, tie_S, arc, breaks, keys, vals, table, total; /* doubles */
} layout;

static ptrdiff_t choose(ptrdiff_t a, int b)
{
    ptrdiff_t r = 1;
    for (int i = 0; i < b; i++) {
        r = r * (a - i) / (i + 1);
    }
    return a < b ? 0 : r;
}

static layout plan(int n, int k)
{
    layout w;
    const ptrdiff_t P = (ptrdiff_t)n * k;
    w.planes = P;
    /* pairs of tie planes of different feet, both signs, and the two pivots of each foot */
    w.ties = 2 * (choose(P, 2) - n * choose(k, 2)) + 2 * n;
    /* an arc between consecutive breaks: at most one per tie plane and two per foot */
    w.arcs = n == 4 ? P * (P + 2 * n) : 0;
    w.rows = 2 * choose(n, 2) + choose(n, 3) * w.ties + 2 * w.arcs;
    w.slots = 16;
    while (w.slots < 2 * w.rows) {
        w.slots *= 2;
    }
    size_t at = 0;
    w.G = at, at += (size_t)P * 6;
    w.GT = at, at += (size_t)P * 6;
    w.N = at, at += (size_t)P * 3;
    w.pos = at, at += (size_t)P * 3;
    w.U = at, at += (size_t)P * 2;
    w.tie_xi = at, at += (size_t)w.ties * 3;
    w.tie_S = at, at += (size_t)w.ties * SA_COPLANAR_MAX_FEET;
    w.arc = at, at += (size_t)w.arcs * 9; /* plane, lo, hi, ang, z (5) */
    w.breaks = at, at += (size_t)(P + 2 * n);
    w.keys = at, at += (size_t)w.rows * 6;
    w.vals = at, at += (size_t)P;
    w.table = at, at += (size_t)(w.slots + 1) / 2; /* int32 slots */
    w.total = at;
    return w;
}

ptrdiff_t sa_coplanar_max_rows(int n, int sides)
{
    return plan(n, sides).rows;
}

size_t sa_coplanar_work(int n, int sides)
{
    return plan(n, sides).total;
}

/* ---- small dense algebra (cross and dot products: spatial.h) -------------------------- */

static double norm3(const double *a)
{
    return sqrt(sa_dot3(a, a));
}

/* NumPy's float mod: the result has the sign of b (in [0, b) for b > 0). */
static double np_mod(double a, double b)
{
    double m = fmod(a, b);
    if (m != 0.0) {
        if ((b < 0.0) != (m < 0.0)) {
            m += b;
        }
    } else {
        m = copysign(0.0, b);
    }
    return m;
}

/* LU with partial pivoting of the 3 x 3 a (in place, row order in perm); its determinant. */
static double lu3(double a[9], int perm[3])
{
    double det = 1.0;
    perm[0] = 0, perm[1] = 1, perm[2] = 2;
    for (int c = 0; c < 3; c++) {
        int p = c;
        for (int r = c + 1; r < 3; r++) {
            if (fabs(a[r * 3 + c]) > fabs(a[p * 3 + c])) {
                p = r;
            }
        }
        if (p != c) {
            for (int j = 0; j < 3; j++) {
                const double t = a[c * 3 + j];
                a[c * 3 + j] = a[p * 3 + j];
                a[p * 3 + j] = t;
            }
            const int t = perm[c];
            perm[c] = perm[p];
            perm[p] = t;
            det = -det;
        }
        const double piv = a[c * 3 + c];
        det *= piv;
        if (piv == 0.0) {
            continue;
        }
        for (int r = c + 1; r < 3; r++) {
            a[r * 3 + c] /= piv;
            for (int j = c + 1; j < 3; j++) {
                a[r * 3 + j] -= a[r * 3 + c] * a[c * 3 + j];
            }
        }
    }
    return det;
}

/* x = a^-1 b from lu3's factors. */
static void solve3(const double lu[9], const int perm[3], const double b[3], double x[3])
{
    double y[3];
    for (int r = 0; r < 3; r++) {
        double s = b[perm[r]];
        for (int j = 0; j < r; j++) {
            s -= lu[r * 3 + j] * y[j];
        }
        y[r] = s;
    }
    for (int r = 2; r >= 0; r--) {
        double s = y[r];
        for (int j = r + 1; j < 3; j++) {
            s -= lu[r * 3 + j] * x[j];
        }
        x[r] = s / lu[r * 3 + r];
    }
}

/* ---- the candidates' sink: dedup, polar cone, rank 5 ------------------------------------ */

typedef struct {
    int n, k;
    double R[3][3], z0, scale;
    const double *G;  /* (n k, 6), contiguous */
    const double *GT; /* (6, n k): G transposed, for the cone test's products */
    double *keys, *vals;
    int32_t *table;
    uint64_t mask;
    ptrdiff_t nkeys;
    double *out;
    ptrdiff_t m;
    int failed;
} sink;

static uint64_t hash_key(const double key[6])
{
    uint64_t h = 0xcbf29ce484222325ULL;
    for (int c = 0; c < 6; c++) {
        h = (h ^ (uint64_t)(int64_t)key[c]) * 0x100000001b3ULL;
        h ^= h >> 29;
    }
    return h ^ (h >> 32);
}

/* Whether key was met before; if not, it is remembered. */
static int seen(sink *s, const double key[6])
{
    uint64_t i = hash_key(key) & s->mask;
    for (;;) {
        const int32_t at = s->table[i];
        if (at < 0) {
            break;
        }
        const double *k = s->keys + 6 * (ptrdiff_t)at;
        if (k[0] == key[0] && k[1] == key[1] && k[2] == key[2] && k[3] == key[3] &&
            k[4] == key[4] && k[5] == key[5]) {
            return 1;
        }
        i = (i + 1) & s->mask;
    }
    s->table[i] = (int32_t)s->nkeys;
    memcpy(s->keys + 6 * s->nkeys, key, 6 * sizeof(double));
    s->nkeys++;
    return 0;
}

/* gram += r r^T, lower triangle. */
static void gram_add(double gram[6][6], const double r[6])
{
    for (int p = 0; p < 6; p++) {
        for (int q = 0; q <= p; q++) {
            gram[p][q] += r[p] * r[q];
        }
    }
}

/* Rank 5 of a's face: each foot's maximising generators' differences from their mean (which
 * no tie between them can move), and for a foot whose maximum is 0 those generators
 * themselves; vals = a.g for every g. */
static int face_rank5(sink *s, const double *vals)
{
    double gram[6][6] = {{0.0}};
    const double band = 1e-9 * s->scale;
    for (int i = 0; i < s->n; i++) {
        const double *v = vals + i * s->k, *Gi = s->G + 6 * i * s->k;
        double top = v[0];
        for (int j = 1; j < s->k; j++) {
            top = v[j] > top ? v[j] : top;
        }
        const int tight = top >= -band;
        double c[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        int cnt = 0;
        for (int j = 0; j < s->k; j++) {
            if (v[j] >= top - band) {
                for (int q = 0; q < 6; q++) {
                    c[q] += Gi[6 * j + q];
                }
                cnt++;
            }
        }
        for (int q = 0; q < 6; q++) {
            c[q] /= cnt;
        }
        for (int j = 0; j < s->k; j++) {
            if (!(v[j] >= top - band)) {
                continue;
            }
            const double *g = Gi + 6 * j;
            if (tight) {
                gram_add(gram, g);
            }
            if (cnt > 1) {
                const double r[6] = {g[0] - c[0], g[1] - c[1], g[2] - c[2],
                                     g[3] - c[3], g[4] - c[4], g[5] - c[5]};
                gram_add(gram, r);
            }
        }
    }
    const int above = sa_second_above6(gram, 1e-9, 0.0);
    if (above < 0) {
        s->failed = 1;
        return 0;
    }
    return above;
}

/* One candidate (xi, g) in the plane frame (see the reference's module docstring). */
static void consider(sink *s, const double xi[3], const double g[3])
{
    if (s->failed) {
        return;
    }
    const double ap[6] = {xi[0] - s->z0 * g[2], xi[1] + s->z0 * g[1], g[0], g[1], g[2], xi[2]};
    double a[6], nn = 0.0;
    for (int c = 0; c < 3; c++) {
        a[c] = ap[0] * s->R[0][c] + ap[1] * s->R[1][c] + ap[2] * s->R[2][c];
        a[3 + c] = ap[3] * s->R[0][c] + ap[4] * s->R[1][c] + ap[5] * s->R[2][c];
    }
    for (int c = 0; c < 6; c++) {
        nn += a[c] * a[c];
    }
    const double norm = sqrt(nn);
    if (!(norm > 0.0) || !isfinite(norm)) {
        return; /* the reference's NaN row, dropped by its cone test */
    }
    double key[6];
    for (int c = 0; c < 6; c++) {
        a[c] /= norm;
        key[c] = rint(a[c] * ROUND) + 0.0; /* + 0.0 folds -0.0 into 0.0 */
    }
    if (seen(s, key)) {
        return;
    }
    const ptrdiff_t P = (ptrdiff_t)s->n * s->k;
    const double *GT = s->GT;
    double *vals = s->vals, top = -INFINITY;
    for (ptrdiff_t j = 0; j < P; j++) {
        vals[j] = a[0] * GT[j] + a[1] * GT[P + j] + a[2] * GT[2 * P + j] +
                  a[3] * GT[3 * P + j] + a[4] * GT[4 * P + j] + a[5] * GT[5 * P + j];
    }
    for (ptrdiff_t j = 0; j < P; j++) {
        top = vals[j] > top ? vals[j] : top;
    }
    if (!(top <= TOL) || !face_rank5(s, s->vals)) {
        return;
    }
    memcpy(s->out + 6 * s->m, a, sizeof a);
    s->m++;
}

/* ---- the enumeration ------------------------------------------------------------------- */

typedef struct {
    int n, k;
    double x[SA_COPLANAR_MAX_FEET], y[SA_COPLANAR_MAX_FEET], mu[SA_COPLANAR_MAX_FEET];
    double phi[SA_COPLANAR_MAX_FEET], L[SA_COPLANAR_MAX_FEET][3];
    const double *N, *pos, *U; /* (n k, 3), (n k, 3), (n k, 2) */
} stance;

/* s_i(xi) mu_i = mu_i max_j u_j . A_i xi for every foot. */
static void support(const stance *st, const double xi[3], double *S)
{
    for (int i = 0; i < st->n; i++) {
        const double t0 = xi[0] - st->y[i] * xi[2], t1 = xi[1] + st->x[i] * xi[2];
        double best = -INFINITY;
        for (int j = 0; j < st->k; j++) {
            const double *u = st->U + 2 * (i * st->k + j);
            const double v = u[0] * t0 + u[1] * t1;
            best = v > best ? v : best;
        }
        S[i] = best * st->mu[i];
    }
}

/* The tipping lines: xi = 0, g = +-(l_a x l_b). */
static void tipping(const stance *st, sink *s)
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    for (int sign = 0; sign < 2; sign++) {
        for (int a = 0; a < st->n; a++) {
            for (int b = a + 1; b < st->n; b++) {
                double tip[3];
                sa_cross3(st->L[a], st->L[b], tip);
                if (sign) {
                    tip[0] = -tip[0], tip[1] = -tip[1], tip[2] = -tip[2];
                }
                consider(s, zero, tip);
            }
        }
    }
}

/* Two ties fix xi's direction, three tight feet g. */
static void two_ties(const stance *st, sink *s, double *xis, double *Ss)
{
    const int n = st->n, k = st->k, P = n * k;
    ptrdiff_t m = 0;
    for (int sign = 0; sign < 2; sign++) {
        for (int a = 0; a < P; a++) {
            for (int b = a + 1; b < P; b++) {
                if (a / k == b / k) {
                    continue;
                }
                double *xi = xis + 3 * m;
                sa_cross3(st->N + 3 * a, st->N + 3 * b, xi);
                if (sign) {
                    xi[0] = -xi[0], xi[1] = -xi[1], xi[2] = -xi[2];
                }
                if (norm3(xi) > TOL && sa_dot3(st->pos + 3 * a, xi) > TOL &&
                    sa_dot3(st->pos + 3 * b, xi) > TOL) {
                    m++;
                }
            }
        }
    }
    for (int sign = 0; sign < 2; sign++) {
        for (int i = 0; i < n; i++) {
            /* A_i xi = 0: xi along (y_i, -x_i, 1) */
            double *xi = xis + 3 * m;
            xi[0] = sign ? -st->y[i] : st->y[i];
            xi[1] = sign ? st->x[i] : -st->x[i];
            xi[2] = sign ? -1.0 : 1.0;
            m++;
        }
    }
    for (ptrdiff_t r = 0; r < m; r++) {
        double *xi = xis + 3 * r;
        const double nx = norm3(xi);
        xi[0] /= nx, xi[1] /= nx, xi[2] /= nx;
        support(st, xi, Ss + SA_COPLANAR_MAX_FEET * r);
    }
    for (int t0 = 0; t0 < n; t0++) {
        for (int t1 = t0 + 1; t1 < n; t1++) {
            for (int t2 = t1 + 1; t2 < n; t2++) {
                const int tri[3] = {t0, t1, t2};
                double lu[9];
                int perm[3];
                for (int r = 0; r < 3; r++) {
                    memcpy(lu + 3 * r, st->L[tri[r]], 3 * sizeof(double));
                }
                if (fabs(lu3(lu, perm)) < TOL) {
                    continue;
                }
                for (ptrdiff_t r = 0; r < m; r++) {
                    const double *S = Ss + SA_COPLANAR_MAX_FEET * r;
                    const double rhs[3] = {S[t0], S[t1], S[t2]};
                    double g[3];
                    solve3(lu, perm, rhs, g);
                    g[0] = -g[0], g[1] = -g[1], g[2] = -g[2];
                    int ok = 1;
                    for (int i = 0; i < n && ok; i++) {
                        ok = sa_dot3(g, st->L[i]) + S[i] <= 1e-9;
                    }
                    if (ok) {
                        consider(s, xis + 3 * r, g);
                    }
                }
            }
        }
    }
}

static void sort_doubles(double *v, ptrdiff_t m)
{
    for (ptrdiff_t i = 1; i < m; i++) {
        const double x = v[i];
        ptrdiff_t j = i;
        for (; j > 0 && v[j - 1] > x; j--) {
            v[j] = v[j - 1];
        }
        v[j] = x;
    }
}

/* mod(x, 2 pi) as NumPy's (the sign of 2 pi), cheaper for the angles met here. */
static double mod_2pi(double x)
{
    if (x >= 0.0 && x < TWO_PI) {
        return x;
    }
    if (x < 0.0 && x >= -TWO_PI) {
        const double m = x + TWO_PI;
        return m; /* fmod(x, 2 pi) = x exactly; NumPy then adds 2 pi */
    }
    if (x >= TWO_PI && x < 2.0 * TWO_PI) {
        return x - TWO_PI; /* exact, as fmod */
    }
    return np_mod(x, TWO_PI);
}

/* The null vector of the 4 x 5 M, scaled as the signed 4 x 4 minors (the generalized cross
 * product: z_c = (-1)^c det(M without column c)) and normalised: elimination with complete
 * pivoting, so the free column is the one whose minor is largest. Returns the minors' norm
 * (0 when M has rank below 4; z is then untouched). */
static double null_vector(const double M[4][5], double z[5])
{
    double A[4][5];
    int col[5] = {0, 1, 2, 3, 4};
    memcpy(A, M, sizeof A);
    double sign = 1.0, prod = 1.0;
    for (int s = 0; s < 4; s++) {
        int pr = s, pc = s;
        double best = -1.0;
        for (int r = s; r < 4; r++) {
            for (int c = s; c < 5; c++) {
                if (fabs(A[r][c]) > best) {
                    best = fabs(A[r][c]), pr = r, pc = c;
                }
            }
        }
        if (!(best > 0.0)) {
            return 0.0;
        }
        if (pr != s) {
            for (int c = 0; c < 5; c++) {
                const double t = A[s][c];
                A[s][c] = A[pr][c];
                A[pr][c] = t;
            }
            sign = -sign;
        }
        if (pc != s) {
            for (int r = 0; r < 4; r++) {
                const double t = A[r][s];
                A[r][s] = A[r][pc];
                A[r][pc] = t;
            }
            const int t = col[s];
            col[s] = col[pc];
            col[pc] = t;
            sign = -sign;
        }
        const double piv = A[s][s];
        prod *= piv;
        for (int r = s + 1; r < 4; r++) {
            const double f = A[r][s] / piv;
            for (int c = s + 1; c < 5; c++) {
                A[r][c] -= f * A[s][c];
            }
        }
    }
    /* w = (U^-1 (-u_free), 1) in pivoted order; the free column's minor is sign * prod (the
     * column moves cancel the (-1)^c), so z = sign prod w */
    double w[5];
    w[4] = 1.0;
    for (int r = 3; r >= 0; r--) {
        double acc = -A[r][4];
        for (int c = r + 1; c < 4; c++) {
            acc -= A[r][c] * w[c];
        }
        w[r] = acc / A[r][r];
    }
    double nw = 0.0;
    for (int c = 0; c < 5; c++) {
        nw += w[c] * w[c];
    }
    nw = sqrt(nw);
    const double scale = (sign * prod >= 0.0 ? 1.0 : -1.0) / nw;
    for (int c = 0; c < 5; c++) {
        z[col[c]] = w[c] * scale;
    }
    return fabs(prod) * nw;
}

/* The circle of tie plane p: e1, e2 orthonormal, both orthogonal to N_p. */
static void circle_basis(const double *Np, double e1[3], double e2[3])
{
    static const double helpers[2][3] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}};
    const double nN = norm3(Np);
    const double Nu[3] = {Np[0] / nN, Np[1] / nN, Np[2] / nN};
    sa_cross3(Nu, helpers[fabs(Nu[0]) < 0.9 ? 0 : 1], e1);
    const double n1 = norm3(e1);
    e1[0] /= n1, e1[1] /= n1, e1[2] /= n1;
    sa_cross3(Nu, e1, e2);
}

/* One tie, four tight feet, on the arcs of each tie plane's great circle. The breaks of plane
 * p are where another foot's tie plane crosses the circle (on that tie's positive side) and
 * where xi turns about a foot; the other ties of p's own foot cross it only there (their
 * normals and p's span the same foot's row space of A), so they are left out. */
static void arcs(const stance *st, sink *s, double *rec, double *breaks)
{
    const int n = st->n, k = st->k, P = n * k;
    ptrdiff_t nrec = 0;
    for (int p = 0; p < P; p++) {
        double e1[3], e2[3];
        circle_basis(st->N + 3 * p, e1, e2);
        ptrdiff_t count = 0;
        for (int r = 0; r < P; r++) {
            if (r / k == p / k) {
                continue;
            }
            /* N_r . xi(f) = c1 cos f + c2 sin f: zero at f and f + pi */
            const double c1 = sa_dot3(e1, st->N + 3 * r), c2 = sa_dot3(e2, st->N + 3 * r);
            const double h = sqrt(c1 * c1 + c2 * c2);
            if (!(h > 0.0)) {
                continue;
            }
            const double f = atan2(-c1, c2); /* cos f = c2 / h, sin f = -c1 / h */
            const double p1 = sa_dot3(e1, st->pos + 3 * r), p2 = sa_dot3(e2, st->pos + 3 * r);
            const double side = p1 * (c2 / h) + p2 * (-c1 / h);
            if (side > 0.0) {
                breaks[count++] = mod_2pi(f);
            } else if (side < 0.0) {
                breaks[count++] = mod_2pi(f + PI);
            }
        }
        for (int i = 0; i < n; i++) {
            const double piv[3] = {st->L[i][1], st->L[i][2], 1.0};
            const double turn = atan2(sa_dot3(e2, piv), sa_dot3(e1, piv));
            breaks[count++] = mod_2pi(turn);
            breaks[count++] = mod_2pi(turn + PI);
        }
        sort_doubles(breaks, count);
        const double own1 = sa_dot3(e1, st->pos + 3 * p), own2 = sa_dot3(e2, st->pos + 3 * p);
        double AE1[SA_COPLANAR_MAX_FEET][2], AE2[SA_COPLANAR_MAX_FEET][2];
        for (int i = 0; i < n; i++) {
            AE1[i][0] = e1[0] - st->y[i] * e1[2];
            AE1[i][1] = e1[1] + st->x[i] * e1[2];
            AE2[i][0] = e2[0] - st->y[i] * e2[2];
            AE2[i][1] = e2[1] + st->x[i] * e2[2];
        }
        for (ptrdiff_t b = 0; b < count; b++) {
            const double lo = breaks[b], hi = b + 1 < count ? breaks[b + 1] : breaks[0] + TWO_PI;
            const double mid = (lo + hi) / 2.0, cm = cos(mid), sm = sin(mid);
            if (!(own1 * cm + own2 * sm > 0.0)) {
                continue; /* outside the tie's own positive half */
            }
            const double xm[3] = {cm * e1[0] + sm * e2[0], cm * e1[1] + sm * e2[1],
                                  cm * e1[2] + sm * e2[2]};
            double M[4][5];
            for (int i = 0; i < n; i++) {
                /* the edge maximising u . A_i xi inside the arc: the nearest to A_i xi's
                 * direction (the reference rounds its angle to the nearest edge's) */
                const double t0 = xm[0] - st->y[i] * xm[2], t1 = xm[1] + st->x[i] * xm[2];
                const double *U = st->U + 2 * i * k;
                int jb = 0;
                double vb = U[0] * t0 + U[1] * t1;
                for (int j = 1; j < k; j++) {
                    const double v = U[2 * j] * t0 + U[2 * j + 1] * t1;
                    if (v > vb) {
                        vb = v, jb = j;
                    }
                }
                const double ux = U[2 * jb], uy = U[2 * jb + 1];
                M[i][0] = st->mu[i] * (ux * AE1[i][0] + uy * AE1[i][1]);
                M[i][1] = st->mu[i] * (ux * AE2[i][0] + uy * AE2[i][1]);
                M[i][2] = st->L[i][0];
                M[i][3] = st->L[i][1];
                M[i][4] = st->L[i][2];
            }
            double *out = rec + 9 * nrec;
            if (!(null_vector(M, out + 4) > MINOR_TOL)) {
                continue;
            }
            nrec++;
            out[0] = p, out[1] = lo, out[2] = hi;
            out[3] = atan2(out[5], out[4]);
        }
    }
    /* the candidates in the reference's order: every arc's z, then every arc's -z */
    for (int sign = 0; sign < 2; sign++) {
        for (ptrdiff_t r = 0; r < nrec; r++) {
            const double *a = rec + 9 * r;
            const double lo = a[1], hi = a[2];
            if (!(mod_2pi(a[3] + (sign ? PI : 0.0) - lo) <= (hi - lo) + 1e-9)) {
                continue;
            }
            double e1[3], e2[3];
            circle_basis(st->N + 3 * (ptrdiff_t)a[0], e1, e2);
            const double sg = sign ? -1.0 : 1.0;
            const double z0 = sg * a[4], z1 = sg * a[5];
            const double xi[3] = {z0 * e1[0] + z1 * e2[0], z0 * e1[1] + z1 * e2[1],
                                  z0 * e1[2] + z1 * e2[2]};
            const double g[3] = {sg * a[6], sg * a[7], sg * a[8]};
            consider(s, xi, g);
        }
    }
}

ptrdiff_t sa_coplanar_facets(int n, int sides, sa_cmat R, sa_cmat points, sa_cvec friction,
                             sa_cmat G, double *work, double *out)
{
    const layout w = plan(n, sides);
    const int k = sides, P = n * k;
    double *Gc = work + w.G, *N = work + w.N, *pos = work + w.pos, *U = work + w.U;
    sink s = {0};
    stance st = {0};
    s.n = st.n = n;
    s.k = st.k = k;
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            s.R[r][c] = SA_AT2(R, r, c);
        }
    }
    s.scale = 1.0;
    double *GT = work + w.GT;
    for (int j = 0; j < P; j++) {
        double *g = Gc + 6 * j;
        for (int c = 0; c < 6; c++) {
            g[c] = SA_AT2(G, j, c);
            GT[(ptrdiff_t)c * P + j] = g[c];
            s.scale = fabs(g[c]) > s.scale ? fabs(g[c]) : s.scale;
        }
    }
    for (int i = 0; i < n; i++) {
        double q[3];
        for (int r = 0; r < 3; r++) {
            q[r] = s.R[r][0] * SA_AT2(points, i, 0) + s.R[r][1] * SA_AT2(points, i, 1) +
                   s.R[r][2] * SA_AT2(points, i, 2);
        }
        st.x[i] = q[0], st.y[i] = q[1];
        if (i == 0) {
            s.z0 = q[2];
        }
        st.mu[i] = SA_AT(friction, i);
        st.L[i][0] = 1.0, st.L[i][1] = q[1], st.L[i][2] = -q[0];
        /* the first edge's tangential part: its force less the edges' mean (the normal) */
        double t[3] = {0.0, 0.0, 0.0};
        for (int j = 0; j < k; j++) {
            for (int c = 0; c < 3; c++) {
                t[c] += Gc[6 * (i * k + j) + c];
            }
        }
        for (int c = 0; c < 3; c++) {
            t[c] = Gc[6 * (i * k) + c] - t[c] / k;
        }
        st.phi[i] = atan2(sa_dot3(s.R[1], t), sa_dot3(s.R[0], t));
        for (int j = 0; j < k; j++) {
            const double theta = st.phi[i] + TWO_PI * j / k, psi = theta + PI / k;
            const double D0 = cos(psi), D1 = sin(psi);
            double *Nr = N + 3 * (i * k + j), *pr = pos + 3 * (i * k + j);
            U[2 * (i * k + j)] = cos(theta);
            U[2 * (i * k + j) + 1] = sin(theta);
            /* tie-plane normal (D x z) A_i and positivity row D A_i */
            Nr[0] = -D1, Nr[1] = D0, Nr[2] = D1 * q[1] + D0 * q[0];
            pr[0] = D0, pr[1] = D1, pr[2] = -D0 * q[1] + D1 * q[0];
        }
    }
    st.N = N, st.pos = pos, st.U = U;
    s.G = Gc;
    s.GT = GT;
    s.keys = work + w.keys;
    s.vals = work + w.vals;
    s.table = (int32_t *)(work + w.table);
    s.mask = (uint64_t)w.slots - 1;
    for (ptrdiff_t i = 0; i < w.slots; i++) {
        s.table[i] = -1;
    }
    s.out = out;
    tipping(&st, &s);
    two_ties(&st, &s, work + w.tie_xi, work + w.tie_S);
    if (n == 4) {
        arcs(&st, &s, work + w.arc, work + w.breaks);
    }
    return s.failed ? -1 : s.m;
}
