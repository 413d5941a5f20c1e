/*
 * The arm tick's rigid-body terms (see rigid_body.h): forward kinematics, the centre of gravity
 * and the subtrees' gravity wrenches for the arm terms; the recursive Newton-Euler pass and the
 * composite inertias of the arm's subtrees for M and n, in the joints' own frames as Pinocchio
 * computes them. References: Robot.arm_terms, MomentumObserver._dynamics.
 */
#include "rigid_body.h"
#include "spatial.h"

#include <math.h>

/* row-major 3x3 matrices (3-vectors: spatial.h) */

SA_INLINE void mat_vec(const double *R, const double *x, double *out)
{
    for (int i = 0; i < 3; i++) {
        out[i] = R[3 * i] * x[0] + R[3 * i + 1] * x[1] + R[3 * i + 2] * x[2];
    }
}

SA_INLINE void mat_t_vec(const double *R, const double *x, double *out)
{
    for (int i = 0; i < 3; i++) {
        out[i] = R[i] * x[0] + R[3 + i] * x[1] + R[6 + i] * x[2];
    }
}

SA_INLINE void mat_mul(const double *A, const double *B, double *out)
{
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            out[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
        }
    }
}

/* Symmetric 3x3 as (xx, xy, xz, yy, yz, zz). */
SA_INLINE void sym_vec(const double *S, const double *x, double *out)
{
    out[0] = S[0] * x[0] + S[1] * x[1] + S[2] * x[2];
    out[1] = S[1] * x[0] + S[3] * x[1] + S[4] * x[2];
    out[2] = S[2] * x[0] + S[4] * x[1] + S[5] * x[2];
}

/* out += R S R^T (symmetric) */
SA_INLINE void sym_rotate_add(const double *R, const double *S, double *out)
{
    double RS[9]; /* R S */
    for (int i = 0; i < 3; i++) {
        sym_vec(S, &R[3 * i], &RS[3 * i]); /* row i of R S = (S R_i^T)^T, S symmetric */
    }
    static const int row[6] = {0, 0, 0, 1, 1, 2}, col[6] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; k++) {
        out[k] += sa_dot3(&RS[3 * row[k]], &R[3 * col[k]]);
    }
}

/* ---------------------------------------------------------------------------------------- */

/* out = A times the rotation by the angle (cos c, sin s) about axis a (0 x, 1 y, 2 z): column a
 * stays, columns b and d turn (a, b, d cyclic). */
SA_INLINE void turn(const double *A, int a, double c, double s, double *out)
{
    const int b = (a + 1) % 3, d = (a + 2) % 3;
    for (int i = 0; i < 3; i++) {
        out[3 * i + a] = A[3 * i + a];
        out[3 * i + b] = c * A[3 * i + b] + s * A[3 * i + d];
        out[3 * i + d] = c * A[3 * i + d] - s * A[3 * i + b];
    }
}

/* The joint's placement in its parent's frame at q: placement times the joint's motion. */
SA_INLINE void local_placement(const sa_rb_joint *jt, sa_cvec q, double *R, double *p)
{
    const double *P = jt->R;
    if (jt->kind == SA_RB_FREE_FLYER) {
        /* Eigen's Quaternion::toRotationMatrix, as Pinocchio's free-flyer */
        const double x = SA_AT(q, jt->iq + 3), y = SA_AT(q, jt->iq + 4),
                     z = SA_AT(q, jt->iq + 5), w = SA_AT(q, jt->iq + 6);
        const double tx = 2 * x, ty = 2 * y, tz = 2 * z;
        const double twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x,
                     txz = tz * x, tyy = ty * y, tyz = tz * y, tzz = tz * z;
        const double Q[9] = {1 - (tyy + tzz), txy - twz,       txz + twy,
                             txy + twz,       1 - (txx + tzz), tyz - twx,
                             txz - twy,       tyz + twx,       1 - (txx + tyy)};
        const double t[3] = {SA_AT(q, jt->iq), SA_AT(q, jt->iq + 1), SA_AT(q, jt->iq + 2)};
        mat_mul(P, Q, R);
        mat_vec(P, t, p);
        for (int i = 0; i < 3; i++) {
            p[i] += jt->p[i];
        }
        return;
    }
    const double angle = SA_AT(q, jt->iq), c = cos(angle), s = sin(angle);
    p[0] = jt->p[0];
    p[1] = jt->p[1];
    p[2] = jt->p[2];
    if (jt->kind == SA_RB_REVOLUTE) { /* Rodrigues' formula, as Pinocchio's */
        const double *u = jt->axis;
        const double c1[3] = {(1 - c) * u[0], (1 - c) * u[1], (1 - c) * u[2]};
        const double Q[9] = {
            c1[0] * u[0] + c,        c1[0] * u[1] - s * u[2], c1[0] * u[2] + s * u[1],
            c1[1] * u[0] + s * u[2], c1[1] * u[1] + c,        c1[1] * u[2] - s * u[0],
            c1[2] * u[0] - s * u[1], c1[2] * u[1] + s * u[0], c1[2] * u[2] + c,
        };
        mat_mul(P, Q, R);
        return;
    }
    turn(P, jt->kind - SA_RB_RX, c, s, R);
}

