r"""Contact surfaces of a standing base: points, spheres and flat rectangular soles.

All contacts derive from :class:`ContactSurface`. Positions are in world axes relative to the
reference point the contact wrench set is taken about [m]; each contact rests on its own ground
plane, given by its unit normal (world axes, pointing out of the ground into the foot), and has
its own Coulomb coefficient and minimum normal force. The friction pyramid of ``sides`` edges is
built about the contact's normal and inscribed in its Coulomb cone: edge :math:`j` is
:math:`n + \mu (\cos\theta_j t_1 + \sin\theta_j t_2)`, :math:`\theta_j = 2\pi j / k`, with
:math:`t_1` the contact's tangent (world x projected on the ground plane unless given) and
:math:`t_2 = n \times t_1`. On flat ground (:math:`n = z`) these are the edges of
:func:`steadyarm.stabilizer.contact_wrench_set.friction_pyramid_edges`.

A contact's generators :math:`[v; p \times v]` (edges at each of its points :math:`p`) have unit
normal force, so its force set is :math:`\{\sum \lambda g : \lambda \ge 0, \sum\lambda \ge
f_{min}\}`: the minimum normal force holds for the whole contact (for a sole, the sum over its
corners, not each corner).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from steadyarm.errors import ConfigError
from steadyarm.spatial import sole_corners

_Z = np.array([0.0, 0.0, 1.0])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis of 3-vectors (broadcast; cheaper than ``np.cross``)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def _vector(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise ConfigError(name, value, f"finite values of shape {shape}")
    arr.setflags(write=False)
    return arr


def _unit_normal(name: str, value: object) -> np.ndarray:
    n = np.array(value, dtype=float)
    norm = math.sqrt(float(n.dot(n))) if n.shape == (3,) else 0.0  # as np.linalg.norm
    if not math.isfinite(norm) or norm < 1e-9:
        raise ConfigError(name, value, "a nonzero 3-vector (world axes)")
    n = n / norm
    if n[2] <= 1e-6:
        raise ConfigError(
            name, value, "a ground normal pointing up (world z > 0): a foot cannot stand on it"
        )
    n.setflags(write=False)
    return n


def tangent_basis(normal: np.ndarray, tangent: np.ndarray | None = None) -> np.ndarray:
    """Rows ``t1, t2`` spanning the ground plane, ``t2 = n x t1``: shape (2, 3).

    ``t1`` is ``tangent`` (world x when None) projected on the plane. Written out on floats
    (3-vectors: NumPy's per-call overhead is most of the cost).
    """
    n0, n1, n2 = np.asarray(normal, dtype=float).tolist()
    t = (1.0, 0.0, 0.0) if tangent is None else np.asarray(tangent, dtype=float).tolist()
    d = t[0] * n0 + t[1] * n1 + t[2] * n2
    a0, a1, a2 = t[0] - d * n0, t[1] - d * n1, t[2] - d * n2
    norm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    if norm < 1e-9:
        a0, a1, a2 = -n1 * n0, 1.0 - n1 * n1, -n1 * n2
        norm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    a0, a1, a2 = a0 / norm, a1 / norm, a2 / norm
    return np.array(
        [[a0, a1, a2], [n1 * a2 - n2 * a1, n2 * a0 - n0 * a2, n0 * a1 - n1 * a0]], dtype=float
    )


def pyramid_edges(normal: np.ndarray, basis: np.ndarray, friction: float, sides: int) -> np.ndarray:
    r"""Pyramid edges about ``normal``, unit normal component, shape (sides, 3) [-]."""
    cos_sin = _unit_circle(sides)  # (sides, 2)
    return np.asarray(normal + friction * (cos_sin @ basis))


@lru_cache(maxsize=16)
def _unit_circle(sides: int) -> np.ndarray:
    """(cos, sin) of the edge angles 2 pi j / sides, shape (sides, 2), read-only."""
    angles = 2.0 * np.pi * np.arange(sides) / sides
    out = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class ContactSurface(ABC):
    """One foot's contact with its ground plane.

    Attributes:
        normal: Unit ground normal, world axes, pointing into the foot [-].
        friction: Coulomb coefficient [-], > 0.
        min_normal_force: Normal force the whole contact keeps [N], >= 0.
        name: Label used in error messages.
    """

    normal: np.ndarray = field(default_factory=lambda: _Z.copy())
    friction: float = 0.6
    min_normal_force: float = 0.0
    name: str = "contact"

    def __post_init__(self) -> None:
        """Validate the shared fields (once, when built)."""
        object.__setattr__(self, "normal", _unit_normal(f"{self.name}.normal", self.normal))
        if not np.isfinite(self.friction) or self.friction <= 0.0:
            raise ConfigError(f"{self.name}.friction", self.friction, "a coefficient > 0 [-]")
        if not np.isfinite(self.min_normal_force) or self.min_normal_force < 0.0:
            raise ConfigError(
                f"{self.name}.min_normal_force", self.min_normal_force, "a force >= 0 [N]"
            )

    @abstractmethod
    def contact_points(self) -> np.ndarray:
        """Points where the contact can push, relative to the reference, shape (m, 3) [m]."""

    @abstractmethod
    def tangent(self) -> np.ndarray:
        """Unit direction of the first pyramid edge's tangential part, shape (3,) [-]."""

    def key(self) -> tuple[object, ...]:
        """What determines this contact's wrenches (kind, points, normal, tangent, mu, f_min).

        Computed once per contact (the contact is immutable), so a cache lookup is cheap.
        """
        cached = self.__dict__.get("_key")
        if cached is None:
            geometry = np.concatenate([self.contact_points().ravel(), self.normal, self.tangent()])
            cached = (
                type(self).__name__,
                geometry.round(12).tobytes(),
                float(self.friction),
                float(self.min_normal_force),
            )
            self.__dict__["_key"] = cached
        return cached

    def _memo(self, name: str, compute: Callable[[], np.ndarray]) -> np.ndarray:
        """``compute()`` once per contact (the contact is immutable), kept read-only."""
        value = self.__dict__.get(name)
        if value is None:
            value = compute()
            value.setflags(write=False)
            self.__dict__[name] = value  # a frozen dataclass: not through __setattr__
        return value

    def plane_basis(self) -> np.ndarray:
        """The pyramid's tangent rows ``t1, t2`` (``t1`` along :meth:`tangent`), (2, 3) [-]."""
        return self._memo("_plane_basis", lambda: tangent_basis(self.normal, self.tangent()))

    def centre(self) -> np.ndarray:
        """Where a preload is applied in the ``reserved`` model: the points' mean [m]."""
        return np.asarray(self.contact_points().mean(axis=0))

    def edges(self, sides: int) -> np.ndarray:
        """Friction pyramid edges about the normal, shape (sides, 3) [-]."""
        return pyramid_edges(self.normal, self.plane_basis(), self.friction, sides)

    def generators(self, sides: int) -> np.ndarray:
        """Wrenches ``[v; p x v]`` of every edge at every point, shape (m * sides, 6).

        Read-only, computed once per ``sides`` (the contact is immutable).
        """
        cache = self.__dict__.setdefault("_generators", {})
        G = cache.get(sides)
        if G is None:
            p = self.contact_points()
            v = self.edges(sides)
            out = np.empty((len(p), len(v), 6))
            out[:, :, :3] = v
            # p x v written out per component (as :func:`cross`), every point with every edge
            px, py, pz = p[:, 0:1], p[:, 1:2], p[:, 2:3]
            vx, vy, vz = v[:, 0], v[:, 1], v[:, 2]
            np.subtract(py * vz, pz * vy, out=out[:, :, 3])
            np.subtract(pz * vx, px * vz, out=out[:, :, 4])
            np.subtract(px * vy, py * vx, out=out[:, :, 5])
            G = out.reshape(-1, 6)
            G.setflags(write=False)
            cache[sides] = G
        return G

    def moved(self, rotation: np.ndarray, offset: np.ndarray) -> ContactSurface:
        """This contact after ``x -> rotation x + offset`` of the whole stance (world axes)."""
        return self._moved(np.asarray(rotation, dtype=float), np.asarray(offset, dtype=float))

    @abstractmethod
    def _moved(self, rotation: np.ndarray, offset: np.ndarray) -> ContactSurface: ...


@dataclass(frozen=True, eq=False)
class PointContact(ContactSurface):
    """A point foot at ``position`` [m] (relative to the reference, world axes).

    Attributes:
        position: Contact point, shape (3,) [m].
        tangent_direction: First pyramid edge's direction (None: world x on the plane).
    """

    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    tangent_direction: np.ndarray | None = None

    def __post_init__(self) -> None:
        """Validate."""
        super().__post_init__()
        object.__setattr__(self, "position", _vector(f"{self.name}.position", self.position, (3,)))

    def contact_points(self) -> np.ndarray:
        """The point, shape (1, 3) [m]."""
        return self.position[None, :]

    def tangent(self) -> np.ndarray:
        """The first edge's tangential direction [-]."""
        return self._memo("_tangent", lambda: tangent_basis(self.normal, self.tangent_direction)[0])

    def _moved(self, rotation: np.ndarray, offset: np.ndarray) -> PointContact:
        return PointContact(
            normal=rotation @ self.normal, friction=self.friction,
            min_normal_force=self.min_normal_force, name=self.name,
            position=rotation @ self.position + offset, tangent_direction=rotation @ self.tangent(),
        )  # fmt: skip


@dataclass(frozen=True, eq=False)
class SphereContact(ContactSurface):
    """A sphere foot of ``radius`` [m] centred at ``centre_position`` [m].

    It touches its ground plane at the lowest point towards the ground,
    ``centre_position - radius * normal``.

    Attributes:
        centre_position: Sphere centre, relative to the reference, world axes, shape (3,) [m].
        radius: Sphere radius [m], > 0.
        tangent_direction: First pyramid edge's direction (None: world x on the plane).
    """

    centre_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 0.0
    tangent_direction: np.ndarray | None = None

    def __post_init__(self) -> None:
        """Validate."""
        super().__post_init__()
        object.__setattr__(
            self,
            "centre_position",
            _vector(f"{self.name}.centre_position", self.centre_position, (3,)),
        )
        if not np.isfinite(self.radius) or self.radius < 0.0:
            raise ConfigError(f"{self.name}.radius", self.radius, "a radius >= 0 [m]")

    def contact_points(self) -> np.ndarray:
        """The touching point, shape (1, 3) [m]."""
        return self._memo(
            "_points", lambda: np.asarray(self.centre_position - self.radius * self.normal)[None, :]
        )

    def tangent(self) -> np.ndarray:
        """The first edge's tangential direction [-]."""
        return self._memo("_tangent", lambda: tangent_basis(self.normal, self.tangent_direction)[0])

    def _moved(self, rotation: np.ndarray, offset: np.ndarray) -> SphereContact:
        return SphereContact(
            normal=rotation @ self.normal, friction=self.friction,
            min_normal_force=self.min_normal_force, name=self.name,
            centre_position=rotation @ self.centre_position + offset, radius=self.radius,
            tangent_direction=rotation @ self.tangent(),
        )  # fmt: skip


@dataclass(frozen=True, eq=False)
class SoleContact(ContactSurface):
    """A flat rectangular sole lying on its ground plane.

    The sole frame's z axis is the ground normal (``normal`` is ignored and set from
    ``rotation``); its x axis runs along the length and is also the first pyramid edge's
    direction, so ``sides`` 4 gives the pyramid aligned with the sole's edges.

    Attributes:
        centre_position: Sole centre, relative to the reference, world axes, shape (3,) [m].
        rotation: Sole frame to world axes, columns x (length), y (width), z (normal), (3, 3).
        length: Extent along the sole's x [m], > 0.
        width: Extent along the sole's y [m], > 0.
        pyramid_angle: First pyramid edge's angle from the sole's x axis, about the normal
            [rad] (pi/4 with ``sides`` 4 gives the pyramid ``|f_x|, |f_y| <= mu f_z / sqrt 2``).
    """

    centre_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    length: float = 0.0
    width: float = 0.0
    pyramid_angle: float = 0.0

    def __post_init__(self) -> None:
        """Validate (the normal is the sole frame's z)."""
        R = _vector(f"{self.name}.rotation", self.rotation, (3, 3))
        if np.max(np.abs(R.T @ R - np.eye(3))) > 1e-6 or np.linalg.det(R) < 0.0:
            raise ConfigError(f"{self.name}.rotation", self.rotation, "a rotation matrix")
        object.__setattr__(self, "rotation", R)
        object.__setattr__(self, "normal", R[:, 2])
        super().__post_init__()
        object.__setattr__(
            self,
            "centre_position",
            _vector(f"{self.name}.centre_position", self.centre_position, (3,)),
        )
        for attr in ("length", "width"):
            value = getattr(self, attr)
            if not np.isfinite(value) or value <= 0.0:
                raise ConfigError(f"{self.name}.{attr}", value, "a length > 0 [m]")

    def contact_points(self) -> np.ndarray:
        """The 4 corners, shape (4, 3) [m]."""
        return self._memo(
            "_points",
            lambda: sole_corners(self.centre_position, self.rotation, self.length, self.width),
        )

    def tangent(self) -> np.ndarray:
        """The sole's x axis turned by ``pyramid_angle`` about its normal [-]."""
        return self._memo("_tangent", self._turned_x)

    def _turned_x(self) -> np.ndarray:
        c, s = np.cos(self.pyramid_angle), np.sin(self.pyramid_angle)
        return np.asarray(c * self.rotation[:, 0] + s * self.rotation[:, 1])

    def centre(self) -> np.ndarray:
        """The sole's centre [m]."""
        return self.centre_position

    def _moved(self, rotation: np.ndarray, offset: np.ndarray) -> SoleContact:
        return SoleContact(
            friction=self.friction, min_normal_force=self.min_normal_force, name=self.name,
            centre_position=rotation @ self.centre_position + offset,
            rotation=rotation @ self.rotation, length=self.length, width=self.width,
            pyramid_angle=self.pyramid_angle,
        )  # fmt: skip


def slope_normal(angle: float, azimuth: float = 0.0) -> np.ndarray:
    """Unit normal of a plane tilted by ``angle`` [rad] about the horizontal axis at ``azimuth``.

    The ground rises towards ``azimuth + pi`` (world angle about z [rad]); 0 gives world z.
    """
    return np.array(
        [np.sin(angle) * np.cos(azimuth), np.sin(angle) * np.sin(azimuth), np.cos(angle)]
    )


def stance_generators(contacts: Sequence[ContactSurface], sides: int) -> list[np.ndarray]:
    """Each contact's :meth:`ContactSurface.generators`, the ones not yet cached built together.

    The same wrenches as one contact at a time (the same operations, on every contact's
    points at once): a new stance costs a few array operations, not a few per contact.
    """
    todo = [c for c in contacts if sides not in c.__dict__.get("_generators", ())]
    if len(todo) > 1:
        normals = np.array([c.normal for c in todo])  # (c, 3)
        mu = np.array([c.friction for c in todo])
        bases = np.array([c.plane_basis() for c in todo])  # (c, 2, 3)
        V = normals[:, None, :] + mu[:, None, None] * (_unit_circle(sides) @ bases)  # (c, k, 3)
        points = [c.contact_points() for c in todo]
        counts = [len(p) for p in points]
        P = np.vstack(points)  # (M, 3)
        Vp = V[np.repeat(np.arange(len(todo)), counts)]  # (M, k, 3): each point's edges
        out = np.empty((len(P), sides, 6))
        out[:, :, :3] = Vp
        px, py, pz = P[:, 0:1], P[:, 1:2], P[:, 2:3]
        vx, vy, vz = Vp[:, :, 0], Vp[:, :, 1], Vp[:, :, 2]
        np.subtract(py * vz, pz * vy, out=out[:, :, 3])
        np.subtract(pz * vx, px * vz, out=out[:, :, 4])
        np.subtract(px * vy, py * vx, out=out[:, :, 5])
        start = 0
        for c, m in zip(todo, counts, strict=True):
            G = out[start : start + m].reshape(-1, 6)
            G.setflags(write=False)
            c.__dict__.setdefault("_generators", {})[sides] = G
            start += m
    return [c.generators(sides) for c in contacts]
