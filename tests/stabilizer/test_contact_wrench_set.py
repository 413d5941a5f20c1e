"""Contact wrench sets of general contacts against an independent contact-force LP."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from steadyarm.errors import ConfigError, InfeasibleBaseError
from steadyarm.stabilizer.contact_surfaces import (
    ContactSurface,
    PointContact,
    SoleContact,
    SphereContact,
    slope_normal,
)
from steadyarm.stabilizer.contact_wrench_set import (
    ContactWrenchSet,
    exact_facets,
    foot_wrenches,
    friction_pyramid_edges,
)
from tests.stabilizer.contact_lp import (
    check_lp_decides,
    check_ray_limit,
    feasible,
    ray_limit,
    set_ray_limit,
)

SPOT = np.array(
    [[0.266, 0.1658, -0.2], [0.266, -0.1658, -0.2], [-0.329, 0.1658, -0.2], [-0.329, -0.1658, -0.2]]
)
WEIGHT = np.array([0.0, 0.0, 550.0, 0.0, 0.0, 0.0])  # a standing load about the reference


def rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def model_ray_limit(cws: ContactWrenchSet, w0: np.ndarray, d: np.ndarray) -> float:
    return set_ray_limit(cws.H, cws.h, w0, d)


def points_on_slope(angle: float, fmin: float = 15.0) -> list[ContactSurface]:
    n = slope_normal(angle)
    R = rot_y(angle)  # the plane through the reference tilted like the normal
    return [
        PointContact(position=R @ p, normal=n, friction=mu, min_normal_force=fmin, name=f"foot{i}")
        for i, (p, mu) in enumerate(zip(SPOT, (0.6, 0.5, 0.7, 0.6), strict=True))
    ]


def spheres_on_slope(angle: float) -> list[ContactSurface]:
    n = slope_normal(angle, azimuth=np.pi / 2)
    R = np.array(
        [[1.0, 0, 0], [0, np.cos(angle), np.sin(angle)], [0, -np.sin(angle), np.cos(angle)]]
    )
    return [
        SphereContact(
            centre_position=R @ p + 0.03 * n,
            radius=0.03,
            normal=n,
            friction=0.6,
            min_normal_force=15.0,
            name=f"foot{i}",
        )
        for i, p in enumerate(SPOT)
    ]


def pair_higher(rise: float = 0.15) -> list[ContactSurface]:
    """Front pair of point feet on a step ``rise`` [m] higher."""
    pts = SPOT.copy()
    pts[:2, 2] += rise
    return [
        PointContact(position=p, friction=0.6, min_normal_force=15.0, name=f"foot{i}")
        for i, p in enumerate(pts)
    ]


def soles(angle: float = 0.0, fmin: float = 20.0, rise: float = 0.0) -> list[ContactSurface]:
    """Two 0.2 x 0.07 m soles 0.2 m apart; the left one ``rise`` [m] higher."""
    R = rot_y(angle)
    return [
        SoleContact(
            centre_position=np.array([0.02, y, -0.7 + (rise if y > 0 else 0.0)]),
            rotation=R,
            length=0.2,
            width=0.07,
            friction=mu,
            min_normal_force=fmin,
            name=name,
        )
        for y, mu, name in ((0.1, 0.6, "left_sole"), (-0.1, 0.8, "right_sole"))
    ]


CASES = {
    "points_slope_15deg_per_contact_friction": (points_on_slope(np.radians(15.0)), 8),
    "spheres_slope_10deg": (spheres_on_slope(np.radians(10.0)), 8),
    "points_pair_15cm_higher": (pair_higher(), 8),
    "soles_flat": (soles(), 4),
    "soles_slope_20deg": (soles(np.radians(20.0)), 4),
    "soles_one_15cm_higher": (soles(rise=0.15), 4),
}


def directions(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 6))
    d[:, 3:] *= 0.3  # moments [N m] of a similar size to the forces' effect at ~0.3 m
    return d


@pytest.mark.parametrize("case", sorted(CASES))
def test_ray_limits_match_the_contact_force_lp(case: str) -> None:
    """Along random rays from a standing load, the set's limit is the LP's within 0.5 %."""
    contacts, sides = CASES[case]
    cws = ContactWrenchSet.from_contacts(contacts, sides=sides)
    assert cws.exact
    for d in directions(40, seed=1):
        lp = check_ray_limit(cws.H, cws.h, list(contacts), sides, WEIGHT, d)
        assert lp > 0.0


@pytest.mark.parametrize("case", sorted(CASES))
def test_contains_agrees_with_lp_feasibility(case: str) -> None:
    """``contains`` agrees with LP feasibility on random wrenches near the boundary."""
    contacts, sides = CASES[case]
    cws = ContactWrenchSet.from_contacts(contacts, sides=sides)
    rng = np.random.default_rng(2)
    D = directions(300, seed=3)
    disagreements = n_inside = n_total = 0
    for d in D:
        t = model_ray_limit(cws, WEIGHT, d)
        t = min(t, 1e3)
        for scale in rng.uniform(0.9, 1.1, size=3):
            w = WEIGHT + scale * t * d
            if abs(scale - 1.0) < 1e-3:
                continue
            inside = bool(cws.contains(w, tol=1e-7))
            disagreements += inside != feasible(contacts, sides, w)
            n_inside += inside
            n_total += 1
    assert disagreements == 0
    assert 0.2 * n_total < n_inside < 0.8 * n_total  # both sides of the boundary are sampled


def test_every_generator_and_support_vertex_satisfies_the_facets() -> None:
    """The hull is a valid outer description: rays give H g <= 0, minimum loads H q <= h."""
    contacts, sides = CASES["soles_slope_20deg"]
    cws = ContactWrenchSet.from_contacts(contacts, sides=sides)
    assert np.max(cws.generators @ cws.H.T) <= 1e-9
    rng = np.random.default_rng(4)
    for _ in range(200):
        q = sum(c.min_normal_force * c.generators(sides)[rng.integers(4 * sides)] for c in contacts)
        assert cws.contains(q, tol=1e-7)


def enumerated_flat_set(
    points: np.ndarray, friction: float, sides: int, fmin: float
) -> ContactWrenchSet:
    """Today's flat point-foot set by the face enumeration of :func:`exact_facets`."""
    edges = friction_pyramid_edges(friction, sides)
    H = exact_facets(points, edges)
    G = foot_wrenches(points, edges)  # (n, k, 6)
    h = fmin * np.einsum("mj,nkj->mnk", H, G).max(axis=2).sum(axis=1)
    return ContactWrenchSet(H, h, points, G.reshape(-1, 6), "exact")