/* A motion of the parent's frame in the child's: w' = R^T w, v' = R^T (v - p x w). */
SA_INLINE void motion_to_child(const double *R, const double *p, const double *m, double *out)
{
    double pw[3], d[3];
    sa_cross3(p, &m[3], pw);
    for (int i = 0; i < 3; i++) {
        d[i] = m[i] - pw[i];
    }
    mat_t_vec(R, d, out);
    mat_t_vec(R, &m[3], &out[3]);
}

/* out += the child's force in the parent's frame: f' = R f, n' = R n + p x f'. */
SA_INLINE void force_to_parent_add(const double *R, const double *p, const double *f,
                                    double *out)
{
    double fp[3], np[3], pf[3];
    mat_vec(R, f, fp);
    mat_vec(R, &f[3], np);
    sa_cross3(p, fp, pf);
    for (int i = 0; i < 3; i++) {
        out[i] += fp[i];
        out[3 + i] += np[i] + pf[i];
    }
}

/* (m, h, Io) times the motion (v, w): [m v - h x w; Io w + h x v]. */
SA_INLINE void inertia_motion(double m, const double *h, const double *Io, const double *x,
                           double *out)
{
    double hw[3], hv[3], Iw[3];
    sa_cross3(h, &x[3], hw);
    sa_cross3(h, x, hv);
    sym_vec(Io, &x[3], Iw);
    for (int i = 0; i < 3; i++) {
        out[i] = m * x[i] - hw[i];
        out[3 + i] = Iw[i] + hv[i];
    }
}

/* ---------------------------------------------------------------------------------------- */

