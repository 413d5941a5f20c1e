/*
 * The one small dense LU of the kernels (see linalg.h): [0041] wrench map, [0054] arm block,
 * [0057] active-face Gram matrix.
 */
#include "linalg.h"

#include <math.h>

#include "view.h"

/* The LU is written once, as inline functions; sa_invert instantiates them for n = 6 (the
 * Jacobian, the arm block) and for any n (SA_INLINE). */

/* Row k's pivot: the largest |T_ik|, i >= k (the first one on ties, as LAPACK). */
SA_INLINE int pivot_row(const double *T, int n, int k, double *big)
{
    int best = k;
    *big = fabs(T[k * n + k]);
    for (int i = k + 1; i < n; i++) {
        if (fabs(T[i * n + k]) > *big) {
            *big = fabs(T[i * n + k]);
            best = i;
        }
    }
    return best;
}

SA_INLINE int lu_factor(double *T, int n, int *piv)
{
    for (int i = 0; i < n; i++) {
        piv[i] = i;
    }
    for (int k = 0; k < n; k++) {
        double big;
        int best = pivot_row(T, n, k, &big);
        if (big == 0.0) {
            return -1;
        }
        if (best != k) {
            for (int j = 0; j < n; j++) {
                double t = T[k * n + j];
                T[k * n + j] = T[best * n + j];
                T[best * n + j] = t;
            }
            int t = piv[k];
            piv[k] = piv[best];
            piv[best] = t;
        }
        for (int i = k + 1; i < n; i++) {
            double f = T[i * n + k] / T[k * n + k];
            T[i * n + k] = f;
            for (int j = k + 1; j < n; j++) {
                T[i * n + j] -= f * T[k * n + j];
            }
        }
    }
    return 0;
}

SA_INLINE void lu_solve(const double *LU, int n, const int *piv, const double *b, double *x)
{
    for (int i = 0; i < n; i++) { /* L y = P b */
        double s = b[piv[i]];
        for (int j = 0; j < i; j++) {
            s -= LU[i * n + j] * x[j];
        }
        x[i] = s;
    }
    for (int i = n - 1; i >= 0; i--) { /* U x = y */
        double s = x[i];
        for (int j = i + 1; j < n; j++) {
            s -= LU[i * n + j] * x[j];
        }
        x[i] = s / LU[i * n + i];
    }
}

SA_INLINE int invert(double *T, int n, double *Tinv)
{
    int piv[SA_MAXN];
    if (lu_factor(T, n, piv) < 0) {
        return -1;
    }
    for (int c = 0; c < n; c++) {
        double e[SA_MAXN] = {0.0}, x[SA_MAXN];
        e[c] = 1.0;
        lu_solve(T, n, piv, e, x);
        for (int i = 0; i < n; i++) {
            Tinv[i * n + c] = x[i];
        }
    }
    return 0;
}

int sa_lu_factor(double *T, int n, int *piv)
{
    return lu_factor(T, n, piv);
}

void sa_lu_solve(const double *LU, int n, const int *piv, const double *b, double *x)
{
    lu_solve(LU, n, piv, b, x);
}

int sa_invert(double *T, int n, double *Tinv)
{
    return n == 6 ? invert(T, 6, Tinv) : invert(T, n, Tinv);
}
