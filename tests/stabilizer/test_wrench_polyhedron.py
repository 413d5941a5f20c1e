"""Checks on the hull answers and the facet filter of the wrench polyhedron."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from steadyarm.stabilizer.wrench_polyhedron import _closed, dual_facets, face_rank_filter, support
from tests.stabilizer.test_contact_wrench_set import soles


def test_closed_hull_passes_and_a_dropped_simplex_is_caught() -> None:
    """Every ridge of a triangulated hull is in two simplices; drop one and some are in one."""
    pts = np.random.default_rng(0).normal(size=(40, 5))
    simplices = np.asarray(ConvexHull(pts).simplices)
    assert _closed(simplices, len(pts))
    assert not _closed(simplices[1:], len(pts))
    assert not _closed(simplices[:0], len(pts))


def test_face_rank_filter_keeps_facets_and_drops_lower_faces() -> None:
    """Sums of two facet normals support a ridge or less: filtered out; the facets stay."""
    from steadyarm.stabilizer.contact_wrench_set import ContactWrenchSet

    contacts = soles(fmin=15.0)
    groups = [c.generators(4) for c in contacts]
    f = np.array([c.min_normal_force for c in contacts])
    cws = ContactWrenchSet.from_contacts(contacts, sides=4)
    mixed = cws.H[:-1] + cws.H[1:]
    mixed /= np.linalg.norm(mixed, axis=1, keepdims=True)
    kept = face_rank_filter(np.vstack([cws.H, mixed]), groups, f)
    assert len(kept) == len(cws.H)
    assert np.allclose(kept, cws.H)
    assert np.allclose(support(kept, groups, f), cws.h)


@pytest.mark.parametrize("seed", range(6))
def test_the_pushed_dual_hull_gives_the_merged_dual_hull_s_facets(seed: int) -> None:
    """Feet off one plane: the pushed unmerged dual hull's facets are the merging Qhull's.

    A step under some feet, tilted normals, 3 or 4 feet, k 4 or 8, random frictions and
    minimum forces.
    """
    from steadyarm.stabilizer.contact_surfaces import PointContact

    rng = np.random.default_rng(seed)
    n = 3 + seed % 2
    xy = np.array([[0.3, 0.15], [0.3, -0.15], [-0.3, 0.15], [-0.3, -0.15]])[:n]
    xy = xy + rng.uniform(-0.05, 0.05, size=xy.shape)
    z = -0.45 + np.where(rng.random(n) < 0.5, rng.uniform(0.05, 0.2), 0.0)
    contacts = []
    for i in range(n):
        tilt = rng.normal(scale=0.15, size=2) if seed >= 4 else np.zeros(2)
        normal = np.r_[tilt, 1.0] / np.linalg.norm(np.r_[tilt, 1.0])
        contact = PointContact(
            position=np.r_[xy[i], z[i]],
            normal=normal,
            friction=rng.uniform(0.4, 0.9),
            min_normal_force=rng.uniform(5.0, 20.0),
            name=f"f{i}",
        )
        contacts.append(contact)
    sides = 4 if seed % 3 == 0 else 8
    groups = [c.generators(sides) for c in contacts]
    f = np.array([c.min_normal_force for c in contacts])
    pushed = dual_facets(groups, f, perturbed=True)
    merged = dual_facets(groups, f, None)
    dist = np.abs(pushed.H[:, None, :] - merged.H[None, :, :]).max(axis=2)
    assert len(pushed.H) == len(merged.H)
    assert dist.min(axis=1).max() < 1e-8 and dist.min(axis=0).max() < 1e-8
    assert np.allclose(np.sort(pushed.h), np.sort(merged.h), rtol=1e-9, atol=1e-9)
