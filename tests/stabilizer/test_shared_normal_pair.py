"""Two loaded contacts on one ground normal: the lifted hull against the dual hull."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from steadyarm.stabilizer import shared_normal_pair
from steadyarm.stabilizer.contact_surfaces import PointContact, SoleContact, slope_normal
from steadyarm.stabilizer.contact_wrench_set import ContactWrenchSet
from steadyarm.stabilizer.wrench_polyhedron import dual_facets, support
from tests.stabilizer.test_contact_wrench_set import assert_same_set


def frame(normal: np.ndarray, yaw: float) -> np.ndarray:
    """A rotation whose z is ``normal``, turned by ``yaw`` about it."""
    t = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    x = t - (t @ normal) * normal
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(normal, x), normal], axis=1)


@settings(max_examples=8, deadline=None)
@given(
    tilt=st.one_of(st.just(0.0), st.floats(np.radians(2.0), np.radians(20.0))),
    azimuth=st.floats(-np.pi, np.pi),
    yaws=st.lists(st.floats(-0.6, 0.6), min_size=2, max_size=2),
    rise=st.floats(-0.2, 0.2),
    friction=st.lists(st.floats(0.3, 1.0), min_size=2, max_size=2),
    fmin=st.lists(st.floats(1.0, 40.0), min_size=2, max_size=2),
)
def test_random_sole_pairs_equal_the_dual_hull(
    tilt: float,
    azimuth: float,
    yaws: list[float],
    rise: float,
    friction: list[float],
    fmin: list[float],
) -> None:
    """Soles turned, one raised along the normal, on one tilted plane: the same facets (k 4)."""
    n = slope_normal(tilt, azimuth)
    contacts = [
        SoleContact(
            centre_position=np.array([0.03 * s, 0.11 * s, -0.7]) + (rise if s > 0 else 0.0) * n,
            rotation=frame(n, yaw), length=0.22, width=0.08, friction=mu,
            min_normal_force=f, name=f"sole{s}",
        )
        for s, yaw, mu, f in zip((1, -1), yaws, friction, fmin, strict=True)
    ]  # fmt: skip
    assert shared_normal_pair.applies(contacts)
    groups = [c.generators(4) for c in contacts]
    f = np.array(fmin)
    dual = dual_facets(groups, f)
    reference = ContactWrenchSet(dual.H, dual.h, np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    H = shared_normal_pair.facets(groups, n)
    lifted = ContactWrenchSet(H, support(H, groups, f), np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    assert_same_set(reference, lifted)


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
