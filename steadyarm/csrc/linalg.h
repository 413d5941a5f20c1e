/*
 * The one small dense LU of the kernels (up to SA_MAXN x SA_MAXN, row-major, no allocation):
 * the wrench map N = (J^T)^-1 of the model rows [0041], the arm block M_aa^-1 of the free-motion
 * limit [0054] and the Gram matrix of the adjuster's active face [0057].
 */
#ifndef STEADYARM_LINALG_H
#define STEADYARM_LINALG_H

/* LU with partial pivoting of the n x n matrix T (T[i*n+j]), in place: unit-lower L below the
 * diagonal, U on and above it; row i of LU is row piv[i] of T. Returns 0, or -1 when a pivot is
 * exactly zero. */
int sa_lu_factor(double *T, int n, int *piv);

/* x = T^-1 b from sa_lu_factor's LU and piv (x and b distinct). */
void sa_lu_solve(const double *LU, int n, const int *piv, const double *b, double *x);

/* Tinv = T^-1, one sa_lu_solve per unit column; T is overwritten by its LU (callers read U's
 * diagonal afterwards). Returns 0, or -1 when a pivot is exactly zero. */
int sa_invert(double *T, int n, double *Tinv);

#endif