def test_point_feet_on_flat_ground_match_the_face_enumeration() -> None:
    """``from_contacts`` and ``build`` with flat point feet give today's enumerated set."""
    reference = enumerated_flat_set(SPOT, 0.6, 8, 15.0)
    general = ContactWrenchSet.from_contacts(
        [PointContact(position=p, friction=0.6, min_normal_force=15.0) for p in SPOT], sides=8
    )
    assert_same_set(reference, general)
    assert_same_set(reference, ContactWrenchSet.build(SPOT, 0.6, 8, 15.0))


def assert_same_set(a: ContactWrenchSet, b: ContactWrenchSet, tol: float = 1e-6) -> None:
    """Same facets (each row of one within ``tol`` of a row of the other) and offsets.

    Counts may differ by near-duplicates that one construction's rounding kept apart (the
    face enumeration keeps, rarely, two rows 1e-9 apart).
    """
    dist = np.abs(a.H[:, None, :] - b.H[None, :, :]).max(axis=2)
    assert dist.min(axis=1).max() < tol
    assert dist.min(axis=0).max() < tol
    match = dist.argmin(axis=1)
    assert np.allclose(a.h, b.h[match], atol=1e-6 * max(1.0, np.abs(a.h).max()))
    assert abs(len(a.H) - len(b.H)) <= max(1, len(a.H) // 100)


@settings(max_examples=6, deadline=None)
@given(
    jitter=st.lists(st.floats(-0.05, 0.05), min_size=8, max_size=8),
    fmin=st.floats(1.0, 40.0),
    friction=st.floats(0.3, 1.0),
)
def test_zero_slope_equals_the_flat_model(
    jitter: list[float], fmin: float, friction: float
) -> None:
    """A slope of 0 deg (``slope_normal(0)``) gives today's flat set (face enumeration)."""
    pts = SPOT.copy()
    pts[:, :2] += np.reshape(jitter, (4, 2))
    legacy = enumerated_flat_set(pts, friction, 8, fmin)
    general = ContactWrenchSet.from_contacts(
        [
            PointContact(
                position=p, normal=slope_normal(0.0), friction=friction, min_normal_force=fmin
            )
            for p in pts
        ],
        sides=8,
    )
    assert_same_set(legacy, general)


@settings(max_examples=5, deadline=None)
@given(angle=st.floats(-np.pi, np.pi))
def test_a_stance_rotated_about_z_has_the_rotated_set(angle: float) -> None:
    """Rotating every contact by R about z maps the set by [R f; R m]."""
    contacts = [
        *soles(fmin=10.0)[:1],
        SphereContact(
            centre_position=np.array([-0.3, -0.1, -0.67]),
            radius=0.03,
            min_normal_force=5.0,
        ),
        PointContact(
            position=np.array([-0.3, 0.2, -0.62]),
            normal=slope_normal(0.2),
            min_normal_force=5.0,
        ),
    ]
    R = rot_z(angle)
    base = ContactWrenchSet.from_contacts(contacts, sides=4)
    turned = ContactWrenchSet.from_contacts([c.moved(R, np.zeros(3)) for c in contacts], sides=4)
    T = np.kron(np.eye(2), R)
    mapped = ContactWrenchSet(base.H @ T.T, base.h, base.points, base.generators, "exact")
    assert_same_set(mapped, turned, tol=1e-5)


def caron_cwc_contains(w: np.ndarray, mu: float, X: float, Y: float) -> bool:
    """Closed-form CWC of a rectangle (Caron, Pham, Nakamura, ICRA 2015), sole frame at centre.

    Friction pyramid |f_x|, |f_y| <= mu f_z; X, Y half-length and half-width [m].
    """
    fx, fy, fz, tx, ty, tz = w
    tol = 1e-9 * max(1.0, np.abs(w).max())
    if fz < -tol or abs(fx) > mu * fz + tol or abs(fy) > mu * fz + tol:
        return False
    if abs(tx) > Y * fz + tol or abs(ty) > X * fz + tol:
        return False
    tmin = -mu * (X + Y) * fz + abs(Y * fx - mu * tx) + abs(X * fy - mu * ty)
    tmax = mu * (X + Y) * fz - abs(Y * fx + mu * tx) - abs(X * fy + mu * ty)
    return bool(tmin - tol <= tz <= tmax + tol)


def test_sole_matches_the_closed_form_rectangle_cwc() -> None:
    """A sole with f_min 0 and the axis-aligned 4-sided pyramid is Caron et al.'s cone."""
    mu, L, W = 0.7, 0.2, 0.07
    sole = SoleContact(
        length=L, width=W, friction=mu * np.sqrt(2.0), pyramid_angle=np.pi / 4, min_normal_force=0.0
    )
    cws = ContactWrenchSet.from_contacts([sole], sides=4)
    assert len(cws.H) == 16
    rng = np.random.default_rng(5)
    scale = np.array([0.5, 0.5, 1.0, 0.05, 0.1, 0.08])
    W_ = rng.normal(size=(5000, 6)) * scale + np.array([0, 0, 1.0, 0, 0, 0])
    ours = cws.contains(W_, tol=1e-9)
    theirs = np.array([caron_cwc_contains(w, mu, L / 2, W / 2) for w in W_])
    assert 0.05 < ours.mean() < 0.95
    assert np.array_equal(ours, theirs)


def test_certified_inner_set_is_inside_and_within_its_shortfall() -> None:
    """With accuracy 2 %, the set is inside the LP's and each ray reaches >= 98 % of it."""
    pts = [
        [0.3, 0.15, -0.3], [0.3, -0.15, -0.3], [0.0, 0.18, -0.3],
        [0.0, -0.18, -0.3], [-0.3, 0.15, -0.3], [-0.3, -0.15, -0.3],
    ]  # fmt: skip
    contacts: list[ContactSurface] = [
        PointContact(position=np.array(p), friction=0.6, min_normal_force=15.0) for p in pts
    ]
    cws = ContactWrenchSet.from_contacts(contacts, sides=4, accuracy=0.02)
    assert cws.shortfall <= 0.02
    for d in directions(25, seed=6):
        lp = ray_limit(contacts, 4, WEIGHT, d)
        got = model_ray_limit(cws, WEIGHT, d)
        assert got <= lp * (1 + 1e-6) + 1e-9
        assert got >= (1 - 0.02) * lp - 1e-9


def test_reserved_model_is_inside_the_exact_set() -> None:
    """``reserved`` keeps f_min along the normal without friction: a subset of ``exact``."""
    contacts, sides = CASES["soles_flat"]
    exact = ContactWrenchSet.from_contacts(contacts, sides=sides)
    reserved = ContactWrenchSet.from_contacts(contacts, sides=sides, min_force_model="reserved")
    for d in directions(30, seed=7):
        assert model_ray_limit(reserved, WEIGHT, d) <= model_ray_limit(exact, WEIGHT, d) + 1e-9


def test_two_point_feet_are_refused_naming_them() -> None:
    """Two point contacts cannot resist every moment: an InfeasibleBaseError names them."""
    contacts = [PointContact(position=p, name=f"foot{i}") for i, p in enumerate(SPOT[:2])]
    with pytest.raises(InfeasibleBaseError, match=r"foot0.*foot1.*5 of 6") as info:
        ContactWrenchSet.from_contacts(contacts)
    assert info.value.reason == "degenerate_support"


def test_collinear_feet_are_refused() -> None:
    """Three point feet on one line do not span the wrench space."""
    contacts = [PointContact(position=np.array([x, 0.0, -0.3])) for x in (-0.2, 0.0, 0.2)]
    with pytest.raises(InfeasibleBaseError, match="span only"):
        ContactWrenchSet.from_contacts(contacts)


def test_a_normal_pointing_down_is_refused_naming_the_contact() -> None:
    """A ground normal with world z <= 0 is a ConfigError on that contact's field."""
    with pytest.raises(ConfigError, match=r"rear_left\.normal"):
        PointContact(
            position=np.array([0, 0, 0]),
            normal=np.array([0.0, 0.1, -1.0]),
            name="rear_left",
        )


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"sides": 2}, "friction_sides"), ({"min_force_model": "x"}, "min_force_model"),
     ({"accuracy": 0.5}, "accuracy")],
)  # fmt: skip
def test_bad_parameters_are_config_errors(kwargs: dict[str, object], field: str) -> None:
    """Out-of-range parameters name their field."""
    with pytest.raises(ConfigError, match=field):
        ContactWrenchSet.from_contacts(pair_higher(), **kwargs)  # type: ignore[arg-type]


