"""Edge models as inline URDF strings: a box on four point feet with a light 6-joint arm."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from steadyarm.robot import RobotConfig, load_robot
from steadyarm.robot.robot import Robot

BOX_MASS = 20.0
LIGHT = 1e-6  # arm link mass [kg]: a "light arm" that does not move the centre of gravity


def _link(name: str, mass: float, size: tuple[float, float, float] = (0.01, 0.01, 0.01)) -> str:
    ixx = mass * (size[1] ** 2 + size[2] ** 2) / 12 + 1e-9
    iyy = mass * (size[0] ** 2 + size[2] ** 2) / 12 + 1e-9
    izz = mass * (size[0] ** 2 + size[1] ** 2) / 12 + 1e-9
    return (
        f'<link name="{name}"><inertial><mass value="{mass}"/><origin xyz="0 0 0"/>'
        f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )


def box_robot_urdf(half_x: float, half_y: float, arm_height: float, com_x: float = 0.0) -> str:
    """URDF text: box body (origin at the feet plane + 0.1 m), feet at (+-half_x, +-half_y, 0).

    The arm stands straight up from the box origin; its tip (link ``ee``) is ``arm_height`` above
    the feet plane at q = 0. ``com_x`` shifts the box's centre of mass along x.
    """
    parts = ['<robot name="box">', _link("body", BOX_MASS, (2 * half_x, 2 * half_y, 0.2))]
    parts[-1] = parts[-1].replace('<origin xyz="0 0 0"/>', f'<origin xyz="{com_x} 0 0"/>')
    for name, sx, sy in (("fl", 1, 1), ("fr", 1, -1), ("hl", -1, 1), ("hr", -1, -1)):
        parts.append(_link(f"foot_{name}", LIGHT))
        parts.append(
            f'<joint name="foot_{name}_fixed" type="fixed"><parent link="body"/>'
            f'<child link="foot_{name}"/><origin xyz="{sx * half_x} {sy * half_y} -0.1"/></joint>'
        )
    axes = ["0 0 1", "0 1 0", "0 1 0", "1 0 0", "0 1 0", "1 0 0"]
    seg = (arm_height - 0.1) / 6.0
    parent = "body"
    for i, ax in enumerate(axes):
        parts.append(_link(f"arm{i}", LIGHT))
        z = 0.0 if i == 0 else seg
        parts.append(
            f'<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="arm{i}"/>'
            f'<origin xyz="0 0 {z}"/><axis xyz="{ax}"/>'
            '<limit effort="1000" lower="-3.14" upper="3.14" velocity="1"/></joint>'
        )
        parent = f"arm{i}"
    parts.append(_link("ee", LIGHT))
    parts.append(
        f'<joint name="ee_fixed" type="fixed"><parent link="{parent}"/><child link="ee"/>'
        f'<origin xyz="0 0 {seg}"/></joint>'
    )
    parts.append("</robot>")
    return "\n".join(parts)


BOX_CONFIG = {
    "feet": ["foot_fl", "foot_fr", "foot_hl", "foot_hr"],
    "arm_joints": [f"j{i}" for i in range(6)],
    "end_effector": {"frame": "ee"},
}


def box_robot(tmp: Path, half_x: float, half_y: float, arm_height: float, **kw: float) -> Robot:
    """Load the box robot from a temporary URDF file."""
    path = tmp / "box.urdf"
    path.write_text(box_robot_urdf(half_x, half_y, arm_height, **kw))
    return load_robot(path, RobotConfig.from_dict(BOX_CONFIG))


def standing_q(robot: Robot, arm: np.ndarray | None = None) -> np.ndarray:
    """Box origin 0.1 m above the ground (feet at z = 0), arm joints as given."""
    q = np.zeros(robot.model.nq)
    q[2] = 0.1
    q[6] = 1.0
    if arm is not None:
        q[robot.arm_q_idx] = arm
    return q


def g1_on_two_points() -> Robot:
    """The G1 standing on one point under each ankle instead of its soles: no support polygon."""
    from steadyarm.robot.builtin import builtin_paths

    description, _ = builtin_paths("g1")
    raw = {
        "feet": [
            {"frame": "left_ankle_roll_link", "offset": [0.035, 0, -0.035]},
            {"frame": "right_ankle_roll_link", "offset": [0.035, 0, -0.035]},
        ],
        "arm_joints": ["right_shoulder_pitch_joint"],
        "end_effector": {"frame": "right_rubber_hand"},
    }
    return load_robot(description, RobotConfig.from_dict(raw))
