/*
 * The free-motion limit [0054]: with base and legs held still, the arm accelerates by
 * M_aa^-1 (request - b_a), b_a = n[arm] (n = C dq + g); the contact wrench about the centre of
 * gravity is dAg dq - bias plus Ag_a M_aa^-1 (request - b_a), bias = [mg; 0] less the measured
 * motion of base and legs. Moved to the reference point it must satisfy the contact rows
 * Hc w <= hc; the request is scaled about b_a until it does, using `fraction` of the slack; when
 * even b_a leaves the set, the scale on a grid of SA_FREE_MOTION_STEPS + 1 in [0, 1] that leaves
 * it least. Reference: FreeMotionLimiter.limit.
 */
#ifndef STEADYARM_FREE_MOTION_H
#define STEADYARM_FREE_MOTION_H

#include "view.h"

/* Must equal free_motion_limiter.LEAST_VIOLATION_STEPS. */
#define SA_FREE_MOTION_STEPS 20

typedef struct {
    sa_cmat M_aa;    /* (n_arm, n_arm) the arm block of M, upper triangle */
    sa_cvec b_a;     /* (n_arm,) the arm rows of C dq + g */
    sa_cmat Ag, dAg; /* (6, nv) centroidal momentum matrix and its rate */
    sa_cvec dq;      /* (nv,) */
    ptrdiff_t lo;    /* the arm's columns lo..lo+n_arm of Ag, n_arm = request.n <= SA_MAXN */
    sa_cvec com, ref;
    sa_cvec bias; /* (6,) [mg; 0] - A_G,o ddq_o: the contact wrench's terms besides dAg dq, arm */
    sa_cmat Hc; /* (mc, 6) contact rows about the reference point */
    sa_cvec hc;
    sa_cvec request;
} sa_free_motion;

typedef struct {
    double scale; /* of request - b_a, in [0, 1] */
    int feasible; /* 0: even b_a leaves the set (scale: the least-violating one) */
} sa_free_motion_result;

/* Writes tau. Returns 0, or -1 when M_aa is singular (tau untouched). */
int sa_free_motion_limit(const sa_free_motion *in, double fraction, sa_vec tau,
                         sa_free_motion_result *res);

/* The filtered rate of change, in place: acc = acc keep + (dq - dq_prev) gain, then
 * dq_prev = dq. Reference: FreeMotionLimiter.observe. */
void sa_rate_filter(sa_vec acc, sa_cvec dq, sa_vec dq_prev, double keep, sa_cvec gain);

#endif
