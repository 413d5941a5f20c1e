/*
 * Strided views of float64 (and bool) arrays: the one calling convention of the kernels' maths
 * (observer.c, torque_rows.c, free_motion.c, euclidean.c, ray.c; the 1 kHz path, [0045]-[0058]).
 *
 * Strides are in elements, so a NumPy view or a Pinocchio array is read where it lies, without a
 * copy; the binding (steadyarm/_kernels.c) builds the views from the arrays it checked.
 */
#ifndef STEADYARM_VIEW_H
#define STEADYARM_VIEW_H

#include <stddef.h>

#define SA_MAXN 6 /* arm joints the kernels take: stack buffers are sized by it */

typedef struct {
    const double *p;
    ptrdiff_t n, s; /* x_i = p[i s] */
} sa_cvec;

typedef struct {
    double *p;
    ptrdiff_t n, s;
} sa_vec;

typedef struct {
    const double *p;
    ptrdiff_t n0, n1, s0, s1; /* x_ij = p[i s0 + j s1] */
} sa_cmat;

typedef struct {
    double *p;
    ptrdiff_t n0, n1, s0, s1;
} sa_mat;

typedef struct {
    unsigned char *p; /* NumPy bools: one byte, 0 or 1 */
    ptrdiff_t n, s;
} sa_bvec;

/* For a routine written once and instantiated by its caller for n = 6 (the arm's joints) as
 * well as for any n: the n = 6 copy is unrolled, same operations in the same order. */
#if defined(__GNUC__)
#define SA_INLINE static inline __attribute__((always_inline))
#else
#define SA_INLINE static inline
#endif

#define SA_AT(v, i) ((v).p[(i) * (v).s])
#define SA_AT2(a, i, j) ((a).p[(i) * (a).s0 + (j) * (a).s1])

/* Entry (r, j) of a symmetric M read from its upper triangle only: Pinocchio's crba fills just
 * that one. */
static inline double sa_sym_at(const sa_cmat *M, ptrdiff_t r, ptrdiff_t j)
{
    return j < r ? SA_AT2(*M, j, r) : SA_AT2(*M, r, j);
}

#endif
