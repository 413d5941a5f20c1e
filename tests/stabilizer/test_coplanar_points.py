"""The direct enumeration of coplanar point feet: the compiled kernel against the NumPy code.

Both backends must give the same facet set (same count, each row within 1e-9) on random stances
(3 and 4 feet, k 4, 8 and 16, a friction per foot, flat and tilted planes, random pyramid
orientations) and on near-degenerate ones (three feet nearly on a line, two feet very close,
down to 1e-6 m, and exactly so). Closer than that, the candidates' roundoff grows as 1e-16 over
the gap: both backends then give the same set within 1e-7 (a few facets within 1e-8 of each
other are merged by one and not by the other, so the counts may differ).
"""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm import kernels
from steadyarm.errors import ConfigError
from steadyarm.stabilizer import coplanar_points
from steadyarm.stabilizer.contact_surfaces import ContactSurface, PointContact

needs_kernels = pytest.mark.skipif(kernels.built is None, reason="kernels not built")


def plane(tilt: float, azimuth: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit normal of a plane tilted by ``tilt`` [rad] towards ``azimuth`` [rad], and a basis."""
    n = np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), np.cos(tilt)])
    t1 = np.cross(n, [0.3, 1.0, 0.1])
    t1 /= np.linalg.norm(t1)
    return n, t1, np.cross(n, t1)


def feet_on_plane(rng: np.random.Generator, xy: np.ndarray, tilt: float) -> list[ContactSurface]:
    """Point feet at plane coordinates ``xy`` (n, 2) [m], the plane 0.4 m below the reference."""
    n, t1, t2 = plane(tilt, float(rng.uniform(-np.pi, np.pi)))
    height = float(rng.uniform(0.2, 0.6))
    return [
        PointContact(
            position=-height * n + p[0] * t1 + p[1] * t2,
            normal=n,
            friction=float(rng.uniform(0.2, 1.2)),
            min_normal_force=10.0,
            tangent_direction=rng.normal(size=3),
        )
        for p in xy
    ]


def random_stance(rng: np.random.Generator, feet: int, tilt: float) -> list[ContactSurface]:
    """Feet spread around the origin at random (as legs are: one per quadrant-ish)."""
    angles = 2.0 * np.pi * (np.arange(feet) + rng.uniform(-0.35, 0.35, feet)) / feet
    radii = rng.uniform(0.15, 0.5, feet)
    xy = np.stack([radii * np.cos(angles), 0.7 * radii * np.sin(angles)], axis=1)
    return feet_on_plane(rng, xy + rng.uniform(-0.1, 0.1, 2), tilt)


def assert_same_rows(A: np.ndarray, B: np.ndarray, tol: float = 1e-9) -> None:
    """Same number of rows, each row of A within tol of its own row of B."""
    assert A.shape == B.shape
    if len(A) == 0:
        return
    order_a = np.lexsort(np.round(A, 6).T[::-1])
    order_b = np.lexsort(np.round(B, 6).T[::-1])
    A, B = A[order_a], B[order_b]
    dist = np.abs(A[:, None, :] - B[None, :, :]).max(axis=2)
    nearest = dist.argmin(axis=1)
    assert len(np.unique(nearest)) == len(A), "rows matched twice"
    assert dist[np.arange(len(A)), nearest].max() <= tol


def hausdorff(A: np.ndarray, B: np.ndarray) -> float:
    """Largest distance (max norm) from a row of either set to the nearest row of the other."""
    dist = np.abs(A[:, None, :] - B[None, :, :]).max(axis=2)
    return float(max(dist.min(axis=1).max(), dist.min(axis=0).max()))


def both(contacts: list[ContactSurface], sides: int) -> tuple[np.ndarray, np.ndarray]:
    fast = coplanar_points.facets(contacts, sides, backend="compiled")
    ref = coplanar_points.facets(contacts, sides, backend="numpy")
    assert fast is not None and ref is not None
    return fast, ref


@needs_kernels
@pytest.mark.parametrize("feet", [3, 4])
@pytest.mark.parametrize("sides", [4, 8, 16])
def test_compiled_matches_numpy_on_random_stances(feet: int, sides: int) -> None:
    rng = np.random.default_rng(100 * feet + sides)
    trials = 6 if sides < 16 else 2
    for trial in range(trials):
        tilt = 0.0 if trial % 2 == 0 else float(rng.uniform(0.05, 0.5))
        contacts = random_stance(rng, feet, tilt)
        fast, ref = both(contacts, sides)
        assert len(ref) >= 2 * feet  # a bounded set of a real stance
        assert_same_rows(fast, ref)
        # unit rows in the polar cone of the generators
        G = np.concatenate([c.generators(sides) for c in contacts])
        assert np.allclose(np.linalg.norm(fast, axis=1), 1.0)
        assert (fast @ G.T).max() <= 1e-9


NEAR_DEGENERATE = {
    # the third foot `d` off the line through the first two
    "three feet nearly on a line": (
        lambda d: np.array([[-0.3, 0.0], [0.3, 0.0], [0.05, d], [0.0, -0.25]]),
        ((3, 8), (4, 4), (3, 3), (4, 6)),
        7,
    ),
    # the second foot `d` from the first
    "two feet very close": (
        lambda d: np.array([[0.3, 0.2], [0.3 + d, 0.2 + d / 2], [-0.3, 0.15], [-0.25, -0.2]]),
        ((3, 8), (4, 8), (3, 3), (4, 5)),
        8,
    ),
}


@needs_kernels
@pytest.mark.parametrize("d", [1e-3, 1e-6, 0.0, 1e-8])
@pytest.mark.parametrize("layout", sorted(NEAR_DEGENERATE))
def test_compiled_matches_numpy_near_degenerate_feet(layout: str, d: float) -> None:
    """The same rows from 1e-6 m up and exactly 0; below, within 1e-7 (near-duplicates)."""
    positions, cases, seed = NEAR_DEGENERATE[layout]
    rng = np.random.default_rng(seed)
    for feet, sides in cases:
        contacts = feet_on_plane(rng, positions(d)[:feet], float(rng.uniform(0.0, 0.4)))
        fast, ref = both(contacts, sides)
        if d == 0.0 or d >= 1e-6:
            assert_same_rows(fast, ref)
        else:
            assert hausdorff(fast, ref) <= 1e-7


@needs_kernels
def test_one_and_two_feet_match_numpy() -> None:
    rng = np.random.default_rng(12)
    for feet in (1, 2):
        fast, ref = both(random_stance(rng, 4, 0.2)[:feet], 8)
        assert len(ref) == 2 * (feet - 1)  # two feet: tipping about their line only
        assert_same_rows(fast, ref)


def test_not_coplanar_is_none_on_both_backends() -> None:
    rng = np.random.default_rng(9)
    contacts = random_stance(rng, 4, 0.0)
    raised = PointContact(position=contacts[0].contact_points()[0] + np.array([0.0, 0.0, 0.05]))
    for backend in kernels.available():
        assert coplanar_points.facets([raised, *contacts[1:]], 8, backend=backend) is None
        assert coplanar_points.facets(random_stance(rng, 4, 0.0) * 2, 8, backend=backend) is None


def test_backend_names_are_checked() -> None:
    contacts = random_stance(np.random.default_rng(10), 3, 0.0)
    with pytest.raises(ConfigError):
        coplanar_points.facets(contacts, 8, backend="fortran")


@needs_kernels
def test_auto_uses_the_kernel_unless_opted_out(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[int] = []
    kernel = kernels.built.coplanar_facets  # type: ignore[union-attr]

    def counted(*args: object) -> object:
        calls.append(1)
        return kernel(*args)

    monkeypatch.setattr(kernels.built, "coplanar_facets", counted)
    contacts = random_stance(np.random.default_rng(11), 4, 0.2)
    monkeypatch.setenv("STEADYARM_NO_KERNELS", "0")
    fast = coplanar_points.facets(contacts, 8)
    assert calls == [1]
    monkeypatch.setenv("STEADYARM_NO_KERNELS", "1")
    ref = coplanar_points.facets(contacts, 8)
    assert calls == [1]
    assert fast is not None and ref is not None
    assert_same_rows(fast, ref)
