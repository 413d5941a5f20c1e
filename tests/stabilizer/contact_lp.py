"""Independent second formulation: LPs with each contact point's force as variables.

The friction pyramid is written by its faces (H-representation) about each contact's own
normal, and the minimum normal force as one row per contact (summed over a sole's corners), so
nothing here shares the generator construction of the model.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import linprog

from steadyarm.stabilizer.contact_surfaces import ContactSurface, tangent_basis


def _problem(
    contacts: list[ContactSurface], sides: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Rows A_ub f <= b_ub of every contact, and the map f -> wrench (6, 3m)."""
    blocks, rhs, maps = [], [], []
    n_var = sum(len(c.contact_points()) for c in contacts) * 3
    col = 0
    mid = 2.0 * np.pi * (np.arange(sides) + 0.5) / sides
    for c in contacts:
        t1, t2 = tangent_basis(c.normal, c.tangent())
        apothem = c.friction * np.cos(np.pi / sides)
        # faces: (cos(mid) t1 + sin(mid) t2) . f - apothem n . f <= 0
        faces = np.cos(mid)[:, None] * t1 + np.sin(mid)[:, None] * t2 - apothem * c.normal
        n_cols = []
        for p in c.contact_points():
            row = np.zeros((sides, n_var))
            row[:, col : col + 3] = faces
            blocks.append(row)
            rhs.append(np.zeros(sides))
            M = np.zeros((6, n_var))
            M[:3, col : col + 3] = np.eye(3)
            M[3:, col : col + 3] = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
            maps.append(M)
            n_cols.append(col)
            col += 3
        row = np.zeros((1, n_var))
        for k in n_cols:
            row[0, k : k + 3] = -c.normal
        blocks.append(row)
        rhs.append(np.array([-c.min_normal_force]))
    return np.vstack(blocks), np.concatenate(rhs), np.sum(maps, axis=0), n_var


def feasible(contacts: list[ContactSurface], sides: int, wrench: np.ndarray) -> bool:
    """Can the contacts produce ``wrench`` [N, N m] (about the reference)?"""
    A, b, M, n = _problem(contacts, sides)
    res = linprog(np.zeros(n), A_ub=A, b_ub=b, A_eq=M, b_eq=wrench, bounds=(None, None))
    return bool(res.status == 0)


def ray_limit(
    contacts: list[ContactSurface], sides: int, w0: np.ndarray, direction: np.ndarray
) -> float:
    """Largest t with ``w0 + t direction`` producible (inf if unbounded) [-]."""
    A, b, M, n = _problem(contacts, sides)
    # variables (f, t): maximise t, M f - t d = w0
    A_ub = np.hstack([A, np.zeros((len(A), 1))])
    A_eq = np.hstack([M, -direction[:, None]])
    c = np.zeros(n + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=A_ub, b_ub=b, A_eq=A_eq, b_eq=w0, bounds=(None, None))
    if res.status == 3:
        return float("inf")
    assert res.status == 0, res.message
    return float(res.x[-1])


def set_ray_limit(H: np.ndarray, h: np.ndarray, w0: np.ndarray, d: np.ndarray) -> float:
    """Largest t with ``H (w0 + t d) <= h`` (inf if unbounded) [-]."""
    rate = H @ d
    slack = h - H @ w0
    pos = rate > 1e-12
    return float(np.min(slack[pos] / rate[pos])) if np.any(pos) else float("inf")


def check_ray_limit(
    H: np.ndarray,
    h: np.ndarray,
    contacts: list[ContactSurface],
    sides: int,
    w0: np.ndarray,
    d: np.ndarray,
    rel: float = 5e-3,
) -> float:
    """The LP's limit along ``d`` from ``w0``, after asserting the set ``H w <= h`` has it.

    Within ``rel``; an unbounded ray must be unbounded (or beyond 1e6) in the set too.
    """
    lp = ray_limit(contacts, sides, w0, d)
    got = set_ray_limit(H, h, w0, d)
    if np.isinf(lp):
        assert np.isinf(got) or got > 1e6, (d, got)
    else:
        assert abs(got - lp) <= rel * abs(lp) + 1e-6, (d, got, lp)
    return lp


def inside_load(contacts: Sequence[ContactSurface]) -> np.ndarray:
    """A wrench inside the set on any slope and friction: each contact pressed along its normal.

    (100 N above its minimum at its centre; a vertical load needs friction on a slope, and
    on 19 deg with friction 0.3 the LP from it was infeasible.)
    """
    w = [(c.min_normal_force + 100.0) * np.r_[c.normal, np.cross(c.centre(), c.normal)]
         for c in contacts]  # fmt: skip
    return np.asarray(np.sum(w, axis=0))


def check_lp_decides(
    H: np.ndarray,
    h: np.ndarray,
    other: np.ndarray,
    contacts: list[ContactSurface],
    sides: int,
    extra: np.ndarray,
) -> None:
    """``H w <= h`` has the LP's limits along the rows it and ``other`` do not share.

    Rows within 1e-6 count as shared; the directions ``extra`` are checked too, each ray from
    :func:`inside_load`. Where two constructions of one set disagree (a near-duplicate facet,
    or a missed one), the LP decides which is right.
    """
    dist = np.abs(other[:, None, :] - H[None, :, :]).max(axis=2)
    differ = np.vstack([other[dist.min(axis=1) > 1e-6], H[dist.min(axis=0) > 1e-6]])
    load = inside_load(contacts)
    for d in [*differ, *extra]:
        check_ray_limit(H, h, contacts, sides, load, d)
