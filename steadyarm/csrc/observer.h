/*
 * The arm limiter's per-tick bookkeeping [0045]-[0053]: the tick's input check, the generalized
 * momentum observer's step on the arm rows [0046]-[0050] and the contact detector's per-joint
 * hysteresis latches [0050], [0052].
 */
#ifndef STEADYARM_OBSERVER_H
#define STEADYARM_OBSERVER_H

#include "view.h"

/* 1 iff every |x| <= bound over the concatenation of parts[0..nparts) (NaN fails) and the base
 * quaternion parts[0][3:7] (q, at least 7 entries) has |q|^2 within 1e-3 of 1. bounds has the
 * total length. */
int sa_tick_input_ok(sa_cvec bounds, const sa_cvec *parts, int nparts);

/* The observer's sample and its stored previous one, on the arm rows lo..lo+n_arm. */
typedef struct {
    sa_cmat M;     /* (nv, nv), upper triangle [kg m^2] */
    sa_cvec n, dq; /* n = C dq + g (nv,) [N m], dq (nv,) */
    ptrdiff_t lo, n_arm;
    sa_mat M_prev; /* (n_arm, nv) */
    sa_vec n_prev, dq_prev;
} sa_momentum;

/* Keeps this sample's arm rows of M and n, and dq, as the previous sample. */
void sa_momentum_store(const sa_momentum *s);

/* tau_ext = (M + M_prev)/2 (dq - dq_prev)/dt + (n + n_prev)/2 - tau,
 * r += (1 - exp(-gain dt)) (tau_ext - r); then this sample becomes the previous one. */
void sa_momentum_step(const sa_momentum *s, sa_cvec tau, double dt, sa_cvec gain, sa_vec r);

/* Per-joint latches, in place; collision may be NULL. Returns the flags of latch_update
 * (steadyarm/_kernels.c): 1 some latch set, 2 some finite |tau_fil| above collision, 4 all
 * finite. */
long sa_latch_update(sa_cvec tau_fil, sa_cvec contact_on, sa_cvec contact_off,
                     const sa_cvec *collision, sa_bvec latched);

#endif
