/*
 * Spatial algebra of wrenches [force; moment] (N, N m; world axes), one copy for the kernels:
 * moving a wrench to a reference point, and the gravity wrench. It serves the model rows of
 * [0041] (the base set is given about the reference point [0038]) and the free-motion limit
 * [0054]. The skew matrix [r]x never appears: its product r x f is written out.
 * steadyarm/spatial.py is the NumPy side's copy.
 */
#ifndef STEADYARM_SPATIAL_H
#define STEADYARM_SPATIAL_H

#include <stddef.h>

#include "view.h"

/* out = a x b ([a]x b); out may not alias a or b. */
SA_INLINE void sa_cross3(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* a . b of 3-vectors. */
SA_INLINE double sa_dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* out = S(r) w = [f; n + r x f]: the wrench w about the reference point, r from the reference
 * to w's point. w and out are 6-vectors with element strides ws and os (columns of a matrix). */
void sa_shift_wrench(const double *r, const double *w, ptrdiff_t ws, double *out, ptrdiff_t os);

/* out = [f; n - r x f]: undoes sa_shift_wrench (up to rounding: r x f is formed first). */
void sa_unshift_wrench(const double *r, const double *w, ptrdiff_t ws, double *out,
                       ptrdiff_t os);

/* out = [mg; c x mg]: the weight mg [N] applied at c, about the reference point (c relative to
 * it). */
void sa_gravity_wrench(const double *c, const double *mg, double *out);

#endif
