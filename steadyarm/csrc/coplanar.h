/*
 * The exact facets of the contact wrench set of up to 4 point contacts on one plane, by direct
 * enumeration (no hull): the base stabilizer's cold build of a new stance ([0035]-[0044]), at
 * the base rate, not the 1 kHz path. steadyarm/stabilizer/coplanar_points.py is the NumPy
 * reference (its module docstring derives the candidates); this is the same arithmetic in one
 * call: the candidates (tipping lines, two tie planes with three tight feet, one tie plane's
 * arcs with four tight feet), each moved to world axes and normalised, deduplicated on its
 * entries rounded to 8 decimals (the first of equal ones kept, in the reference's order), kept
 * when in the polar cone of the generators (a.g <= 1e-9 for every g) and when its face has rank
 * 5 (second smallest eigenvalue of the face rows' 6 x 6 Gram above 1e-9 times the largest).
 */
#ifndef STEADYARM_COPLANAR_H
#define STEADYARM_COPLANAR_H

#include <stddef.h>

#include "view.h"

#define SA_COPLANAR_MAX_FEET 4
#define SA_COPLANAR_MAX_SIDES 64 /* the scratch grows as sides^2 (44 MB at 64) */

/* The most candidates (so the most facets) n feet (1..4) of `sides` edges can give. */
ptrdiff_t sa_coplanar_max_rows(int n, int sides);

/* Doubles of scratch sa_coplanar_facets needs for n feet of `sides` edges (suitably aligned for
 * doubles and 32-bit integers, as from malloc). */
size_t sa_coplanar_work(int n, int sides);

/* Unit facet normals (world axes) of the set of n coplanar point feet, written as contiguous
 * rows of 6 into out (sa_coplanar_max_rows(n, sides) rows of room).
 *
 * R (3, 3): rotation world -> plane frame (rows t1, t2, plane normal); points (n, 3): the feet
 * [m], world axes, all at one height along R's last row; friction (n,): each foot's coefficient
 * [-], > 0; G (n sides, 6): the generators [v; p x v] of each foot's pyramid edges, foot-major,
 * edge j of foot i at angle 2 pi j / sides from its first edge (world axes; the first edges'
 * directions give the pyramids' orientations). 3 <= sides <= SA_COPLANAR_MAX_SIDES;
 * 1 <= n <= 4.
 *
 * Returns the number of facets, or -1 when an eigenvalue iteration did not converge (the
 * caller then runs the reference). */
ptrdiff_t sa_coplanar_facets(int n, int sides, sa_cmat R, sa_cmat points, sa_cvec friction,
                             sa_cmat G, double *work, double *out);

#endif
