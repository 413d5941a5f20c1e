/*
 * The model's rows at the current pose [0041] and the task limit on them [0056]-[0057] (see
 * torque_rows.h). References: TorqueRows.update, TorqueRows.task_limit.
 */
#include "torque_rows.h"

#include <math.h>

#include "linalg.h"
#include "ray.h"
#include "spatial.h"

int sa_pose_map_at(const sa_pose *pose, sa_pose_map *map)
{
    double T[36], N[36];
    for (int i = 0; i < 6; i++) { /* T = J^T */
        for (int j = 0; j < 6; j++) {
            T[i * 6 + j] = SA_AT2(pose->J, j, i);
        }
    }
    if (sa_invert(T, 6, N) < 0) {
        return 0;
    }
    double big = 0.0;
    for (int k = 0; k < 36; k++) {
        big = fmax(big, fabs(N[k]));
    }
    if (!(big < 1e6)) { /* near a singularity the rows would be noise: NumPy's pinv instead */
        return 0;
    }
    double r[3], c[3], mg[3];
    for (int k = 0; k < 3; k++) {
        r[k] = SA_AT(pose->ee, k) - SA_AT(pose->ref, k);
        c[k] = SA_AT(pose->com, k) - SA_AT(pose->ref, k);
        mg[k] = SA_AT(pose->mg, k);
    }
    for (int j = 0; j < 6; j++) { /* S(r) on each column of N */
        sa_shift_wrench(r, N + j, 6, map->SN + j, 6);
    }
    sa_gravity_wrench(c, mg, map->wg);
    return 1;
}

/* ---------------------------------------------------------------------------------------- */

/* Per row of the model: its value along d (ad), its slack at g and its squared norm
 * |H_i S N|^2. The loop runs over the rows of H^T's six columns, independent iterations that
 * the compiler vectorises; built twice, for AVX2 with FMA and for any x86-64, the loader picks
 * the one this CPU runs (GCC function multiversioning). -std=c99 keeps a * b + c unfused
 * (-ffp-contract=off), so both clones round alike: same results on every CPU. */
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("arch=haswell", "default")))
#endif
static void task_rows(const double *Ht, const double *hoff, const double *sign, ptrdiff_t m,
                      const double *SN, const double *u, const double *wg, double fraction,
                      double *restrict ad, double *restrict slack, double *restrict norm)
{
    const double *restrict H0 = Ht, *restrict H1 = Ht + m, *restrict H2 = Ht + 2 * m,
                           *restrict H3 = Ht + 3 * m, *restrict H4 = Ht + 4 * m,
                           *restrict H5 = Ht + 5 * m;
    for (ptrdiff_t i = 0; i < m; i++) {
        const double x0 = H0[i], x1 = H1[i], x2 = H2[i], x3 = H3[i], x4 = H4[i], x5 = H5[i];
        double nn = 0.0;
        for (int j = 0; j < 6; j++) {
            const double c = x0 * SN[j] + x1 * SN[6 + j] + x2 * SN[12 + j] + x3 * SN[18 + j] +
                             x4 * SN[24 + j] + x5 * SN[30 + j];
            nn += c * c;
        }
        ad[i] = x0 * u[0] + x1 * u[1] + x2 * u[2] + x3 * u[3] + x4 * u[4] + x5 * u[5];
        const double pg =
            x0 * wg[0] + x1 * wg[1] + x2 * wg[2] + x3 * wg[3] + x4 * wg[4] + x5 * wg[5];
        slack[i] = fraction * (hoff[i] + sign[i] * pg);
        norm[i] = nn;
    }
}

/* The ray test over the model rows and the actuator box |tau_j| <= lim_j, unclamped; whether g
 * itself is inside both goes to *g_inside. */
static double task_ray(const double *ad, const double *slack, ptrdiff_t m, const sa_pose *pose,
                       const double *d, sa_cvec limits, int *g_inside)
{
    double best = INFINITY, min_slack = INFINITY;
    for (ptrdiff_t i = 0; i < m; i++) {
        const double sl = slack[i];
        min_slack = sl < min_slack ? sl : min_slack;
        best = sa_ray_step(ad[i], sl, best);
    }
    *g_inside = min_slack >= 0.0;
    for (int j = 0; j < 6; j++) { /* the box as rows +-e_j <= lim_j */
        const double lim = SA_AT(limits, j), g = SA_AT(pose->g, j);
        if (!(fabs(g) <= lim)) {
            *g_inside = 0;
        }
        best = sa_ray_step(d[j], lim - g, best);
        best = sa_ray_step(-d[j], lim + g, best);
    }
    return best;
}