@settings(max_examples=25, deadline=None)
@given(
    n=st.sampled_from([3, 4]),
    sides=st.sampled_from([4, 8]),
    tilt=st.one_of(st.just(0.0), st.floats(np.radians(1.0), np.radians(20.0))),
    azimuth=st.floats(-np.pi, np.pi),
    seed=st.integers(0, 2**31 - 1),
)
def test_direct_enumeration_on_one_plane_equals_the_dual_hull(
    n: int, sides: int, tilt: float, azimuth: float, seed: int
) -> None:
    """Coplanar point feet: the hull-free enumeration finds exactly the dual hull's facets."""
    from steadyarm.stabilizer import coplanar_points
    from steadyarm.stabilizer.wrench_polyhedron import polyhedron_facets, support

    rng = np.random.default_rng(seed)
    normal = slope_normal(tilt, azimuth)
    # (a tilt below ~1e-6 rad makes the stance near-degenerate for the hull, not for the
    # enumeration: the hull then returns near-duplicate facets, so the comparison skips it)
    t1 = np.cross(normal, [0.0, 0.0, 1.0]) if tilt > 0.0 else np.array([1.0, 0.0, 0.0])
    t1 = t1 / np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    angles = 2.0 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n
    contacts: list[ContactSurface] = [
        PointContact(
            position=-0.4 * normal + 0.3 * np.cos(a) * t1 + 0.2 * np.sin(a) * t2,
            normal=normal, friction=float(rng.uniform(0.3, 1.0)),
            min_normal_force=float(rng.uniform(1.0, 40.0)),
            tangent_direction=rng.normal(size=3),
        )
        for a in angles
    ]  # fmt: skip
    groups = [c.generators(sides) for c in contacts]
    f = np.array([c.min_normal_force for c in contacts])
    H = coplanar_points.facets(contacts, sides)
    assert H is not None
    hull = polyhedron_facets(groups, f)
    direct = ContactWrenchSet(H, support(H, groups, f), np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    dual = ContactWrenchSet(hull.H, hull.h, np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    try:
        assert_same_set(dual, direct)
    except AssertionError:
        # the dual hull can keep a near-duplicate facet (one 1.9e-6 from a direct row, limits
        # the same, in a clean-clone run): the LP decides along the rows the two do not share
        check_lp_decides(direct.H, direct.h, hull.H, contacts, sides, directions(10, seed=4))
