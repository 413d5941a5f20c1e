/*
 * Eigenvalues of small symmetric 6 x 6 matrices for the facets' rank test (see symmetric6.c).
 */
#ifndef STEADYARM_SYMMETRIC6_H
#define STEADYARM_SYMMETRIC6_H

/* The symmetric z (lower triangle read and overwritten) to tridiagonal form: diagonal d,
 * off-diagonal e[1..5] (e[i] couples i - 1 and i; e[0] = 0). */
void sa_tridiagonal6(double z[6][6], double d[6], double e[6]);

/* The eigenvalues (unordered, into d) of the tridiagonal (d, e); e is overwritten. 0, or -1
 * when QL took over 30 steps for an eigenvalue. */
int sa_tridiagonal_eigvals6(double d[6], double e[6]);

/* How many eigenvalues of the tridiagonal (d, e) are below x (a Sturm count). */
int sa_count_below6(const double d[6], const double e[6], double x);

/* Whether the second smallest eigenvalue of the PSD z (lower triangle; overwritten) is above
 * rel times its largest: 1 or 0, -1 when undecided (within band of the threshold, band > 0) or
 * QL did not converge. */
int sa_second_above6(double z[6][6], double rel, double band);

#endif
