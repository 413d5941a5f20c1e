r"""Exact facets for up to 4 point contacts on one plane, by direct enumeration (no hull).

In a frame whose z is the plane's normal, feet at :math:`(x_i, y_i, z_0)` and a facet normal
:math:`a = (a_f, a_m)` split into :math:`\xi = (a_{fx} + z_0 a_{my}, a_{fy} - z_0 a_{mx},
a_{mz})` and :math:`g = (a_{fz}, a_{mx}, a_{my})`, so that for the pyramid edge
:math:`v = (\mu u_j, 1)` at foot :math:`i`

.. math:: a^\top [v; p_i \times v] = \mu_i u_j^\top A_i \xi + l_i^\top g, \quad
          A_i = \begin{bmatrix} 1 & 0 & -y_i \\ 0 & 1 & x_i \end{bmatrix}, \quad
          l_i = (1, y_i, -x_i).

Which edge of foot :math:`i` maximises this depends on the direction of :math:`A_i \xi` only.
A facet's face has rank 5, given by equations of two kinds: a *tie* (foot :math:`i`'s maximum
on two edges: :math:`A_i \xi` along a sector bisector, one equation on :math:`\xi`;
:math:`A_i \xi = 0`, two) and a *tight* foot (its maximum is 0, one equation on
:math:`(\xi, g)`). At most two independent ties leave :math:`\xi \ne 0`, so every facet is one of

- :math:`\xi = 0`, two tight feet: :math:`g = \pm l_i \times l_j` (tipping about a line);
- two ties fixing the direction of :math:`\xi`, three tight feet fixing :math:`g` (a vertex of
  the 3-D polyhedron :math:`\{g : l_k^\top g \le -\mu_k s_k(\xi)\}`);
- one tie (a great circle of :math:`\xi`), four tight feet, on an arc of that circle where each
  foot's maximising edge is fixed (linear equations there);
- no tie, five tight feet: impossible with at most 4 feet.

Candidates are kept if they are in the polar cone and their face has rank 5 (Gram
eigenvalues), deduplicated; offsets come from the support function.

The code here is the reference; where the kernels are built, :func:`facets` runs the same
enumeration compiled (``coplanar_facets`` in ``steadyarm/csrc/coplanar.c``, see
:mod:`steadyarm.kernels`), about a tenth of the time of this code on spot-arm's feet at k 8.
"""

from __future__ import annotations

import itertools
import math
from functools import lru_cache

import numpy as np

from steadyarm import kernels
from steadyarm.stabilizer.contact_surfaces import ContactSurface, cross

DIM = 6
MAX_FEET = 4
_TOL = 1e-9
_KERNEL_MAX_SIDES = 64  # the kernel's scratch grows as sides^2; beyond, the NumPy code


def plane_frame(contacts: list[ContactSurface], tol: float = 1e-9) -> np.ndarray | None:
    """Rotation world -> plane frame (rows), if every contact is one point on one plane."""
    plane = _plane(contacts, tol)
    return None if plane is None else plane[0]


