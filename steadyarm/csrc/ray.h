/*
 * The ray test, one copy for the kernels: the largest s in [0, s_max] with A (o + s d) <= b, o
 * inside. The task limit's fine step [0056]-[0057], the free-motion scale [0054], the Euclidean
 * adjuster's pull back into the model [0057]; and the coarse step's ray to one plane [0056].
 * steadyarm/sets/ray.py is the NumPy side's copy, with the same tolerance.
 */
#ifndef STEADYARM_RAY_H
#define STEADYARM_RAY_H

#include <stddef.h>

#include "view.h"

/* Smallest row rate a_i.d that counts as heading outward: rows at or below it are taken as
 * parallel to the ray and never bind. */
#define STEADYARM_RAY_TOL 1e-15

/* One row: best = min(best, slack / ad) when the row heads outward (ad = a_i.d, slack =
 * b_i - a_i.o). Inline, for the kernels that form their rows on the fly. */
static inline double sa_ray_step(double ad, double slack, double best)
{
    if (ad > STEADYARM_RAY_TOL) {
        const double ratio = slack / ad;
        best = ratio < best ? ratio : best;
    }
    return best;
}

/* The scale from the rows' minimum: s_max when nothing binds before it (best = INFINITY: no row
 * heads outward), 0 when o is already outside. */
static inline double sa_ray_clamp(double best, double s_max)
{
    return best >= s_max ? s_max : (best < 0.0 ? 0.0 : best);
}

/* The ray test on m contiguous rows A (m, n) and offsets b, from o along d, capped at s_max. */
double sa_ray_scale(const double *A, const double *b, ptrdiff_t m, int n, const double *o,
                    const double *d, double s_max);

/* Where the segment start + s (end - start), s in [0, 1], meets the plane normal.x = offset
 * (s clamped into [0, 1]), written to out. Returns 0 (out untouched) when the segment does not
 * head across the plane: normal.(end - start) <= STEADYARM_RAY_TOL. */
int sa_segment_point(sa_cvec normal, double offset, sa_cvec start, sa_cvec end, sa_vec out);

#endif
