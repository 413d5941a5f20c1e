"""Compose a Unitree Go2 with a Unitree Z1 arm on its trunk: one URDF and its steadyarm YAML.

Run ``python examples/go2_z1.py OUT_DIR`` to write ``OUT_DIR/go2_z1.urdf`` and
``OUT_DIR/go2_z1.yaml``; then, for example::

    steadyarm model --robot OUT_DIR/go2_z1.urdf --config OUT_DIR/go2_z1.yaml --json

Both descriptions come from the installed example-robot-data package
(``go2_description/urdf/go2.urdf``, ``z1_description/urdf/z1.urdf``). Their folders' README.md
give both as MPL-2.0 (Unitree's ``unitree_ros``). This script only reads them and writes the
composed file where the caller asks; it copies none of their files into this repository. The
composed URDF is a modified copy of those files: whoever passes it on keeps it under MPL-2.0.

What the composition changes, and why:

* The Z1's ``world`` link and ``base_static_joint`` go; a fixed joint ``z1_mount`` bolts its
  ``link00`` on top of the Go2's trunk, near the front (:data:`MOUNT_XYZ`).
* Every ``<visual>`` and every mesh ``<collision>`` is dropped: Pinocchio needs none of them
  here, and MuJoCo cannot read the Collada visuals (and keeps only the file name of a mesh
  path, so ``package://`` paths would not resolve either). The Z1's primitive cylinders stay.
* Each Go2 foot's convex mesh becomes a sphere of :data:`FOOT_RADIUS` at the foot frame: the
  one contact shape of the legs, the point the steadyarm model's feet stand on.
* The gripper joint is made fixed (closed): the example does not use it, and a joint that is
  neither leg nor arm would need a controller of its own. A sphere of :data:`HAND_RADIUS` at
  the closed jaws' tip is the hand that touches the wall.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from steadyarm.robot.builtin import example_robot_data_dir

MOUNT_XYZ = (0.10, 0.0, 0.057)
"""Z1 base (``link00``) in the Go2 ``base`` frame [m]: on the trunk's top face, 10 cm ahead of
its centre. MuJoCo Menagerie's ``unitree_go2``, derived from the same URDF, models the trunk as a
box of half height 57 mm."""
FOOT_RADIUS = 0.022
"""Go2 foot sphere [m]: the foot's collision mesh reaches 22.9 mm below the foot frame and
20 mm to either side of it; Menagerie's ``unitree_go2`` uses a 22 mm sphere too."""
HAND_RADIUS = 0.02
"""Contact sphere at the hand [m]."""
HAND_CENTRE = (0.08, 0.0, 0.0)
"""Its centre in the ``gripperMover`` frame [m]: the closed jaws end 0.10 m ahead of that frame,
so the sphere's front is at the tip. It is also the end-effector point of the YAML: a normal
force on a sphere passes through its centre."""
FEET = ("FL_foot", "FR_foot", "RL_foot", "RR_foot")
ARM_JOINTS = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6")
LEG_STAND = {"hip": 0.068, "thigh": 0.785, "calf": -1.44}
"""Go2 standing joint angles [rad] (its SRDF's ``standing``; hips +-0.068, left/right)."""
ARM_STAND = {"joint2": 1.4, "joint3": -1.0, "joint4": -0.4}
"""Z1 at ``stand`` [rad]: upper arm nearly upright, forearm forward and down, gripper level; the
hand 0.56 m ahead of the trunk's centre and 0.81 m above the ground. Other arm joints 0."""
BASE_HEIGHT = 0.335
"""Trunk height at ``stand`` [m] (the SRDF's); the loop lowers the robot onto its feet."""


