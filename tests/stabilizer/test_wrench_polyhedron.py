"""Checks on the hull answers and the facet filter of the wrench polyhedron."""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from steadyarm.stabilizer.wrench_polyhedron import _closed, face_rank_filter, support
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
