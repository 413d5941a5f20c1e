/*
 * Eigenvalues of small symmetric matrices (6 x 6: a face's Gram matrix in wrench space): the
 * rank test of the contact sets' facets (coplanar.c, hull_refit.c), decided as
 * np.linalg.eigvalsh would (Householder tridiagonal form, Sturm counts, implicit QL).
 */
#include "symmetric6.h"

#include <float.h>
#include <math.h>

/* The symmetric 6 x 6 z (lower triangle read and overwritten) to tridiagonal form by
 * Householder reflections: diagonal d, off-diagonal e[1..5] (e[i] couples i - 1 and i; e[0] =
 * 0). The first half of LAPACK's dsyev path, as np.linalg.eigvalsh. */
void sa_tridiagonal6(double z[6][6], double d[6], double e[6])
{
    enum { n = 6 };
    for (int i = n - 1; i > 0; i--) {
        const int l = i - 1;
        double h = 0.0, scale = 0.0;
        if (l > 0) {
            for (int k = 0; k < i; k++) {
                scale += fabs(z[i][k]);
            }
            if (scale == 0.0) {
                e[i] = z[i][l];
            } else {
                for (int k = 0; k < i; k++) {
                    z[i][k] /= scale;
                    h += z[i][k] * z[i][k];
                }
                double f = z[i][l];
                double g = f >= 0.0 ? -sqrt(h) : sqrt(h);
                e[i] = scale * g;
                h -= f * g;
                z[i][l] = f - g;
                f = 0.0;
                for (int j = 0; j < i; j++) {
                    g = 0.0;
                    for (int k = 0; k <= j; k++) {
                        g += z[j][k] * z[i][k];
                    }
                    for (int k = j + 1; k < i; k++) {
                        g += z[k][j] * z[i][k];
                    }
                    e[j] = g / h;
                    f += e[j] * z[i][j];
                }
                const double hh = f / (h + h);
                for (int j = 0; j < i; j++) {
                    f = z[i][j];
                    e[j] = g = e[j] - hh * f;
                    for (int k = 0; k <= j; k++) {
                        z[j][k] -= f * e[k] + g * z[i][k];
                    }
                }
            }
        } else {
            e[i] = z[i][l];
        }
        d[i] = h;
    }
    e[0] = 0.0;
    for (int i = 0; i < n; i++) {
        d[i] = z[i][i];
    }
}

/* The eigenvalues (unordered, into d) of the tridiagonal (d, e) from sa_tridiagonal6, by implicit
 * QL; e is overwritten. Returns 0, or -1 when QL took over 30 steps for an eigenvalue. */
int sa_tridiagonal_eigvals6(double d[6], double e[6])
{
    enum { n = 6 };
    for (int i = 1; i < n; i++) {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    for (int l = 0; l < n; l++) {
        int iter = 0, m;
        do {
            for (m = l; m < n - 1; m++) {
                const double dd = fabs(d[m]) + fabs(d[m + 1]);
                if (fabs(e[m]) <= DBL_EPSILON * dd) {
                    break;
                }
            }
            if (m != l) {
                if (iter++ == 30) {
                    return -1;
                }
                double g = (d[l + 1] - d[l]) / (2.0 * e[l]);
                double r = sqrt(g * g + 1.0);
                g = d[m] - d[l] + e[l] / (g + (g >= 0.0 ? r : -r));
                double s = 1.0, c = 1.0, p = 0.0;
                int i;
                for (i = m - 1; i >= l; i--) {
                    const double f = s * e[i], b = c * e[i];
                    e[i + 1] = r = sqrt(f * f + g * g);
                    if (r == 0.0) {
                        d[i + 1] -= p;
                        e[m] = 0.0;
                        break;
                    }
                    s = f / r;
                    c = g / r;
                    g = d[i + 1] - p;
                    r = (d[i] - g) * s + 2.0 * c * b;
                    d[i + 1] = g + (p = s * r);
                    g = c * r - b;
                }
                if (r == 0.0 && i >= l) {
                    continue;
                }
                d[l] -= p;
                e[l] = g;
                e[m] = 0.0;
            }
        } while (m != l);
    }
    return 0;
}

/* How many eigenvalues of the tridiagonal (d, e) from sa_tridiagonal6 are below x: the negative
 * pivots of its LDL^T shifted by x (Sturm count; backward stable, as LAPACK's dstebz). */
int sa_count_below6(const double d[6], const double e[6], double x)
{
    double e2max = 1.0;
    for (int i = 1; i < 6; i++) {
        e2max = e[i] * e[i] > e2max ? e[i] * e[i] : e2max;
    }
    const double pivmin = DBL_MIN * e2max;
    int count = 0;
    double q = d[0] - x;
    for (int i = 0;; i++) {
        if (fabs(q) < pivmin) {
            q = -pivmin;
        }
        count += q < 0.0;
        if (i == 5) {
            break;
        }
        q = d[i + 1] - x - e[i + 1] * e[i + 1] / q;
    }
    return count;
}

/* Whether the second smallest eigenvalue of the symmetric positive semidefinite 6 x 6 z (lower
 * triangle; overwritten) is above rel times its largest, as a reference deciding from
 * np.linalg.eigvalsh would. The largest lies between the tridiagonal form's largest diagonal
 * entry and its Gershgorin bound: Sturm counts at the threshold from either end decide most; QL
 * finds every eigenvalue for the rest. band = 0: 1 above, 0 not (-1: QL did not converge);
 * band > 0: 1 above (1 + band) times the threshold, 0 below (1 - band) times it, -1 between
 * (or no convergence), for a caller that leaves those to the reference. */
int sa_second_above6(double z[6][6], double rel, double band)
{
    double d[6], e[6];
    sa_tridiagonal6(z, d, e);
    double lo = d[0], hi = 0.0;
    for (int i = 0; i < 6; i++) {
        const double reach = d[i] + (i > 0 ? fabs(e[i]) : 0.0) + (i < 5 ? fabs(e[i + 1]) : 0.0);
        lo = d[i] > lo ? d[i] : lo;
        hi = reach > hi ? reach : hi;
    }
    const double up = 1.0 + band, down = 1.0 - band;
    if (sa_count_below6(d, e, up * rel * (hi > 1e-300 ? hi : 1e-300)) <= 1) {
        return 1; /* lambda_2 >= up rel hi >= up rel lambda_max */
    }
    if (sa_count_below6(d, e, down * rel * (lo > 1e-300 ? lo : 1e-300)) >= 2) {
        return 0; /* lambda_2 < down rel lo <= down rel lambda_max */
    }
    if (sa_tridiagonal_eigvals6(d, e) < 0) {
        return -1;
    }
    double lo0 = INFINITY, lo1 = INFINITY, top = -INFINITY;
    for (int c = 0; c < 6; c++) {
        const double x = d[c];
        if (x < lo0) {
            lo1 = lo0;
            lo0 = x;
        } else if (x < lo1) {
            lo1 = x;
        }
        top = x > top ? x : top;
    }
    const double bar = rel * (top > 1e-300 ? top : 1e-300);
    if (band == 0.0) {
        return lo1 > bar;
    }
    return lo1 > up * bar ? 1 : lo1 < down * bar ? 0 : -1;
}