const char *sa_rb_setup(sa_rb_model *m)
{
    if (m->nj < 2) {
        return "the model has no joint";
    }
    int nq = 0, nv = 0;
    for (int j = 1; j < m->nj; j++) {
        sa_rb_joint *jt = &m->joint[j];
        if (jt->kind < SA_RB_FREE_FLYER || jt->kind > SA_RB_REVOLUTE) {
            return "a joint's kind is not one of free-flyer, RX, RY, RZ, revolute";
        }
        if ((j == 1) != (jt->kind == SA_RB_FREE_FLYER) || (j == 1) != (jt->parent == 0)) {
            return "joint 1 must be the one free-flyer and the one root";
        }
        if (jt->parent < 0 || jt->parent >= j) {
            return "a joint's parent must come before it";
        }
        const int jq = jt->kind == SA_RB_FREE_FLYER ? 7 : 1, jv = jq == 7 ? 6 : 1;
        if (jt->iq != nq || jt->iv != nv) {
            return "the joints' configuration and velocity indices must follow joint order";
        }
        nq += jq;
        nv += jv;
        if (jt->kind != SA_RB_REVOLUTE) {
            for (int i = 0; i < 3; i++) {
                jt->axis[i] = jt->kind - SA_RB_RX == i ? 1.0 : 0.0;
            }
        }
        /* h = m c, Io = Ic + m (|c|^2 1 - c c^T) */
        const double *c = jt->lever, mass = jt->mass, c2 = sa_dot3(c, c);
        static const int row[6] = {0, 0, 0, 1, 1, 2}, col[6] = {0, 1, 2, 1, 2, 2};
        for (int k = 0; k < 6; k++) {
            jt->Io[k] = jt->Ic[k] + mass * ((row[k] == col[k] ? c2 : 0.0) - c[row[k]] * c[col[k]]);
        }
        for (int i = 0; i < 3; i++) {
            jt->h[i] = mass * c[i];
        }
        jt->arm = -1;
        jt->carried = 0;
        jt->to_ee = 0;
        jt->needed = 0;
        jt->plain = 1;
        for (int i = 0; i < 9; i++) {
            jt->plain &= jt->R[i] == (i % 4 == 0 ? 1.0 : 0.0);
        }
    }
    m->nq = nq;
    m->nv = nv;
    for (int k = 0; k < m->n_arm; k++) {
        const int j = m->arm_joint[k];
        if (j < 2 || j >= m->nj) {
            return "an arm joint must be a revolute joint of the model";
        }
        if (m->joint[j].arm >= 0) {
            return "an arm joint is given twice";
        }
        m->joint[j].arm = k;
    }
    for (int j = 2; j < m->nj; j++) { /* parents first: a joint is carried with its parent */
        sa_rb_joint *jt = &m->joint[j];
        jt->carried = jt->arm >= 0 || m->joint[jt->parent].carried;
    }
    m->all_needed = 1;
    for (int j = m->nj - 1; j > 0; j--) { /* children first: a joint is needed for its child */
        sa_rb_joint *jt = &m->joint[j];
        jt->needed |= jt->carried;
        if (jt->needed && jt->parent > 0) {
            m->joint[jt->parent].needed = 1;
        }
        m->all_needed &= jt->needed;
    }
    if (m->ee_joint < 0 || m->ee_joint >= m->nj) {
        return "the end-effector frame's joint is not a joint of the model";
    }
    for (int j = m->ee_joint; j > 0; j = m->joint[j].parent) {
        m->joint[j].to_ee = 1;
    }
    return NULL;
}

/* ---------------------------------------------------------------------------------------- */

void sa_rb_arm_terms(sa_rb_model *m, sa_cvec q, sa_vec ee, sa_vec com, sa_mat J, sa_vec g,
                     sa_mat R)
{
    const int nj = m->nj;
    sa_rb_state *w = m->work;
    for (int j = 1; j < nj; j++) {
        const sa_rb_joint *jt = &m->joint[j];
        sa_rb_state *s = &w[j];
        double x[3];
        if (jt->parent == 0) {
            local_placement(jt, q, s->oR, s->op);
        } else {
            const sa_rb_state *sp = &w[jt->parent];
            if (jt->kind == SA_RB_REVOLUTE) {
                local_placement(jt, q, s->liR, s->lip);
                mat_mul(sp->oR, s->liR, s->oR);
            } else { /* oR = (oR_parent P) R_axis: the axis rotation turns two columns */
                const double angle = SA_AT(q, jt->iq), c = cos(angle), sn = sin(angle);
                double A[9];
                if (!jt->plain) {
                    mat_mul(sp->oR, jt->R, A);
                }
                turn(jt->plain ? sp->oR : A, jt->kind - SA_RB_RX, c, sn, s->oR);
            }
            mat_vec(sp->oR, jt->p, s->op);
            for (int i = 0; i < 3; i++) {
                s->op[i] += sp->op[i];
            }
        }
        /* the body's mass and first moment about the world origin */
        mat_vec(s->oR, jt->lever, x);
        s->m = jt->mass;
        for (int i = 0; i < 3; i++) {
            s->h[i] = jt->mass * (x[i] + s->op[i]);
        }
    }
    double mass = 0.0, first[3] = {0.0, 0.0, 0.0};
    for (int j = nj - 1; j > 0; j--) { /* subtree sums, children first */
        const sa_rb_state *s = &w[j];
        const int parent = m->joint[j].parent;
        double *mp = parent > 0 ? &w[parent].m : &mass, *hp = parent > 0 ? w[parent].h : first;
        *mp += s->m;
        for (int i = 0; i < 3; i++) {
            hp[i] += s->h[i];
        }
    }
    for (int i = 0; i < 3; i++) {
        SA_AT(com, i) = first[i] / mass;
    }
    const sa_rb_state *se = &w[m->ee_joint];
    double pe[3];
    mat_vec(se->oR, m->ee_p, pe);
    for (int i = 0; i < 3; i++) {
        pe[i] += se->op[i];
        SA_AT(ee, i) = pe[i];
    }
    double Re[9];
    mat_mul(se->oR, m->ee_R, Re);
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            SA_AT2(R, i, j) = Re[3 * i + j];
        }
    }
    const double up[3] = {-m->gravity[0], -m->gravity[1], -m->gravity[2]};
    for (int k = 0; k < m->n_arm; k++) {
        const int j = m->arm_joint[k];
        const sa_rb_joint *jt = &m->joint[j];
        const sa_rb_state *s = &w[j];
        double axis[3], r[3], lin[3], moment[3];
        mat_vec(s->oR, jt->axis, axis);
        /* g: the axis' share of the moment about the joint of the subtree's weight held up */
        for (int i = 0; i < 3; i++) {
            r[i] = s->h[i] - s->m * s->op[i];
        }
        sa_cross3(r, up, moment);
        SA_AT(g, k) = sa_dot3(axis, moment);
        if (!jt->to_ee) {
            for (int i = 0; i < 6; i++) {
                SA_AT2(J, i, k) = 0.0;
            }
            continue;
        }
        for (int i = 0; i < 3; i++) {
            r[i] = pe[i] - s->op[i];
        }
        sa_cross3(axis, r, lin);
        for (int i = 0; i < 3; i++) {
            SA_AT2(J, i, k) = lin[i];
            SA_AT2(J, 3 + i, k) = axis[i];
        }
    }
}

