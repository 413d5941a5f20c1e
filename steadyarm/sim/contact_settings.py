"""Recommended MuJoCo contact settings for a legged robot that must not creep under a side load.

MuJoCo's contacts are soft: with its defaults a foot loaded sideways below the friction limit
still slides slowly, as if the friction coefficient were lower, and a base limiter then looks
as if it failed. :func:`apply_recommended` sets the three solver options that remove the creep,
on a compiled ``mujoco.MjModel`` (a user's own loop) or on a ``mujoco.MjSpec`` before it is
compiled (what :func:`~steadyarm.sim.build_scene` does, so the simulation uses the same ones).

Measured by ``benchmarks/mujoco_creep.py``: spot-arm standing (the simulation's scene and stance
controller, friction 0.6, the Spot MJCF's soft feet), the hand pushed sideways for 4 s; mean
creep speed of the four feet over the last 3 s [cm/s]:

============================  ===============  ===============
settings                      0.25 ``mu m g``  0.40 ``mu m g``
============================  ===============  ===============
MuJoCo's defaults             25               40
noslip only (pyramidal)       0.0002           24
elliptic + impratio 100       0.09             0.14
elliptic only                 11               18
recommended (all three)       0.0003           0.0003
============================  ===============  ===============

No setting alone is enough at both loads: elliptic cones with impratio leave a creep of about
1 mm/s, and noslip alone holds at 0.25 but slides at 0.4 because of the pyramidal cone (its feet
ran at tangential / normal = 0.424 = 0.6 / sqrt 2, the pyramid's limit between its edges).
How much a model creeps with the defaults depends on its contacts' softness (``solimp``,
``solref``): a 10 kg box on the Spot feet's contact parameters creeps 0.35 cm/s at 0.25
``mu m g``, on MuJoCo's default ones 0.05 cm/s (the box of ``tests/sim/test_contact_settings.py``).

Which geoms touch the ground is set here too (:func:`keep_off_ground`): the quasi-static model
supports the robot on its configured feet only, so in the simulation only the configured feet's
geoms meet the floor. The robot's other collision shapes (a humanoid's sole spheres beside the
configured sole points, wheel cylinders, knees, the body) pass through it, and still meet the
task's objects and each other as the description says. One source of truth for the support: the
robot config's ``feet``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import mujoco

from steadyarm.validation import finite_float, integer

GROUND_BIT = 1 << 3
"""Collision bit of the ground: the floor (and any ground geometry a scene adds) has only this
``conaffinity`` and no ``contype``; a configured foot has it in its ``contype``; no other geom of
the robot has it. MuJoCo collides two geoms when ``contype`` of one and ``conaffinity`` of the
other share a bit, so the ground meets the feet and nothing else of the robot (the task's
objects use bit 4, :mod:`steadyarm.sim.tasks`)."""

NOSLIP_ITERATIONS = 10
"""Noslip solver iterations :func:`apply_recommended` sets unless told otherwise [-]."""
IMPRATIO = 100.0
"""Ratio of friction to normal contact impedance :func:`apply_recommended` sets [-]."""


@dataclass(frozen=True)
class ContactSettings:
    """The MuJoCo solver options that decide whether a loaded foot creeps.

    Attributes:
        noslip_iterations: Iterations of MuJoCo's noslip solver (``opt.noslip_iterations``;
            MuJoCo's default 0 = off) [-]. After the main solver, it recomputes the friction
            forces alone with hard (non-soft) constraints, so a contact below its friction limit
            does not slide; the normal forces keep their softness. On spot-arm standing it
            costs about 4 us of a 21 us ``mj_step``.
        elliptic_cone: Use elliptic friction cones (``opt.cone``; MuJoCo's default is
            pyramidal). The elliptic cone is the Coulomb cone the quasi-static model's
            friction pyramid is inscribed in. MuJoCo's pyramid has its edges on the two tangent
            axes, so between them it holds only ``mu / sqrt(2)``: a foot loaded on a diagonal
            slides at 0.71 of the friction limit, noslip or not.
        impratio: Ratio of the frictional to the normal constraint impedance (``opt.impratio``;
            MuJoCo's default 1) [-]. Above 1 the friction directions are stiffer than the normal
            one, so less slip is traded for friction force, without raising the friction
            coefficient (MuJoCo Menagerie's quadrupeds use 100).
    """

    noslip_iterations: int = NOSLIP_ITERATIONS
    elliptic_cone: bool = True
    impratio: float = IMPRATIO

    def __post_init__(self) -> None:
        integer("noslip_iterations", self.noslip_iterations, minimum=0)
        finite_float("impratio", self.impratio, positive=True)

    def apply(self, target: mujoco.MjModel | mujoco.MjSpec) -> None:
        """Write these options to a compiled model's ``opt`` or a spec's ``option``.

        Args:
            target: A ``mujoco.MjModel`` (takes effect at the next step) or a ``mujoco.MjSpec``
                (takes effect when compiled).
        """
        opt = target.opt if isinstance(target, mujoco.MjModel) else target.option
        opt.noslip_iterations = self.noslip_iterations
        cone = (
            mujoco.mjtCone.mjCONE_ELLIPTIC
            if self.elliptic_cone
            else mujoco.mjtCone.mjCONE_PYRAMIDAL
        )
        opt.cone = cone
        opt.impratio = self.impratio


RECOMMENDED = ContactSettings()
"""Noslip 10 iterations, elliptic cones, impratio 100: what the simulation uses."""

MUJOCO_DEFAULTS = ContactSettings(
    noslip_iterations=int(mujoco.MjOption().noslip_iterations),
    elliptic_cone=int(mujoco.MjOption().cone) == int(mujoco.mjtCone.mjCONE_ELLIPTIC),
    impratio=float(mujoco.MjOption().impratio),
)
"""MuJoCo's own defaults (read from ``mujoco.MjOption()``), for comparison."""


def apply_recommended(
    target: mujoco.MjModel | mujoco.MjSpec, *, noslip_iterations: int = NOSLIP_ITERATIONS
) -> None:
    """Set the recommended contact options (:data:`RECOMMENDED`) on a model or a spec.

    Only solver options change; the geoms (friction coefficients, ``condim``, ``solref``,
    ``solimp``) stay as the model has them.

    Args:
        target: A compiled ``mujoco.MjModel`` or a ``mujoco.MjSpec`` not yet compiled.
        noslip_iterations: Noslip solver iterations [-]; 10 removes the creep (0 turns the
            noslip solver off, e.g. to measure the creep).

    Raises:
        ConfigError: ``noslip_iterations`` is not an integer >= 0.
    """
    ContactSettings(noslip_iterations=noslip_iterations).apply(target)


def make_ground(geom: mujoco.MjsGeom) -> None:
    """Make ``geom`` (of a spec, before compiling) ground: it meets the configured feet only."""
    geom.contype, geom.conaffinity = 0, GROUND_BIT


def keep_off_ground(robot_geoms: Iterable[mujoco.MjsGeom], foot_names: Iterable[str]) -> None:
    """Let only the configured feet of the robot's geoms touch the ground (:data:`GROUND_BIT`).

    The other bits of every geom are kept, so the description's own contacts (self-collision,
    the task's objects) are unchanged.

    Args:
        robot_geoms: Every geom of the robot, in a spec before compiling.
        foot_names: Names of the configured feet's contact geoms.
    """
    feet = set(foot_names)
    for g in robot_geoms:
        if g.name in feet:
            g.contype = g.contype | GROUND_BIT
        else:
            g.contype = g.contype & ~GROUND_BIT
            g.conaffinity = g.conaffinity & ~GROUND_BIT
