/*
 * The array work of the two-sole cold build (the base rate, not the 1 kHz path), each piece the
 * same decisions as a NumPy reference in steadyarm/stabilizer/ (which stays the fallback):
 * - null_directions (perturbed_hull): the refit of each group of points' hyperplane, shifted
 *   Cholesky of its Gram matrix and two inverse-iteration solves, in NumPy's order of
 *   operations (the same digits);
 * - face_rank (wrench_polyhedron.face_rank_filter): the rank-5 test of each candidate facet,
 *   the face's Gram matrix and its second smallest eigenvalue against 1e-9 of its largest,
 *   rows near the threshold left to the reference;
 * - first_rows: the first of each distinct row (np.unique's indices);
 *   ridges_paired (perturbed_hull.closed): the closure check; row_max: row maxima of a product
 *   (callers fall back to the product near their threshold).
 * Contiguous row-major arrays; scratch from the caller.
 */
#ifndef STEADYARM_HULL_REFIT_H
#define STEADYARM_HULL_REFIT_H

#include <stddef.h>
#include <stdint.h>

#define SA_REFIT_MAXD 7 /* dimension of the points null directions are refitted for: runs
                           * below 8 long, which NumPy sums in the orders of hull_refit.c */
#define SA_RANK_DIM 6   /* wrench space: the rank test's Gram matrices are 6 x 6 */

/* For each of m sets of points: the unit direction nearest the null space of the set's Gram
 * matrix, from a guess, and the Cholesky pivots. As the reference, in its order of operations:
 * the Gram matrix shifted by 1e-13 of its trace on the diagonal, factored L L^T (each
 * diagonal clipped below at 1e-300 before its square root), then twice x <- (L L^T)^-1 x,
 * x <- x / |x|, from x = guess.
 *
 * guess (m, d); gram (m, d, d): each set's sum of p p^T (lower triangle read); x (m, d) out:
 * the unit directions; pivots (m, d) out: L_ii^2 / max(trace, 1e-300). 1 <= d <= SA_REFIT_MAXD. */
void sa_null_directions(ptrdiff_t m, int d, const double *guess, const double *gram, double *x,
                        double *pivots);

/* For each of m unit directions a (rows of H (m, 6)): whether the face of
 * sum_s f_s conv(G_s) + cone(union G_s) in direction a has rank 5, as the reference decides it
 * (second smallest eigenvalue of the face's Gram matrix above rel times its largest, from
 * np.linalg.eigvalsh). G (sum of sizes, 6): the groups' generators, group after group;
 * sizes[s] >= 1 of them in group s (of ngroups); loaded[s]: f_s > 0; V (m, sum of sizes): the
 * values a . g, group after group, as the reference computes them (H @ G_s^T), so that the
 * maximisers, the first maximiser and the tight generators are the reference's to the bit; tol:
 * how close to a row's maximum a generator counts as maximising (absolute). The Gram matrix is
 * formed as the reference forms it (tight generators' g g^T; for a loaded group the
 * maximisers' g g^T less the cross terms with the first maximiser), its sums in this order.
 *
 * keep (m,) out: 1 rank 5, 0 lower, -1 undecided: the second smallest eigenvalue within 1e-3
 * (relative) of the threshold, a value not finite, or the eigenvalue iteration did not converge
 * (the caller runs the reference for those). */
void sa_face_rank(ptrdiff_t m, int ngroups, const int *sizes, const int *loaded,
                  const double *G, const double *V, double tol, double rel, signed char *keep);

/* The first occurrence of each distinct row of R (m, k), rows compared byte for byte (as NumPy
 * compares a void view), ascending: np.sort of np.unique(R as void rows, return_index=True)'s
 * indices. first (m,) out; table: scratch of sa_first_rows_table(m) 64-bit words. Returns how
 * many distinct rows. */
size_t sa_first_rows_table(ptrdiff_t m);
ptrdiff_t sa_first_rows(ptrdiff_t m, int k, const double *R, int64_t *table, int64_t *first);

/* The largest entry of each row of A B^T: out[i] = max_j A_i . B_j, A (m, k), B (n, k), n >= 1.
 * BT: scratch of k n doubles (B transposed, so that the products run along B's rows). The sums
 * are in order of k, not BLAS's: callers decide thresholds only outside a roundoff band. */
void sa_row_max(ptrdiff_t m, ptrdiff_t n, int k, const double *A, const double *B, double *BT,
                double *out);

/* Whether every ridge of a triangulated hull lies in an even number of its simplices: simplices
 * (m, d) vertex indices in 0..63 (int32, as Qhull's), each ridge the bit set of a simplex's
 * vertices less one. table: scratch of sa_first_rows_table(m * d) 64-bit words. 1: closed,
 * 0: not, -1: a vertex index out of range. */
int sa_ridges_paired(ptrdiff_t m, int d, const int32_t *simplices, uint64_t *table);

#endif
