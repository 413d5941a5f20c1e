/*
 * The ray test (see ray.h): fine steps [0056]-[0057], free-motion scale [0054], coarse step's
 * ray to the stored tangent plane [0056].
 */
#include "ray.h"

#include <math.h>

SA_INLINE double ray_scale(const double *A, const double *b, ptrdiff_t m, int n,
                           const double *o, const double *d, double s_max)
{
    double best = INFINITY;
    for (ptrdiff_t i = 0; i < m; i++) {
        const double *a = A + i * n;
        double ad = 0.0, ao = 0.0;
        for (int j = 0; j < n; j++) {
            ad += a[j] * d[j];
            ao += a[j] * o[j];
        }
        best = sa_ray_step(ad, b[i] - ao, best);
    }
    return sa_ray_clamp(best, s_max);
}

double sa_ray_scale(const double *A, const double *b, ptrdiff_t m, int n, const double *o,
                    const double *d, double s_max)
{
    /* n = 6, the arm: an unrolled copy (SA_INLINE) */
    return n == 6 ? ray_scale(A, b, m, 6, o, d, s_max) : ray_scale(A, b, m, n, o, d, s_max);
}

int sa_segment_point(sa_cvec normal, double offset, sa_cvec start, sa_cvec end, sa_vec out)
{
    double nd = 0.0, ns = 0.0;
    for (ptrdiff_t i = 0; i < normal.n; i++) {
        const double ni = SA_AT(normal, i), si = SA_AT(start, i);
        nd += ni * (SA_AT(end, i) - si);
        ns += ni * si;
    }
    if (!(nd > STEADYARM_RAY_TOL)) {
        return 0;
    }
    double s = (offset - ns) / nd;
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    for (ptrdiff_t i = 0; i < normal.n; i++) {
        const double si = SA_AT(start, i);
        SA_AT(out, i) = si + s * (SA_AT(end, i) - si);
    }
    return 1;
}
