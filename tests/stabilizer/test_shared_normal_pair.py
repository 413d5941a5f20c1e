"""Two loaded contacts on one ground normal: the lifted hull against the dual hull."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from steadyarm.stabilizer import shared_normal_pair
from steadyarm.stabilizer.contact_surfaces import (
    ContactSurface,
    PointContact,
    SoleContact,
    slope_normal,
)
from steadyarm.stabilizer.contact_wrench_set import ContactWrenchSet
from steadyarm.stabilizer.wrench_polyhedron import dual_facets, polyhedron_facets, support
from tests.stabilizer.contact_lp import check_lp_decides, check_ray_limit
from tests.stabilizer.test_contact_wrench_set import assert_same_set, directions


def frame(normal: np.ndarray, yaw: float) -> np.ndarray:
    """A rotation whose z is ``normal``, turned by ``yaw`` about it."""
    t = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    x = t - (t @ normal) * normal
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(normal, x), normal], axis=1)


def sole_pair(
    normal: np.ndarray,
    yaws: tuple[float, float],
    rise: float,
    friction: list[float],
    fmin: list[float],
) -> list[SoleContact]:
    """Two 0.22 x 0.08 m soles on the plane of ``normal``, the first ``rise`` [m] higher."""
    return [
        SoleContact(
            centre_position=np.array([0.03 * s, 0.11 * s, -0.7]) + (s > 0) * rise * normal,
            rotation=frame(normal, yaw), length=0.22, width=0.08, friction=mu,
            min_normal_force=f, name=f"sole{s}",
        )
        for s, yaw, mu, f in zip((1, -1), yaws, friction, fmin, strict=True)
    ]  # fmt: skip


@settings(max_examples=8, deadline=None)
@given(
    tilt=st.one_of(st.just(0.0), st.floats(np.radians(2.0), np.radians(20.0))),
    azimuth=st.floats(-np.pi, np.pi),
    yaw=st.floats(-0.6, 0.6),
    turn=st.one_of(st.just(0.0), st.floats(1e-3, 0.6), st.floats(-0.6, -1e-3)),
    rise=st.floats(-0.2, 0.2),
    friction=st.lists(st.floats(0.3, 1.0), min_size=2, max_size=2),
    fmin=st.lists(st.floats(1.0, 40.0), min_size=2, max_size=2),
)
def test_random_sole_pairs_equal_the_dual_hull(
    tilt: float,
    azimuth: float,
    yaw: float,
    turn: float,
    rise: float,
    friction: list[float],
    fmin: list[float],
) -> None:
    """Soles turned, one raised along the normal, on one tilted plane: the same facets (k 4)."""
    n = slope_normal(tilt, azimuth)
    contacts = sole_pair(n, (yaw, yaw + turn), rise, friction, fmin)
    assert shared_normal_pair.applies(contacts)
    groups = [c.generators(4) for c in contacts]
    f = np.array(fmin)
    hull = polyhedron_facets(groups, f)
    reference = ContactWrenchSet(hull.H, hull.h, np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    H = shared_normal_pair.facets(groups, n)
    lifted = ContactWrenchSet(H, support(H, groups, f), np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    try:
        assert_same_set(reference, lifted)
    except AssertionError:
        # the two hulls disagree (near-parallel soles, where the dual hull can miss a facet):
        # the contact-force LP decides, along every row the two do not share
        assert_lp_decides(reference, lifted, [*contacts], 4)


def assert_built_set_is_the_lp(contacts: list[SoleContact]) -> None:
    """The set the builder makes: the LP's limits along the dual hull's rows and 10 more."""
    built = ContactWrenchSet.from_contacts(contacts, 4)
    groups = [c.generators(4) for c in contacts]
    dual = polyhedron_facets(groups, np.array([c.min_normal_force for c in contacts])).H
    check_lp_decides(built.H, built.h, dual, [*contacts], 4, directions(10, seed=4))


@pytest.mark.parametrize(
    ("yaw", "turn", "rise", "fmin"),
    [
        *[(0.0, 0.0, r, [1.0, 1.0]) for r in (1e-8, 3e-6, 1e-5, -3.2e-5, 7e-5)],
        *[(0.3, 0.0, r, [1.0, 20.0]) for r in (-1e-8, 3.2e-6, 5e-5, 1e-4)],
        (0.2218472705001995, 1e-3, 0.0, [1.0, 1.0]),
    ],
)
def test_soles_a_hair_apart_or_turned_get_the_lps_limits(
    yaw: float, turn: float, rise: float, fmin: list[float]
) -> None:
    """Flat soles 1e-8 to 1e-4 m apart, or turned 1 mrad, get the exact set (friction 1).

    The pushed hull's pairs missed facets of the cone of all generators there: limits 15-26 %
    over the LP's (at 1e-5 m, f_min 1 N, 35.9 N along a ray where the LP allows 32.3 N; turned
    1 mrad at that yaw, 44.8 N against 39.0 N), both found by the random test above.
    """
    contacts = sole_pair(slope_normal(0.0, 0.0), (yaw, yaw + turn), rise, [1.0, 1.0], fmin)
    assert shared_normal_pair.applies(contacts)
    assert_built_set_is_the_lp(contacts)


def assert_lp_decides(
    a: ContactWrenchSet, b: ContactWrenchSet, contacts: list[ContactSurface], sides: int
) -> None:
    """``b``'s limits match the LP along the rows ``a`` and ``b`` do not share (and 10 more)."""
    check_lp_decides(b.H, b.h, a.H, contacts, sides, directions(10, seed=4))