/* ---------------------------------------------------------------------------------------- */

/* The composite inertia (m, h, Io) of a child, in its parent's frame, added to out (the
 * parallel axis theorem about the parent's origin: x' = R x + p). */
SA_INLINE void composite_to_parent_add(const double *R, const double *p, const sa_rb_state *c,
                                    sa_rb_state *out)
{
    double hr[3];
    mat_vec(R, c->h, hr);
    sym_rotate_add(R, c->Io, out->Io);
    const double hp = sa_dot3(hr, p), pp = sa_dot3(p, p);
    static const int row[6] = {0, 0, 0, 1, 1, 2}, col[6] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; k++) {
        const int a = row[k], b = col[k];
        out->Io[k] += (a == b ? c->m * pp + 2.0 * hp : 0.0) - c->m * p[a] * p[b] -
                      hr[a] * p[b] - p[a] * hr[b];
    }
    for (int i = 0; i < 3; i++) {
        out->h[i] += hr[i] + c->m * p[i];
    }
    out->m += c->m;
}

void sa_rb_arm_dynamics(sa_rb_model *m, sa_cvec q, sa_cvec dq, sa_mat M, sa_vec n)
{
    const int nj = m->nj;
    sa_rb_state *w = m->work;
    static const double zero[6] = {0, 0, 0, 0, 0, 0};
    const double up[6] = {-m->gravity[0], -m->gravity[1], -m->gravity[2], 0, 0, 0};
    /* RNEA with zero joint accelerations, the base accelerating against gravity */
    for (int j = 1; j < nj; j++) {
        const sa_rb_joint *jt = &m->joint[j];
        sa_rb_state *s = &w[j];
        if (!jt->needed) {
            continue;
        }
        const int parent = jt->parent;
        local_placement(jt, q, s->liR, s->lip);
        motion_to_child(s->liR, s->lip, parent > 0 ? w[parent].v : zero, s->v);
        motion_to_child(s->liR, s->lip, parent > 0 ? w[parent].a : up, s->a);
        double sd[6] = {0, 0, 0, 0, 0, 0}; /* S dq_j */
        if (jt->kind == SA_RB_FREE_FLYER) {
            for (int i = 0; i < 6; i++) {
                sd[i] = SA_AT(dq, jt->iv + i);
            }
        } else {
            const double rate = SA_AT(dq, jt->iv);
            for (int i = 0; i < 3; i++) {
                sd[3 + i] = jt->axis[i] * rate;
            }
        }
        for (int i = 0; i < 6; i++) {
            s->v[i] += sd[i];
        }
        /* a += v x S dq: [w x v_s + v x w_s; w x w_s] */
        double t0[3], t1[3], t2[3];
        sa_cross3(&s->v[3], sd, t0);
        sa_cross3(s->v, &sd[3], t1);
        sa_cross3(&s->v[3], &sd[3], t2);
        for (int i = 0; i < 3; i++) {
            s->a[i] += t0[i] + t1[i];
            s->a[3 + i] += t2[i];
        }
        /* f = I a + v x* I v: [w x f_I; w x n_I + v x f_I] */
        double Iv[6];
        inertia_motion(jt->mass, jt->h, jt->Io, s->a, s->f);
        inertia_motion(jt->mass, jt->h, jt->Io, s->v, Iv);
        sa_cross3(&s->v[3], Iv, t0);
        sa_cross3(&s->v[3], &Iv[3], t1);
        sa_cross3(s->v, Iv, t2);
        for (int i = 0; i < 3; i++) {
            s->f[i] += t0[i];
            s->f[3 + i] += t1[i] + t2[i];
        }
    }
    for (int j = nj - 1; j > 0; j--) {
        const sa_rb_joint *jt = &m->joint[j];
        const sa_rb_state *s = &w[j];
        if (!jt->needed) {
            continue;
        }
        if (jt->carried || m->all_needed) { /* else f misses the skipped subtrees */
            if (jt->kind == SA_RB_FREE_FLYER) {
                for (int i = 0; i < 6; i++) {
                    SA_AT(n, jt->iv + i) = s->f[i];
                }
            } else {
                SA_AT(n, jt->iv) = sa_dot3(jt->axis, &s->f[3]);
            }
        }
        if (jt->parent > 0) {
            force_to_parent_add(s->liR, s->lip, s->f, w[jt->parent].f);
        }
    }
    /* M: the arm rows and columns, from the composite inertias of the carried joints */
    for (int k = 0; k < m->n_arm; k++) {
        const ptrdiff_t a = m->joint[m->arm_joint[k]].iv;
        for (ptrdiff_t i = 0; i < m->nv; i++) {
            SA_AT2(M, a, i) = 0.0;
            SA_AT2(M, i, a) = 0.0;
        }
    }
    for (int j = 1; j < nj; j++) {
        const sa_rb_joint *jt = &m->joint[j];
        if (jt->carried) {
            sa_rb_state *s = &w[j];
            s->m = jt->mass;
            for (int i = 0; i < 3; i++) {
                s->h[i] = jt->h[i];
            }
            for (int i = 0; i < 6; i++) {
                s->Io[i] = jt->Io[i];
            }
        }
    }
    for (int j = nj - 1; j > 0; j--) {
        const sa_rb_joint *jt = &m->joint[j];
        if (!jt->carried) {
            continue;
        }
        sa_rb_state *s = &w[j];
        const ptrdiff_t col = jt->iv;
        /* F = Ic_j S_j: [-h x u; Io u], walked up to the root through the joint's ancestors */
        double F[6], u[3];
        for (int i = 0; i < 3; i++) {
            u[i] = jt->axis[i];
        }
        sa_cross3(u, s->h, F);
        sym_vec(s->Io, u, &F[3]);
        SA_AT2(M, col, col) = sa_dot3(u, &F[3]) + m->armature[col];
        for (int k = j; m->joint[k].parent > 0; k = m->joint[k].parent) {
            double G[6] = {0, 0, 0, 0, 0, 0};
            force_to_parent_add(w[k].liR, w[k].lip, F, G);
            for (int i = 0; i < 6; i++) {
                F[i] = G[i];
            }
            const sa_rb_joint *jp = &m->joint[m->joint[k].parent];
            if (jp->kind == SA_RB_FREE_FLYER) {
                for (int i = 0; i < 6; i++) {
                    SA_AT2(M, jp->iv + i, col) = F[i];
                    SA_AT2(M, col, jp->iv + i) = F[i];
                }
            } else {
                const double x = sa_dot3(jp->axis, &F[3]);
                SA_AT2(M, jp->iv, col) = x;
                SA_AT2(M, col, jp->iv) = x;
            }
        }
        if (m->joint[jt->parent].carried) {
            composite_to_parent_add(s->liR, s->lip, s, &w[jt->parent]);
        }
    }
}
