/*
 * The arm limiter's per-tick bookkeeping (see observer.h): input check [0045], momentum observer
 * [0046]-[0050], contact latches [0050], [0052]. References: ArmLimiter._input_ok,
 * MomentumObserver._reset/_update, ContactDetector.update.
 */
#include "observer.h"

#include <math.h>

static int input_finite(sa_cvec bounds, const sa_cvec *parts, int nparts)
{
    ptrdiff_t k = 0;
    for (int i = 0; i < nparts; i++) {
        for (ptrdiff_t j = 0; j < parts[i].n; j++, k++) {
            if (!(fabs(SA_AT(parts[i], j)) <= SA_AT(bounds, k))) { /* NaN fails too */
                return 0;
            }
        }
    }
    double n2 = 0.0;
    for (int j = 3; j < 7; j++) {
        const double x = SA_AT(parts[0], j);
        n2 += x * x;
    }
    return fabs(n2 - 1.0) < 1e-3;
}

int sa_tick_input_check(sa_cvec bounds, const sa_cvec *parts, int nparts, sa_cmat contacts)
{
    if (!input_finite(bounds, parts, nparts)) {
        return SA_INPUT_INVALID;
    }
    const double x = SA_AT(parts[0], 3), y = SA_AT(parts[0], 4), z = SA_AT(parts[0], 5),
                 w = SA_AT(parts[0], 6);
    /* the third row of R(q): the world height of a base-frame vector */
    const double r0 = 2.0 * (x * z - w * y), r1 = 2.0 * (y * z + w * x),
                 r2 = 1.0 - 2.0 * (x * x + y * y);
    for (ptrdiff_t i = 0; i < contacts.n0; i++) {
        const double h = r0 * SA_AT2(contacts, i, 0) + r1 * SA_AT2(contacts, i, 1) +
                         r2 * SA_AT2(contacts, i, 2);
        if (!(h < 0.0)) {
            return SA_INPUT_IMPLAUSIBLE;
        }
    }
    return SA_INPUT_OK;
}

void sa_momentum_store(const sa_momentum *sp)
{
    const sa_momentum s_ = *sp, *s = &s_; /* a local copy: its views stay in registers */
    const ptrdiff_t nv = s->dq.n;
    for (ptrdiff_t i = 0; i < s->n_arm; i++) {
        for (ptrdiff_t j = 0; j < nv; j++) {
            SA_AT2(s->M_prev, i, j) = sa_sym_at(&s->M, s->lo + i, j);
        }
        SA_AT(s->n_prev, i) = SA_AT(s->n, s->lo + i);
    }
    for (ptrdiff_t j = 0; j < nv; j++) {
        SA_AT(s->dq_prev, j) = SA_AT(s->dq, j);
    }
}

void sa_momentum_step(const sa_momentum *sp, sa_cvec tau, double dt, sa_cvec gain, sa_vec r)
{
    const sa_momentum s_ = *sp, *s = &s_; /* a local copy: its views stay in registers */
    const ptrdiff_t nv = s->dq.n;
    for (ptrdiff_t i = 0; i < s->n_arm; i++) {
        double acc = 0.0; /* (M + M_prev)(dq - dq_prev): the trapezoid of p's change */
        for (ptrdiff_t j = 0; j < nv; j++) {
            acc += (sa_sym_at(&s->M, s->lo + i, j) + SA_AT2(s->M_prev, i, j)) *
                   (SA_AT(s->dq, j) - SA_AT(s->dq_prev, j));
        }
        const double tau_ext =
            0.5 * acc / dt + 0.5 * (SA_AT(s->n, s->lo + i) + SA_AT(s->n_prev, i)) - SA_AT(tau, i);
        const double alpha = 1.0 - exp(-SA_AT(gain, i) * dt);
        SA_AT(r, i) += alpha * (tau_ext - SA_AT(r, i));
    }
    sa_momentum_store(sp);
}

long sa_latch_update(sa_cvec tau_fil, sa_cvec contact_on, sa_cvec contact_off,
                     const sa_cvec *collision, sa_bvec latched)
{
    long flags = 4;
    for (ptrdiff_t i = 0; i < tau_fil.n; i++) {
        const double x = SA_AT(tau_fil, i);
        const int finite = isfinite(x);
        const double mag = finite ? fabs(x) : INFINITY; /* non-finite: above every level */
        if (!finite) {
            flags &= ~4L;
        }
        /* hysteresis: a set latch holds down to contact_off, a clear one sets above contact_on */
        const unsigned char set = SA_AT(latched, i) ? (mag >= SA_AT(contact_off, i))
                                                    : (mag > SA_AT(contact_on, i));
        SA_AT(latched, i) = set;
        if (set) {
            flags |= 1;
        }
        if (collision != NULL && finite && mag > SA_AT(*collision, i)) {
            flags |= 2;
        }
    }
    return flags;
}

long sa_joint_stop_filter(sa_cvec q, sa_cvec near_lower, sa_cvec near_upper, sa_cvec r,
                          sa_vec out)
{
    long dropped = 0;
    for (ptrdiff_t i = 0; i < q.n; i++) {
        const double x = SA_AT(q, i), ri = SA_AT(r, i);
        dropped += (x < SA_AT(near_lower, i) && ri > 0.0) || (x > SA_AT(near_upper, i) && ri < 0.0);
    }
    if (dropped == 0) {
        return 0; /* the common tick: no joint near a stop, nothing to write */
    }
    for (ptrdiff_t i = 0; i < q.n; i++) {
        const double x = SA_AT(q, i), ri = SA_AT(r, i);
        const int stop = (x < SA_AT(near_lower, i) && ri > 0.0) || (x > SA_AT(near_upper, i) && ri < 0.0);
        SA_AT(out, i) = stop ? 0.0 : ri;
    }
    return dropped;
}
