/*
 * The arm limiter's per-tick bookkeeping [0045]-[0053]: the tick's input check, the generalized
 * momentum observer's step on the arm rows [0046]-[0050] and the contact detector's per-joint
 * hysteresis latches [0050], [0052].
 */
#ifndef STEADYARM_OBSERVER_H
#define STEADYARM_OBSERVER_H

#include "view.h"

/* The tick's input check. SA_INPUT_INVALID unless every |x| <= bound over the concatenation of
 * parts[0..nparts) (NaN fails) and the base quaternion parts[0][3:7] (q, at least 7 entries,
 * x y z w) has |q|^2 within 1e-3 of 1; then SA_INPUT_IMPLAUSIBLE when the base orientation puts
 * a contact at or above the centre of gravity: contacts (k, 3) holds each contact's offset from
 * the centre of gravity in the base frame at the robot's reference pose [m], and the check is
 * max_i (R(q) c_i)_z >= 0 (a swapped quaternion order, a capsized base). bounds has the total
 * length. */
enum { SA_INPUT_OK = 0, SA_INPUT_INVALID = 1, SA_INPUT_IMPLAUSIBLE = 2 };
int sa_tick_input_check(sa_cvec bounds, const sa_cvec *parts, int nparts, sa_cmat contacts);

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

/* The residual without the joint stops' reaction: out_i = 0 where q_i < near_lower_i and
 * r_i > 0 or q_i > near_upper_i and r_i < 0, else r_i (NaN compares false). Returns how many
 * entries were zeroed; out is written only when that is not 0. */
long sa_joint_stop_filter(sa_cvec q, sa_cvec near_lower, sa_cvec near_upper, sa_cvec r,
                          sa_vec out);

#endif
