/*
 * Spatial algebra of wrenches (see spatial.h), for the model rows [0041] and the free-motion
 * limit [0054]. Each sum keeps the order of the first build: another order rounds differently
 * in the last bits, and the kernels' results are kept identical from build to build.
 */
#include "spatial.h"

void sa_shift_wrench(const double *r, const double *w, ptrdiff_t ws, double *out, ptrdiff_t os)
{
    const double f0 = w[0], f1 = w[ws], f2 = w[2 * ws];
    out[0] = f0;
    out[os] = f1;
    out[2 * os] = f2;
    /* n + r1 f2 - r2 f1, left to right: not n + (r x f), which rounds differently */
    out[3 * os] = w[3 * ws] + r[1] * f2 - r[2] * f1;
    out[4 * os] = w[4 * ws] + r[2] * f0 - r[0] * f2;
    out[5 * os] = w[5 * ws] + r[0] * f1 - r[1] * f0;
}

void sa_unshift_wrench(const double *r, const double *w, ptrdiff_t ws, double *out,
                       ptrdiff_t os)
{
    const double f[3] = {w[0], w[ws], w[2 * ws]};
    double rf[3];
    sa_cross3(r, f, rf);
    out[0] = f[0];
    out[os] = f[1];
    out[2 * os] = f[2];
    out[3 * os] = w[3 * ws] - rf[0];
    out[4 * os] = w[4 * ws] - rf[1];
    out[5 * os] = w[5 * ws] - rf[2];
}

void sa_gravity_wrench(const double *c, const double *mg, double *out)
{
    out[0] = mg[0];
    out[1] = mg[1];
    out[2] = mg[2];
    sa_cross3(c, mg, out + 3);
}
