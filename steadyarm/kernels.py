"""Arithmetic backends, chosen by name: ``"compiled"``, ``"numpy"`` or ``"auto"``.

``steadyarm._kernels`` is a small C extension, built at install time when a C compiler is
present (see ``setup.py``; the maths is in ``steadyarm/csrc``, bound by a thin layer). Each
kernel does in one call the same arithmetic as a NumPy reference in the package. Most are the
1 kHz path's: the arm limiter's input check, the momentum observer's step, the contact
detector's latches, the model rows and task limit of
:class:`~steadyarm.limiter.torque_rows.TorqueRows`, the coarse step, the free-motion limit and
the Euclidean active-set step of the high-speed adjuster (alone, or with the rows and the stored
optimum's choice in the same call: the Euclidean tick). The tick is made of many tiny array
operations, each costing NumPy about a microsecond of call overhead; the kernels remove that
overhead, not any approximation. Where a kernel does not apply (more than six joints, a
singular case) the NumPy code runs, about 5x slower. The tick's rigid-body terms (end-effector
point and Jacobian, centre of gravity, g(q), the arm rows of M and C dq + g) come from the
``rigid_body_*`` kernels through :class:`~steadyarm.robot.tick_dynamics.TickDynamics`, whose
reference is Pinocchio itself.

The others are the base rate's, a new stance's contact wrench set (a cold build):
``coplanar_facets``, the direct facet enumeration of up to 4 point feet on one plane
(:func:`steadyarm.stabilizer.coplanar_points.facets`), which makes the same candidates and tests
as the NumPy code (rows equal up to roundoff, not always in the same order); and the two-sole
hull's refit and checks (``null_directions``, ``face_rank``, ``first_rows``,
``ridges_paired``, ``row_max``: :mod:`steadyarm.stabilizer.perturbed_hull`,
:mod:`~steadyarm.stabilizer.shared_normal_pair`, ``wrench_polyhedron.face_rank_filter``), each
giving its NumPy reference's answer bit for bit, or leaving an undecided case to it. They
allocate their scratch and may release the GIL while they run.

Every class with a kernel takes ``backend`` (the ``backend`` field of
:class:`~steadyarm.params.LimiterParams`) and calls :func:`resolve` once, when it is built
(``coplanar_points.facets`` takes ``backend`` too, default ``"auto"``, resolved each call):
``"numpy"`` uses the reference code, ``"compiled"`` the kernels (an error where they are not
built), ``"auto"`` the kernels where built unless the environment variable
``STEADYARM_NO_KERNELS`` is set to anything but ``0``.
"""

from __future__ import annotations

import os
from types import ModuleType

from steadyarm.errors import ConfigError, SolverNotFound

BACKENDS = ("auto", "numpy", "compiled")


def _load() -> ModuleType | None:
    try:
        from steadyarm import _kernels
    except ImportError:
        return None
    return _kernels


built: ModuleType | None = _load()
"""The kernel module where it was built, whatever the environment says."""


def available() -> tuple[str, ...]:
    """The backends that can be had here (``"numpy"`` always)."""
    return ("numpy", "compiled") if built is not None else ("numpy",)


def resolve(backend: str) -> ModuleType | None:
    """The kernel module for ``backend``, or None for the NumPy code.

    Raises:
        ConfigError: Unknown name.
        SolverNotFound: ``"compiled"`` where the extension was not built.
    """
    if backend == "numpy":
        return None
    if backend == "compiled":
        if built is None:
            raise SolverNotFound(
                "backend 'compiled': steadyarm._kernels was not built (install with a C "
                "compiler, e.g. gcc, then reinstall steadyarm); backends here: numpy"
            )
        return built
    if backend == "auto":
        if os.environ.get("STEADYARM_NO_KERNELS", "") not in ("", "0"):
            return None
        return built
    raise ConfigError("backend", backend, f"one of {', '.join(BACKENDS)}")