def _plane(
    contacts: list[ContactSurface], tol: float = 1e-9
) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`plane_frame` and the points (n, 3) [m] (world axes), or None."""
    if len(contacts) > MAX_FEET:
        return None
    points = [c.contact_points() for c in contacts]
    if any(len(p) != 1 for p in points):
        return None
    P = np.concatenate(points)  # (n, 3)
    normals = np.array([c.normal for c in contacts])
    n = normals[0]
    if np.abs(normals - n).max() > tol:
        return None
    heights = P @ n
    if heights.max() - heights.min() > tol:
        return None
    nx, ny, nz = n.tolist()
    t1 = (1.0 - nx * nx, -nx * ny, -nx * nz)  # world x on the plane, else world y
    if math.hypot(*t1) < 1e-6:
        t1 = (-ny * nx, 1.0 - ny * ny, -ny * nz)
    norm = math.hypot(*t1)
    ax, ay, az = t1[0] / norm, t1[1] / norm, t1[2] / norm
    R = np.array([[ax, ay, az], [ny * az - nz * ay, nz * ax - nx * az, nx * ay - ny * ax], n])
    return R, P


@lru_cache(maxsize=16)
def _pairs_of_feet(n: int, sides: int) -> np.ndarray:
    """Index pairs (a, b), a < b, of tie planes (foot-major) that belong to different feet."""
    a, b = np.triu_indices(n * sides, k=1)
    keep = a // sides != b // sides
    out = np.stack([a[keep], b[keep]], axis=1)
    out.setflags(write=False)
    return out


def coplanar_facets(contacts: list[ContactSurface], sides: int, R: np.ndarray) -> np.ndarray:
    """Unit facet normals (world axes) of the set of coplanar point ``contacts``, (m, 6).

    Args:
        contacts: Point-like contacts (one point each) on one plane, at most 4.
        sides: Pyramid edges [-].
        R: Rotation world -> plane frame (rows t1, t2, n), from :func:`plane_frame`.
    """
    q = np.array([R @ c.contact_points()[0] for c in contacts])  # (n, 3) plane frame
    x, y, z0 = q[:, 0], q[:, 1], float(q[0, 2])
    n = len(contacts)
    mu = np.array([c.friction for c in contacts])
    phi = np.array([np.arctan2(*(R @ c.tangent())[1::-1]) for c in contacts])
    theta = phi[:, None] + 2.0 * np.pi * np.arange(sides) / sides  # (n, k) edge angles
    U = np.stack([np.cos(theta), np.sin(theta)], axis=2)  # (n, k, 2)
    psi = theta + np.pi / sides  # bisectors between edge j and j+1
    D = np.stack([np.cos(psi), np.sin(psi)], axis=2)  # (n, k, 2)
    A = np.zeros((n, 2, 3))
    A[:, 0, 0] = A[:, 1, 1] = 1.0
    A[:, 0, 2], A[:, 1, 2] = -y, x
    L = np.stack([np.ones(n), y, -x], axis=1)  # (n, 3)
    Dperp = np.stack([-D[..., 1], D[..., 0]], axis=2)
    N = np.einsum("ikc,icd->ikd", Dperp, A).reshape(-1, 3)  # tie-plane normals, (n k, 3)
    pos = np.einsum("ikc,icd->ikd", D, A).reshape(-1, 3)  # positivity rows of each tie

    def support(xi: np.ndarray) -> np.ndarray:
        """s_i(xi) = max_j u_j . A_i xi, (m, n)."""
        t = np.einsum("icd,md->mic", A, xi)  # (m, n, 2)
        return np.asarray(np.einsum("ikc,mic->mik", U, t).max(axis=2))

    # xi = 0: tipping about the line through two feet
    two = np.array(list(itertools.combinations(range(n), 2)), dtype=int).reshape(-1, 2)
    tip = cross(L[two[:, 0]], L[two[:, 1]])
    cands = [np.hstack([np.zeros((2 * len(tip), 3)), np.vstack([tip, -tip])])]
    # two ties: intersections of tie planes of two different feet, and A_i xi = 0
    pairs = _pairs_of_feet(n, sides)
    xi2 = cross(N[pairs[:, 0]], N[pairs[:, 1]])
    xi2 = np.vstack([xi2, -xi2, np.stack([y, -x, np.ones(n)], axis=1),
                     -np.stack([y, -x, np.ones(n)], axis=1)])  # fmt: skip
    pp = np.vstack([pairs, pairs])
    keep = np.linalg.norm(xi2, axis=1) > _TOL
    ok_pos = np.ones(len(xi2), dtype=bool)
    ok_pos[: len(pp)] = (np.einsum("md,md->m", pos[pp[:, 0]], xi2[: len(pp)]) > _TOL) & (
        np.einsum("md,md->m", pos[pp[:, 1]], xi2[: len(pp)]) > _TOL
    )
    xi2 = xi2[keep & ok_pos]
    xi2 /= np.linalg.norm(xi2, axis=1, keepdims=True)
    S = support(xi2) * mu  # (m, n)
    for tri in itertools.combinations(range(n), 3):
        Lt = L[list(tri)]
        if abs(np.linalg.det(Lt)) < _TOL:
            continue
        g = -np.linalg.solve(Lt, S[:, list(tri)].T).T  # (m, 3)
        valid = np.all(g @ L.T + S <= 1e-9, axis=1)
        cands.append(np.hstack([xi2[valid], g[valid]]))
    # one tie, four tight feet, on arcs of the tie's great circle
    if n == 4:
        cands.append(_arc_candidates(N, pos, A, phi, sides, L, mu))
    C = np.vstack(cands)
    # back to a = (a_f, a_m) in the plane frame, then world axes
    xi, g = C[:, :3], C[:, 3:]
    a_plane = np.stack(
        [xi[:, 0] - z0 * g[:, 2], xi[:, 1] + z0 * g[:, 1], g[:, 0], g[:, 1], g[:, 2], xi[:, 2]],
        axis=1,
    )
    T = np.kron(np.eye(2), R)  # world -> plane on wrenches
    a = a_plane @ T
    norm = np.linalg.norm(a, axis=1)
    keep = norm > 0.0  # a tipping line through two feet at one point: no candidate
    return np.asarray(a[keep] / norm[keep, None])


def _arc_candidates(
    N: np.ndarray,
    pos: np.ndarray,
    A: np.ndarray,
    phi: np.ndarray,
    sides: int,
    L: np.ndarray,
    mu: np.ndarray,
) -> np.ndarray:
    r"""Candidates with one tie plane and all four feet tight (see the module), (m, 6).

    All tie planes at once: each plane's circle is cut where any foot's :math:`A_k \xi`
    crosses a sector bisector, or turns about a foot; on each arc every foot's maximising edge
    is fixed, so the four tight equations are linear in the circle coordinates and :math:`g`.
    """
    n, P = len(L), len(N)
    Nu = N / np.linalg.norm(N, axis=1, keepdims=True)
    helper = np.where(np.abs(Nu[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = cross(Nu, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = cross(Nu, e1)  # (P, 3)
    # N_r . xi(f) = c1 cos f + c2 sin f on circle p: zero at f and f + pi
    c1, c2 = e1 @ N.T, e2 @ N.T  # (P, rows)
    f = np.arctan2(-c1, c2)
    p1, p2 = e1 @ pos.T, e2 @ pos.T  # pos_r . xi(f) = p1 cos f + p2 sin f
    cf, sf = np.cos(f), np.sin(f)
    side = p1 * cf + p2 * sf  # at f; at f + pi it is the opposite
    # where xi turns about a foot (A_k xi = 0 along (y_k, -x_k, 1)) that foot's maximising
    # edge can jump without crossing a bisector, and the tie's own positive half ends
    pivots = np.stack([L[:, 1], L[:, 2], np.ones(n)], axis=1)  # (y_k, -x_k, 1)
    turn = np.arctan2(e2 @ pivots.T, e1 @ pivots.T)  # (P, n)
    f = np.concatenate([f, f + np.pi, turn, turn + np.pi], axis=1)
    good = np.concatenate([side > 0.0, side < 0.0, np.ones((P, 2 * n), dtype=bool)], axis=1)
    breaks = np.where(good, np.mod(f, 2.0 * np.pi), np.inf)
    breaks.sort(axis=1)
    count = good.sum(axis=1)  # (P,)
    width = breaks.shape[1]
    idx = np.arange(width)
    nxt = np.where(
        idx[None, :] + 1 < count[:, None],
        breaks[:, np.minimum(idx + 1, width - 1)],
        breaks[:, :1] + 2.0 * np.pi,
    )
    valid = idx[None, :] < count[:, None]
    lo = np.where(valid, breaks, 0.0)
    hi = np.where(valid, nxt, 0.0)
    mid = (lo + hi) / 2.0
    own = np.arange(P)
    valid &= p1[own, own][:, None] * np.cos(mid) + p2[own, own][:, None] * np.sin(mid) > 0.0
    pp, aa = np.nonzero(valid)
    if len(pp) == 0:
        return np.zeros((0, 6))
    lo, hi, mid = lo[pp, aa], hi[pp, aa], mid[pp, aa]
    E1, E2 = e1[pp], e2[pp]
    xi_m = np.cos(mid)[:, None] * E1 + np.sin(mid)[:, None] * E2
    A2 = A.reshape(2 * n, 3)
    t = (xi_m @ A2.T).reshape(-1, n, 2)  # A_k xi, (m, n, 2)
    step = 2.0 * np.pi / sides
    jstar = np.mod(np.rint((np.arctan2(t[..., 1], t[..., 0]) - phi) / step), sides)
    ang_u = phi + step * jstar  # the maximising edge's angle, (m, n)
    ux, uy = np.cos(ang_u), np.sin(ang_u)
    AE1 = (E1 @ A2.T).reshape(-1, n, 2)
    AE2 = (E2 @ A2.T).reshape(-1, n, 2)
    M = np.empty((len(pp), n, 5))
    M[:, :, 0] = mu * (ux * AE1[..., 0] + uy * AE1[..., 1])
    M[:, :, 1] = mu * (ux * AE2[..., 0] + uy * AE2[..., 1])
    M[:, :, 2:] = L
    # null vector of each 4 x 5 system: signed 4 x 4 minors (the generalized cross product)
    z = np.linalg.det(M[:, :, _MINOR_COLUMNS].transpose(0, 2, 1, 3)) * _MINOR_SIGNS
    zn = np.linalg.norm(z, axis=1)
    keep = zn > 1e-12
    z, lo, hi = z[keep] / zn[keep, None], lo[keep], hi[keep]
    E1, E2 = E1[keep], E2[keep]
    ang = np.arctan2(z[:, 1], z[:, 0])
    out = []
    for sgn, turn_by in ((1.0, 0.0), (-1.0, np.pi)):
        inside = np.mod(ang + turn_by - lo, 2.0 * np.pi) <= (hi - lo) + 1e-9
        zz = sgn * z[inside]
        xi = zz[:, :1] * E1[inside] + zz[:, 1:2] * E2[inside]
        out.append(np.hstack([xi, zz[:, 2:]]))
    return np.vstack(out)


_MINOR_COLUMNS = np.array([[c for c in range(5) if c != k] for k in range(5)])  # (5, 4)
_MINOR_SIGNS = np.array([1.0, -1.0, 1.0, -1.0, 1.0])


def facets(contacts: list[ContactSurface], sides: int, backend: str = "auto") -> np.ndarray | None:
    """Unit facet normals (world axes) for coplanar point contacts; None if they are not.

    Each candidate is kept if it is in the polar cone of the generators and its face has
    rank 5: the differences between each foot's maximising generators and their mean and, for
    a foot whose maximum is 0, those generators themselves, span the 5 directions orthogonal to
    it (second smallest eigenvalue of their Gram above 1e-9 times the largest).

    Args:
        contacts: The contacts (the enumeration applies to 1 to 4 point contacts on one plane).
        sides: Pyramid edges [-], >= 3.
        backend: ``"compiled"`` (the kernel ``coplanar_facets``: the same candidates and
            tests in one call), ``"numpy"`` (the code below, the reference) or ``"auto"``
            (see :func:`steadyarm.kernels.resolve`). Both give the same rows up to roundoff,
            not always in the same order.

    Raises:
        ConfigError: Unknown backend.
        SolverNotFound: ``"compiled"`` where the kernels were not built.
    """
    kernel = kernels.resolve(backend)
    plane = _plane(contacts)
    if plane is None:
        return None
    R, P = plane
    if kernel is not None and sides <= _KERNEL_MAX_SIDES:
        H = kernel.coplanar_facets(
            R,
            P,
            np.array([float(c.friction) for c in contacts]),
            np.concatenate([c.generators(sides) for c in contacts]),
            int(sides),
        )
        if H is not None:  # None: an eigenvalue iteration did not converge
            return np.asarray(H)
    G = np.stack([c.generators(sides) for c in contacts])  # (n, k, 6)
    Gf = G.reshape(-1, DIM)
    a = coplanar_facets(contacts, sides, R)
    R8 = np.ascontiguousarray(np.round(a, 8) + 0.0)  # + 0.0 folds -0.0 into 0.0
    _, first = np.unique(R8.view(np.dtype((np.void, 8 * DIM))), return_index=True)
    a = a[np.sort(first)]
    vals = a @ Gf.T  # (m, n k)
    a, vals = a[vals.max(axis=1) <= 1e-9], vals[vals.max(axis=1) <= 1e-9]
    m, n, k = len(a), G.shape[0], G.shape[1]
    vals3 = vals.reshape(m, n, k)
    top = vals3.max(axis=2, keepdims=True)
    scale = max(1.0, float(np.abs(G).max()))
    mask = vals3 >= top - 1e-9 * scale  # (m, n, k): each foot's maximising generators
    tight = (top >= -1e-9 * scale) & mask
    # Gram of the rows g - c_n over mask (c_n: the mean of foot n's maximisers, which no tie
    # between them can move) and g over tight, expanded into matrix products:
    # sum mask g g^T + sum tight g g^T - sum_n S_n S_n^T / cnt_n, S_n the maximisers' sum
    GG = (Gf[:, :, None] * Gf[:, None, :]).reshape(n * k, DIM * DIM)
    mk = mask.reshape(m, n * k).astype(float)
    gram = ((mk + tight.reshape(m, n * k)) @ GG).reshape(m, DIM, DIM)
    S = np.matmul(mask.astype(float).transpose(1, 0, 2), G).transpose(1, 0, 2)  # (m, n, 6)
    cnt = mk.reshape(m, n, k).sum(axis=2)  # >= 1: the maximum itself
    gram -= np.matmul((S / cnt[..., None]).transpose(0, 2, 1), S)
    eig = np.linalg.eigvalsh(gram)  # ascending
    rank5 = eig[:, 1] > 1e-9 * np.maximum(eig[:, -1], 1e-300)
    return np.asarray(a[rank5])
