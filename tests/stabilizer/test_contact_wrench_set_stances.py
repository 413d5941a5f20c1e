"""The stances the base evaluator uses, at k 8 with a minimum force, against the contact LP.

(a) G1 on two rectangular soles on flat ground; (b) spot-arm's point feet with the front pair on
a 15 cm step; (c) spot-arm on a 15 deg slope (all feet on one tilted plane); (d) three point feet
(one in swing), on flat ground and on the step. Each set is exact; its limit along random rays
from a standing load is the LP's within 0.5 %, and ``contains`` agrees with the LP on thousands
of wrenches along those rays (a wrench ``w0 + s d`` is producible iff ``s`` is at most the LP's
limit along ``d``, since the set is convex and holds ``w0``).
"""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm.stabilizer import coplanar_points, shared_normal_pair
from steadyarm.stabilizer.contact_surfaces import ContactSurface, PointContact
from steadyarm.stabilizer.contact_wrench_set import ContactWrenchSet
from steadyarm.stabilizer.wrench_polyhedron import dual_facets
from tests.stabilizer.contact_lp import check_ray_limit
from tests.stabilizer.test_contact_wrench_set import (
    SPOT,
    assert_same_set,
    directions,
    pair_higher,
    points_on_slope,
    soles,
)

SIDES = 8
G1_WEIGHT = 340.0  # G1 standing (about 35 kg) [N]
SPOT_WEIGHT = 550.0  # spot-arm standing [N]


def standing_load(contacts: list[ContactSurface], weight: float) -> np.ndarray:
    """The wrench [N, N m] of ``weight`` [N] over the supports' centroid, about the reference."""
    c = np.vstack([s.contact_points() for s in contacts]).mean(axis=0)
    return np.array([0.0, 0.0, weight, c[1] * weight, -c[0] * weight, 0.0])


def three_feet_flat() -> list[ContactSurface]:
    """spot-arm with its rear right foot in swing."""
    return [
        PointContact(position=p, friction=0.6, min_normal_force=15.0, name=f"foot{i}")
        for i, p in enumerate(SPOT[:3])
    ]


STANCES = {
    "a_g1_two_soles_flat": (soles(fmin=15.0), G1_WEIGHT, "pair"),
    "a_g1_two_soles_one_15cm_higher": (soles(fmin=15.0, rise=0.15), G1_WEIGHT, "pair"),
    "b_spot_front_pair_15cm_higher": (pair_higher(), SPOT_WEIGHT, "hull"),
    "c_spot_slope_15deg": (points_on_slope(np.radians(15.0)), SPOT_WEIGHT, "direct"),
    "d_three_feet_flat": (three_feet_flat(), SPOT_WEIGHT, "direct"),
    "d_three_feet_on_the_step": (pair_higher()[1:], SPOT_WEIGHT, "hull"),
}


@pytest.mark.parametrize("name", sorted(STANCES))
def test_stance_is_exact_against_the_contact_force_lp(name: str) -> None:
    """Per-ray limits within 0.5 % of the LP's; ``contains`` agrees on about 2,000 wrenches."""
    contacts, weight, path = STANCES[name]
    load = standing_load(contacts, weight)
    cws = ContactWrenchSet.from_contacts(contacts, sides=SIDES)
    assert cws.exact
    direct = coplanar_points.facets(list(contacts), SIDES)
    assert (direct is not None) == (path == "direct")
    assert shared_normal_pair.applies(contacts) == (path == "pair")
    scales = np.array([0.5, 0.9, 0.98, 0.995, 1.005, 1.02, 1.1, 1.5])
    disagreements = n_inside = n_total = 0
    for d in directions(250, seed=11):
        lp = check_ray_limit(cws.H, cws.h, contacts, SIDES, load, d)
        if np.isinf(lp):
            continue
        inside = cws.contains(load + (scales * lp)[:, None] * d, tol=1e-7)
        disagreements += int(np.sum(inside != (scales <= 1.0)))
        n_inside += int(inside.sum())
        n_total += len(scales)
    assert n_total >= 1800  # rays along which the set is unbounded decide nothing
    assert disagreements == 0
    assert 0.3 * n_total < n_inside < 0.7 * n_total


@pytest.mark.parametrize("rise", [0.0, 0.15])
def test_two_soles_equal_the_dual_hull(rise: float) -> None:
    """The lifted hull finds the same facets as the independent dual hull (k 8)."""
    contacts = soles(fmin=15.0, rise=rise)
    groups = [c.generators(SIDES) for c in contacts]
    f = np.array([c.min_normal_force for c in contacts])
    dual = dual_facets(groups, f)
    reference = ContactWrenchSet(dual.H, dual.h, np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    assert_same_set(reference, ContactWrenchSet.from_contacts(contacts, sides=SIDES))


def test_soles_on_one_slope_take_the_lifted_hull() -> None:
    """Both soles on one 20 deg plane share its normal: exact, equal to the dual hull (k 4)."""
    contacts = soles(np.radians(20.0))
    assert shared_normal_pair.applies(contacts)
    groups = [c.generators(4) for c in contacts]
    f = np.array([c.min_normal_force for c in contacts])
    dual = dual_facets(groups, f)
    reference = ContactWrenchSet(dual.H, dual.h, np.zeros((0, 3)), np.zeros((0, 6)), "exact")
    assert_same_set(reference, ContactWrenchSet.from_contacts(contacts, sides=4))