/* Writes tau = g + s d; returns the largest violation, actuator rows and unit model rows. */
static double task_margin(const double *ad, const double *slack, const double *norm,
                          ptrdiff_t m, const sa_pose *pose, const double *d, double s,
                          sa_cvec limits, sa_vec tau)
{
    double margin = -INFINITY;
    for (int j = 0; j < 6; j++) {
        const double t = SA_AT(pose->g, j) + s * d[j];
        SA_AT(tau, j) = t;
        margin = fmax(margin, fabs(t) - SA_AT(limits, j));
    }
    for (ptrdiff_t i = 0; i < m; i++) {
        const double q = norm[i]; /* |row| floored at 1e-12, as the reference */
        const double v = (s * ad[i] - slack[i]) / (q > 1e-24 ? sqrt(q) : 1e-12);
        margin = v > margin ? v : margin;
    }
    return margin;
}

int sa_task_limit(const sa_pose *pose, const sa_base_rows *rows, sa_cvec request,
                  sa_cvec limits, sa_vec tau, double *scratch, sa_task_result *res)
{
    sa_pose_map map;
    if (!sa_pose_map_at(pose, &map)) {
        return 0;
    }
    double d[6], u[6]; /* the request's direction from g, and the wrench along it */
    for (int j = 0; j < 6; j++) {
        d[j] = SA_AT(request, j) - SA_AT(pose->g, j);
    }
    for (int i = 0; i < 6; i++) {
        double s = 0.0;
        for (int j = 0; j < 6; j++) {
            s += map.SN[i * 6 + j] * d[j];
        }
        u[i] = s;
    }
    const ptrdiff_t m = rows->H.n1;
    double *ad = scratch, *slack = scratch + m, *norm = scratch + 2 * m;
    task_rows(rows->H.p, rows->h.p, rows->sign.p, m, map.SN, u, map.wg, rows->fraction, ad,
              slack, norm);
    const double s = sa_ray_clamp(task_ray(ad, slack, m, pose, d, limits, &res->g_inside), 1.0);
    res->s = s;
    res->margin = task_margin(ad, slack, norm, m, pose, d, s, limits, tau);
    return 1;
}

/* ---------------------------------------------------------------------------------------- */

/* Base row i as a unit row of A and b at this pose; returns its (A g - b)_i. */
static double unit_model_row(const sa_base_rows *rows, ptrdiff_t i, const sa_pose_map *map,
                             sa_cvec g, sa_mat A, sa_vec b)
{
    double row[6], pg = 0.0, ag = 0.0, nn = 0.0;
    for (int j = 0; j < 6; j++) {
        double s = 0.0;
        for (int k = 0; k < 6; k++) {
            s += SA_AT2(rows->H, i, k) * map->SN[k * 6 + j];
        }
        row[j] = s;
        nn += s * s;
        ag += s * SA_AT(g, j);
    }
    for (int k = 0; k < 6; k++) {
        pg += SA_AT2(rows->H, i, k) * map->wg[k];
    }
    const double norm = sqrt(nn);
    const double inv = norm < 1e-12 ? 1.0 : 1.0 / norm; /* a zero row stays zero */
    for (int j = 0; j < 6; j++) {
        SA_AT2(A, i, j) = row[j] * inv;
    }
    const double slack = rows->fraction * (SA_AT(rows->h, i) + SA_AT(rows->sign, i) * pg);
    SA_AT(b, i) = (ag + slack) * inv; /* the slack is measured about g: b = A g + slack */
    return -slack * inv;
}

int sa_torque_rows(const sa_pose *pose, const sa_base_rows *rows, sa_mat A, sa_vec b, sa_mat N,
                   double *g_margin)
{
    sa_pose_map map;
    if (!sa_pose_map_at(pose, &map)) {
        return 0;
    }
    double gm = -INFINITY;
    const ptrdiff_t m = rows->H.n0;
    for (ptrdiff_t i = 0; i < m; i++) {
        gm = fmax(gm, unit_model_row(rows, i, &map, pose->g, A, b));
    }
    for (ptrdiff_t i = m; i < A.n0; i++) { /* the actuator rows, as given */
        double v = -SA_AT(b, i);
        for (int j = 0; j < 6; j++) {
            v += SA_AT2(A, i, j) * SA_AT(pose->g, j);
        }
        gm = fmax(gm, v);
    }
    sa_pose_map_N(pose, &map, N);
    *g_margin = gm;
    return 1;
}

void sa_pose_map_N(const sa_pose *pose, const sa_pose_map *map, sa_mat N)
{
    double r[3];
    for (int k = 0; k < 3; k++) {
        r[k] = SA_AT(pose->ee, k) - SA_AT(pose->ref, k);
    }
    for (int j = 0; j < 6; j++) {
        sa_unshift_wrench(r, map->SN + j, 6, N.p + j * N.s1, N.s0);
    }
}