@pytest.mark.parametrize(
    ("turn", "rise", "friction"),
    [(2.0**-9, 0.0, [1.0, 0.75]), (2.0**-8, 0.0, [1.0, 1.0]), (0.0, 2.0**-9, [1.0, 1.0])],
)
def test_soles_turned_or_raised_a_hair_match_the_lp(
    turn: float, rise: float, friction: list[float]
) -> None:
    """Near-parallel soles, or one a hair higher: the set's limits are the LP's.

    Hypothesis found these, where the hulls' rows differ: the merged lifted hull lacks one of
    the dual hull's rows (the first), the dual hull lacks a rank-5 row of the others (the
    second), and the pushed hull kept rows 1e-9 apart as two (the third, now merged).
    """
    contacts: list[ContactSurface] = [
        *sole_pair(slope_normal(0.0), (0.0, turn), rise, friction, [1.0, 1.0])
    ]
    groups = [c.generators(4) for c in contacts]
    dual = dual_facets(groups, np.ones(2))
    reference = ContactWrenchSet(dual.H, dual.h, np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    cws = ContactWrenchSet.from_contacts(contacts, sides=4)
    assert cws.exact
    assert_lp_decides(reference, cws, contacts, 4)


@pytest.mark.parametrize("turn", [1e-12, 1e-9, 1e-7])
def test_nearly_parallel_soles_still_build_exactly(turn: float) -> None:
    """Soles turned by a hair (Qhull's hardest input): a set that matches the LP (k 4 and 8).

    Near-parallel soles have sliver facets that the constructions round differently, so the
    check is the set's limit along rays, not its rows.
    """
    contacts: list[ContactSurface] = [
        *sole_pair(slope_normal(0.0), (0.0, turn), 0.125, [1.0, 1.0], [1.0, 1.0])
    ]
    load = np.array([0.0, 0.0, 340.0, 0.0, 0.0, 0.0])
    for sides in (4, 8):
        cws = ContactWrenchSet.from_contacts(contacts, sides=sides)
        assert cws.exact
        for d in directions(15, seed=21):
            check_ray_limit(cws.H, cws.h, contacts, sides, load, d)


def test_a_sole_and_a_point_foot_on_one_plane() -> None:
    """The construction takes any two contacts on one normal, here a sole and a point (k 8)."""
    contacts = [
        SoleContact(centre_position=np.array([0.1, 0.1, -0.6]), length=0.2, width=0.07,
                    min_normal_force=20.0, name="sole"),
        PointContact(position=np.array([-0.3, -0.1, -0.6]), friction=0.5,
                     min_normal_force=10.0, name="cane"),
    ]  # fmt: skip
    groups = [c.generators(8) for c in contacts]
    f = np.array([20.0, 10.0])
    dual = dual_facets(groups, f)
    reference = ContactWrenchSet(dual.H, dual.h, np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    assert_same_set(reference, ContactWrenchSet.from_contacts(contacts, sides=8))


def test_contacts_on_different_normals_or_unloaded_are_not_taken() -> None:
    """Two normals, an unloaded contact or three contacts go to the general hulls."""
    a = PointContact(position=np.array([0.2, 0.0, -0.5]), min_normal_force=5.0)
    b = PointContact(position=np.array([-0.2, 0.0, -0.5]), min_normal_force=5.0)
    tilted = PointContact(
        position=np.array([-0.2, 0.0, -0.5]), normal=slope_normal(0.1), min_normal_force=5.0
    )
    unloaded = PointContact(position=np.array([-0.2, 0.0, -0.5]))
    assert shared_normal_pair.applies([a, b])
    assert not shared_normal_pair.applies([a, tilted])
    assert not shared_normal_pair.applies([a, unloaded])
    assert not shared_normal_pair.applies([a, b, b])
