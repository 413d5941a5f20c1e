/*
 * The joint-torque-limit model's rows at the arm's current pose [0041], and the task limit on
 * them: the task adjuster's fine step, g + s (request - g) cut at the model and the actuator
 * limits [0056]-[0057]. References: TorqueRows.update and TorqueRows.task_limit.
 *
 * The base set's rows H w <= h (about the reference point, [0038]) become rows on the arm
 * torques through the end-effector wrench w = S(p_e - o) N tau, N = (J^T)^-1, plus the weight.
 * Six arm joints exactly (J square).
 */
#ifndef STEADYARM_TORQUE_ROWS_H
#define STEADYARM_TORQUE_ROWS_H

#include "view.h"

/* The pose: J (6, 6) end-effector point Jacobian (arm columns, world axes), ee_point, com,
 * reference, mg (3,) and g (6,) = g(q) on the arm joints. */
typedef struct {
    sa_cmat J;
    sa_cvec ee, com, ref, mg, g;
} sa_pose;

/* The pose-dependent part of the rows, shared by both kernels. */
typedef struct {
    double SN[36]; /* S(p_e - o) N, (6, 6) row-major */
    double wg[6];  /* gravity wrench about the reference [N, N m] */
} sa_pose_map;

/* Returns 1, or 0 when J^T is singular or its inverse exceeds 1e6 (the NumPy path's
 * pseudo-inverse takes over there). */
int sa_pose_map_at(const sa_pose *pose, sa_pose_map *map);

/* N = (J^T)^-1 itself into N (6, 6): map->SN with S(p_e - o) undone on its moment rows. */
void sa_pose_map_N(const sa_pose *pose, const sa_pose_map *map, sa_mat N);

/* The base set's rows: H w <= h + sign * (H w_g), scaled by fraction about g. torque_rows reads
 * H (m, 6), h and sign (m,) with any strides; task_limit reads H^T instead, (6, m), and all
 * three C-contiguous (its pass over the rows vectorises). */
typedef struct {
    sa_cmat H;
    sa_cvec h, sign;
    double fraction;
} sa_base_rows;

typedef struct {
    double s, margin; /* tau = g + s d; margin = largest violation, unit-row form [N m] */
    int g_inside;
} sa_task_result;

/* The task limit, writing tau. scratch: 3 m doubles, overwritten. Returns 0 when
 * sa_pose_map_at does (tau untouched). */
int sa_task_limit(const sa_pose *pose, const sa_base_rows *rows, sa_cvec request,
                  sa_cvec limits, sa_vec tau, double *scratch, sa_task_result *res);

/* The model's base rows at this pose into the first m rows of A (unit rows) and of b, and N;
 * *g_margin = max(A g - b) over all of A's rows (> 0: g is outside; the rows of A past m are the
 * actuator rows, as given). Returns 0 (nothing written) when sa_pose_map_at does. */
int sa_torque_rows(const sa_pose *pose, const sa_base_rows *rows, sa_mat A, sa_vec b, sa_mat N,
                   double *g_margin);

#endif