def compose_urdf(folder: str | Path) -> Path:
    """Write ``go2_z1.urdf`` (Go2 + Z1, see the module docstring) into ``folder``.

    Args:
        folder: Where to write; created if missing.

    Returns:
        The path of the composed URDF.

    Raises:
        ValueError: A link or joint name occurs in both descriptions.
    """
    robots = example_robot_data_dir()
    go2 = ET.parse(robots / "go2_description" / "urdf" / "go2.urdf").getroot()
    z1 = ET.parse(robots / "z1_description" / "urdf" / "z1.urdf").getroot()
    for root in (go2, z1):
        _drop_meshes_and_tools(root)
    for link in go2.iter("link"):
        if link.get("name") in FEET:
            _add_sphere(link, (0.0, 0.0, 0.0), FOOT_RADIUS)
    z1.remove(_named(z1, "link", "world"))
    z1.remove(_named(z1, "joint", "base_static_joint"))
    gripper = _named(z1, "joint", "jointGripper")
    gripper.set("type", "fixed")
    for tag in ("axis", "limit", "dynamics"):
        for el in gripper.findall(tag):
            gripper.remove(el)
    _add_sphere(_named(z1, "link", "gripperMover"), HAND_CENTRE, HAND_RADIUS)
    names = {(el.tag, str(el.get("name"))) for el in go2 if el.tag in ("link", "joint")}
    clash = sorted(n for _, n in names & {(el.tag, str(el.get("name"))) for el in z1})
    if clash:
        raise ValueError(f"names in both descriptions: {clash}")
    go2.set("name", "go2_z1")
    mount = ET.SubElement(go2, "joint", name="z1_mount", type="fixed")
    ET.SubElement(mount, "origin", xyz=" ".join(map(str, MOUNT_XYZ)), rpy="0 0 0")
    ET.SubElement(mount, "parent", link="base")
    ET.SubElement(mount, "child", link="link00")
    go2.extend(el for el in z1 if el.tag in ("link", "joint"))
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "go2_z1.urdf"
    ET.indent(go2)
    path.write_text(ET.tostring(go2, encoding="unicode") + "\n")
    return path


def effort_limits(urdf: str | Path) -> dict[str, float]:
    """Effort limit of every joint of a URDF that has one [N m]."""
    root = ET.parse(urdf).getroot()
    out = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            out[str(joint.get("name"))] = float(str(limit.get("effort")))
    return out


def write_config(urdf: str | Path, folder: str | Path) -> Path:
    """Write the steadyarm robot configuration ``go2_z1.yaml`` for the composed URDF.

    Feet: the four foot frames with their sphere radius; arm: the Z1's six joints, torque limits
    from the URDF's effort limits; end effector: the hand sphere's centre; one pose, ``stand``.

    Args:
        urdf: The composed URDF (for the effort limits).
        folder: Where to write.

    Returns:
        The path of the YAML file.
    """
    efforts = effort_limits(urdf)
    legs = {}
    for side in ("FL", "FR", "RL", "RR"):
        sign = 1.0 if side[1] == "L" else -1.0
        legs[f"{side}_hip_joint"] = sign * LEG_STAND["hip"]
        legs[f"{side}_thigh_joint"] = LEG_STAND["thigh"]
        legs[f"{side}_calf_joint"] = LEG_STAND["calf"]
    joints = ", ".join(f"{k}: {v}" for k, v in {**legs, **ARM_STAND}.items())
    feet = "\n".join(f"  - {{frame: {f}, radius: {FOOT_RADIUS}}}" for f in FEET)
    limits = ", ".join(f"{j}: {efforts[j]}" for j in ARM_JOINTS)
    text = f"""\
# Unitree Go2 + Z1 (examples/go2_z1.py). Frames and joints are the composed URDF's.
feet:  # the foot frames are the centres of the foot spheres
{feet}
arm_joints: [{", ".join(ARM_JOINTS)}]
end_effector: {{frame: gripperMover, offset: [{", ".join(map(str, HAND_CENTRE))}]}}
torque_limits: {{{limits}}}  # the URDF's effort limits [N m]
poses:
  stand:
    base: [0, 0, {BASE_HEIGHT}, 0, 0, 0, 1]
    joints: {{{joints}}}
default_pose: stand
"""
    path = Path(folder) / "go2_z1.yaml"
    path.write_text(text)
    return path


def compose(folder: str | Path) -> tuple[Path, Path]:
    """Write the composed URDF and its YAML into ``folder``; return both paths."""
    urdf = compose_urdf(folder)
    return urdf, write_config(urdf, folder)


def _named(root: ET.Element, tag: str, name: str) -> ET.Element:
    for el in root.findall(tag):
        if el.get("name") == name:
            return el
    raise ValueError(f"no <{tag} name={name!r}> in {root.get('name')!r}")


def _drop_meshes_and_tools(root: ET.Element) -> None:
    """Remove visuals, mesh collisions, and the Gazebo and transmission tags."""
    for link in root.iter("link"):
        for el in link.findall("visual"):
            link.remove(el)
        for el in link.findall("collision"):
            if el.find("geometry/mesh") is not None:
                link.remove(el)
    for tag in ("gazebo", "transmission", "material"):
        for el in root.findall(tag):
            root.remove(el)


def _add_sphere(link: ET.Element, xyz: tuple[float, float, float], radius: float) -> None:
    collision = ET.SubElement(link, "collision")
    ET.SubElement(collision, "origin", xyz=" ".join(map(str, xyz)), rpy="0 0 0")
    ET.SubElement(ET.SubElement(collision, "geometry"), "sphere", radius=str(radius))


if __name__ == "__main__":
    for p in compose(sys.argv[1] if len(sys.argv) > 1 else "."):
        print(p)
