/*
 * The arm tick's rigid-body terms from a description of a Pinocchio model read once: the
 * end-effector point and Jacobian, the centre of gravity and the arm's gravity torques of the
 * whole robot [0041], [0045], and the arm rows and columns of the joint-space inertia M(q) and
 * n(q, dq) = C dq + g on the arm's branch for the momentum observer [0046]-[0050].
 *
 * Pinocchio's conventions throughout: a joint's frame is its parent's frame times the joint's
 * placement times the joint's motion at q; motions are [linear; angular], forces
 * [force; moment], both in the joint's own frame about its origin. The root is a free-flyer
 * (q: position [m], quaternion x y z w; dq: linear [m/s] and angular [rad/s] velocity in the
 * base frame); every other joint is a revolute one (about x, y, z or a unit axis of its frame).
 * References: pin.computeFrameJacobian (LOCAL_WORLD_ALIGNED), pin.centerOfMass,
 * pin.computeGeneralizedGravity, pin.crba, pin.nonLinearEffects.
 */
#ifndef STEADYARM_RIGID_BODY_H
#define STEADYARM_RIGID_BODY_H

#include <stddef.h>

#include "view.h"

enum { SA_RB_FREE_FLYER = 0, SA_RB_RX = 1, SA_RB_RY = 2, SA_RB_RZ = 3, SA_RB_REVOLUTE = 4 };

/* Per joint, the description's numbers: placement in the parent joint's frame R (9, row-major)
 * and p (3) [m], the revolute axis in the joint frame (3; read for SA_RB_REVOLUTE only), the
 * body's mass [kg], centre of mass in the joint frame (3) [m] and rotational inertia about the
 * centre of mass, joint axes (xx, xy, xz, yy, yz, zz) [kg m^2]. */
#define SA_RB_VALUES 25

typedef struct {
    int parent, kind, iq, iv;
    int arm;     /* position among the arm joints, or -1 */
    int carried; /* an arm joint or a joint an arm joint carries */
    int to_ee;   /* on the chain from the root to the end-effector frame's joint */
    int needed;  /* carried, or on the chain from the root to a carried joint */
    int plain;   /* the placement's rotation is the identity */
    double R[9], p[3], axis[3];
    double mass, lever[3], Ic[6];
    double h[3], Io[6]; /* mass lever [kg m], inertia about the joint's origin [kg m^2] */
} sa_rb_joint;

/* Per joint, one tick's numbers. */
typedef struct {
    double liR[9], lip[3]; /* the placement in the parent's frame at q */
    double oR[9], op[3];   /* the placement in the world */
    double v[6], a[6], f[6];
    double m, h[3], Io[6]; /* subtree sums: mass, first moment, (composite) inertia */
} sa_rb_state;

typedef struct {
    int nj, nq, nv, n_arm; /* joints counting the universe (joint 0, never read) */
    int ee_joint;          /* the end-effector frame's joint; 0: none */
    int all_needed;        /* every joint is needed (the model is an arm's branch) */
    double ee_R[9], ee_p[3];
    double gravity[3]; /* world [m/s^2]; the angular part is 0 */
    int *arm_joint;    /* (n_arm,) joint ids, in the order of the outputs' arm columns */
    sa_rb_joint *joint; /* (nj,) */
    double *armature;   /* (nv,) [kg m^2] */
    sa_rb_state *work;  /* (nj,) scratch */
} sa_rb_model;

/* Completes a model whose nj, n_arm, ee_joint, ee_R/ee_p, gravity, arm_joint, armature and,
 * per joint, parent, kind, iq, iv, R, p, axis, mass, lever and Ic are set: derives nq, nv and the
 * rest. Returns NULL, or what is wrong with the description (nothing is then usable). */
const char *sa_rb_setup(sa_rb_model *m);

/* The whole robot's arm terms at q (nq,): ee (3,) the end-effector frame's origin, world [m];
 * com (3,) the centre of gravity, world [m]; J (6, n_arm) the frame's Jacobian, world axes
 * about its origin, rows linear [m/rad] then angular [-], arm columns; g (n_arm,) the arm's
 * gravity torques [N m]; R (3, 3) the frame's orientation, world from frame [-]. Needs an
 * end-effector frame. */
void sa_rb_arm_terms(sa_rb_model *m, sa_cvec q, sa_vec ee, sa_vec com, sa_mat J, sa_vec g,
                     sa_mat R);

/* At (q (nq,), dq (nv,)): the arm rows and columns of M (nv, nv) [kg m^2, kg m, kg], armature
 * on the diagonal, both triangles (0 where an arm joint and a joint do not couple), and the
 * rows and columns of the joints the arm carries; every other entry left as it was. n (nv,)
 * = C dq + g [N, N m]: every entry when every joint is needed (the model is an arm's branch),
 * else the entries of the joints the arm carries, the others left as they were (the joints
 * that carry no arm joint are skipped: they enter neither). */
void sa_rb_arm_dynamics(sa_rb_model *m, sa_cvec q, sa_cvec dq, sa_mat M, sa_vec n);

#endif
