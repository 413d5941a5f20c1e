"""Contact surfaces: where each kind touches, its pyramid, and its checks."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.stabilizer.contact_surfaces import (
    PointContact,
    SoleContact,
    SphereContact,
    slope_normal,
    stance_generators,
)
from steadyarm.stabilizer.contact_wrench_set import ContactWrenchSet, friction_pyramid_edges


def test_sphere_touches_at_its_lowest_point_towards_the_ground() -> None:
    """A sphere's contact point is its centre minus radius along the ground normal."""
    n = slope_normal(np.radians(15.0))
    sphere = SphereContact(centre_position=np.array([0.3, 0.1, -0.5]), radius=0.04, normal=n)
    assert np.allclose(sphere.contact_points(), [np.array([0.3, 0.1, -0.5]) - 0.04 * n])


def test_sole_corners_lie_on_its_plane_at_half_length_and_width() -> None:
    """A sole's 4 corners are centre +- L/2 x +- W/2 y of its frame, on the ground plane."""
    c, s = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    sole = SoleContact(
        centre_position=np.array([0.0, 0.1, -0.7]), rotation=R, length=0.2, width=0.07
    )
    corners = sole.contact_points() - sole.centre_position
    assert np.allclose(corners @ sole.normal, 0.0)
    assert np.allclose(np.sort(np.abs(corners @ R[:, 0])), 0.1)
    assert np.allclose(np.sort(np.abs(corners @ R[:, 1])), 0.035)
    assert np.allclose(sole.normal, R[:, 2])


def test_pyramid_edges_have_unit_normal_part_and_friction_tangential_part() -> None:
    """Each edge is n + mu t with t a unit tangent: the pyramid is inscribed in the cone."""
    n = slope_normal(np.radians(12.0), azimuth=0.7)
    edges = PointContact(normal=n, friction=0.45).edges(8)
    assert np.allclose(edges @ n, 1.0)
    assert np.allclose(np.linalg.norm(edges - n, axis=1), 0.45)


def test_flat_point_pyramid_is_todays() -> None:
    """On flat ground a point contact's edges are :func:`friction_pyramid_edges`."""
    assert np.allclose(PointContact(friction=0.6).edges(8), friction_pyramid_edges(0.6, 8))


def test_a_soles_minimum_force_holds_for_the_whole_sole() -> None:
    """A sole's f_min bounds its total normal force, not each corner's (4 f_min)."""
    sole = SoleContact(length=0.2, width=0.07, min_normal_force=40.0)
    other = SoleContact(centre_position=np.array([0.0, -0.2, 0.0]), length=0.2, width=0.07)
    cws = ContactWrenchSet.from_contacts([sole, other], sides=8)
    # the least total vertical force the pair can hold is 40 N
    down = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    row = np.flatnonzero(np.all(np.isclose(cws.H, down, atol=1e-9), axis=1))
    assert len(row) == 1
    assert cws.h[row[0]] == pytest.approx(-40.0)


def test_moved_rotates_and_translates_every_field() -> None:
    """``moved`` applies x -> R x + t to positions and R to normals and tangents."""
    c, s = np.cos(1.1), np.sin(1.1)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    t = np.array([0.1, -0.2, 0.05])
    sole = SoleContact(centre_position=np.array([0.2, 0.1, -0.7]), length=0.2, width=0.07)
    moved = sole.moved(R, t)
    assert np.allclose(moved.contact_points(), sole.contact_points() @ R.T + t)
    assert np.allclose(moved.edges(4), sole.edges(4) @ R.T)


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: PointContact(normal=np.array([0.0, 0.0, -1.0]), name="fl"), "fl.normal"),
        (lambda: PointContact(normal=np.array([1.0, 0.0, 0.0]), name="fl"), "fl.normal"),
        (lambda: PointContact(friction=0.0, name="fr"), "fr.friction"),
        (lambda: SphereContact(radius=-0.1, name="hl"), "hl.radius"),
        (lambda: SoleContact(length=0.2, width=0.0, name="left"), "left.width"),
        (lambda: SoleContact(length=0.2, width=0.1, min_normal_force=-1.0, name="left"),
         "left.min_normal_force"),
        (lambda: SoleContact(length=0.2, width=0.1, rotation=np.diag([1.0, 1.0, -1.0]),
                             name="right"), "right.rotation"),
    ],
)  # fmt: skip
def test_bad_contacts_are_config_errors_naming_the_contact(
    make: Callable[[], object], field: str
) -> None:
    """Each invalid field raises a ConfigError that names the contact and the field."""
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        make()


def test_a_stance_built_together_has_each_contact_s_own_generators() -> None:
    """``stance_generators`` (one batch) gives every contact exactly its ``generators``."""
    R = np.array([[np.cos(0.2), -np.sin(0.2), 0.0], [np.sin(0.2), np.cos(0.2), 0.0], [0, 0, 1]])

    def stance() -> list:
        return [
            SoleContact(centre_position=np.array([0.02, 0.1, -0.7]), rotation=R, length=0.2,
                        width=0.07, friction=0.6, min_normal_force=20.0, pyramid_angle=0.3),
            PointContact(position=np.array([0.3, -0.1, -0.6]), normal=slope_normal(0.2, 1.0),
                         friction=0.5, tangent_direction=np.array([0.3, 1.0, 0.0])),
            SphereContact(centre_position=np.array([-0.3, -0.1, -0.65]), radius=0.02,
                          normal=slope_normal(0.1), friction=0.7),
        ]  # fmt: skip

    for sides in (3, 4, 8):
        together, alone = stance(), stance()
        batch = stance_generators(together, sides)
        for c, G, one in zip(together, batch, alone, strict=True):
            assert np.array_equal(G, one.generators(sides))
            assert c.generators(sides) is G  # cached on the contact, read-only
            assert not G.flags.writeable
