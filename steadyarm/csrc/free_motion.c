/*
 * The free-motion limit [0054] (see free_motion.h). Reference: FreeMotionLimiter.limit.
 */
#include "free_motion.h"

#include <math.h>

#include "linalg.h"
#include "ray.h"
#include "spatial.h"

/* The arm's accelerations x = M_aa^-1 d, d = request - b_a; b gets b_a. Returns -1 when M_aa is
 * singular. */
static int arm_accelerations(const sa_free_motion *in, int n, double *b, double *d, double *x)
{
    double T[SA_MAXN * SA_MAXN], Tinv[SA_MAXN * SA_MAXN];
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) {
            T[i * n + j] = sa_sym_at(&in->M_aa, i, j);
        }
        b[i] = SA_AT(in->b_a, i);
        d[i] = SA_AT(in->request, i) - b[i];
    }
    if (sa_invert(T, n, Tinv) < 0) {
        return -1;
    }
    for (int i = 0; i < n; i++) {
        double acc = 0.0;
        for (int j = 0; j < n; j++) {
            acc += Tinv[i * n + j] * d[j];
        }
        x[i] = acc;
    }
    return 0;
}

/* The contact wrench about the reference point at b_a (u0) and its change along d (u1). */
static void contact_wrenches(const sa_free_motion *in, int n, const double *x, double *u0,
                             double *u1)
{
    double w0[6], w1[6]; /* about the centre of gravity */
    for (int r = 0; r < 6; r++) {
        double s0 = 0.0, s1 = 0.0;
        for (ptrdiff_t j = 0; j < in->dq.n; j++) {
            s0 += SA_AT2(in->dAg, r, j) * SA_AT(in->dq, j);
        }
        for (int j = 0; j < n; j++) {
            s1 += SA_AT2(in->Ag, r, in->lo + j) * x[j];
        }
        w0[r] = s0 - SA_AT(in->bias, r);
        w1[r] = s1;
    }
    double c[3];
    for (int k = 0; k < 3; k++) {
        c[k] = SA_AT(in->com, k) - SA_AT(in->ref, k);
    }
    sa_shift_wrench(c, w0, 1, u0, 1);
    sa_shift_wrench(c, w1, 1, u1, 1);
}

/* The ray test of u0 + s u1 on the contact rows with `fraction` of each slack, unclamped;
 * *feasible = 0 when u0 itself is outside. worst[g] gets min over rows of slack - s_g r1 on the
 * grid s_g = g / SA_FREE_MOTION_STEPS (the least-violation search when infeasible). */
static double contact_ray(const sa_free_motion *in, const double *u0, const double *u1,
                          double fraction, int *feasible, double *worst)
{
    double best = INFINITY;
    *feasible = 1;
    for (int g = 0; g <= SA_FREE_MOTION_STEPS; g++) {
        worst[g] = INFINITY;
    }
    for (ptrdiff_t i = 0; i < in->Hc.n0; i++) {
        double r0 = 0.0, r1 = 0.0;
        for (int k = 0; k < 6; k++) {
            const double h = SA_AT2(in->Hc, i, k);
            r0 += h * u0[k];
            r1 += h * u1[k];
        }
        const double slack = SA_AT(in->hc, i) - r0;
        if (slack < 0.0) {
            *feasible = 0;
        }
        for (int g = 0; g <= SA_FREE_MOTION_STEPS; g++) {
            const double w = slack - ((double)g / SA_FREE_MOTION_STEPS) * r1;
            worst[g] = w < worst[g] ? w : worst[g];
        }
        best = sa_ray_step(r1, fraction * slack, best);
    }
    return best;
}

int sa_free_motion_limit(const sa_free_motion *in, double fraction, sa_vec tau,
                         sa_free_motion_result *res)
{
    const int n = (int)in->request.n;
    double b[SA_MAXN], d[SA_MAXN], x[SA_MAXN], u0[6], u1[6], worst[SA_FREE_MOTION_STEPS + 1];
    if (arm_accelerations(in, n, b, d, x) < 0) {
        return -1;
    }
    contact_wrenches(in, n, x, u0, u1);
    double s = sa_ray_clamp(contact_ray(in, u0, u1, fraction, &res->feasible, worst), 1.0);
    if (!res->feasible) { /* the least-violating scale; the first of equal ones */
        int best = 0;
        for (int g = 1; g <= SA_FREE_MOTION_STEPS; g++) {
            best = worst[g] > worst[best] ? g : best;
        }
        s = (double)best / SA_FREE_MOTION_STEPS;
    }
    for (int j = 0; j < n; j++) { /* s = 1: the request itself, not b_a + (request - b_a) */
        SA_AT(tau, j) = s >= 1.0 && res->feasible ? SA_AT(in->request, j) : b[j] + s * d[j];
    }
    res->scale = s;
    return 0;
}

void sa_rate_filter(sa_vec acc, sa_cvec dq, sa_vec dq_prev, double keep, sa_cvec gain)
{
    for (ptrdiff_t i = 0; i < acc.n; i++) {
        const double x = SA_AT(dq, i);
        const double change = (x - SA_AT(dq_prev, i)) * SA_AT(gain, i);
        SA_AT(acc, i) = SA_AT(acc, i) * keep + change;
        SA_AT(dq_prev, i) = x;
    }
}
