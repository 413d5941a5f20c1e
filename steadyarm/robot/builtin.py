"""Built-in robots: a name maps to a description file and a YAML configuration shipped here."""

from __future__ import annotations

import site
import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from steadyarm.errors import RobotDescriptionError

_ERD_ROBOTS = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"


@dataclass(frozen=True)
class BuiltinRobot:
    """A robot steadyarm knows by name.

    Attributes:
        name: The built-in name, e.g. ``"spot-arm"``.
        source: ``"package"`` (files shipped in steadyarm) or ``"example-robot-data"``.
        description: Path of the description relative to its source.
        config: File name of the YAML configuration in ``steadyarm/robot/data``.
        summary: One line for listings.
    """

    name: str
    source: str
    description: str
    config: str
    summary: str


BUILTIN_ROBOTS: dict[str, BuiltinRobot] = {
    r.name: r
    for r in (
        BuiltinRobot(
            "spot-arm",
            "package",
            "spot_arm/spot_arm.xml",
            "spot_arm.yaml",
            "Boston Dynamics Spot with arm, mesh-free MJCF from MuJoCo Menagerie (the default)",
        ),
        BuiltinRobot(
            "b1-z1",
            "example-robot-data",
            "b1_description/urdf/b1-z1.urdf",
            "b1_z1.yaml",
            "Unitree B1 with a Z1 arm (example-robot-data)",
        ),
        BuiltinRobot(
            "anymal-kinova",
            "example-robot-data",
            "anymal_b_simple_description/robots/anymal-kinova.urdf",
            "anymal_kinova.yaml",
            "ANYbotics ANYmal B with a Kinova Jaco2 arm (example-robot-data)",
        ),
        BuiltinRobot(
            "g1",
            "example-robot-data",
            "g1_description/urdf/g1_29dof_rev_1_0.urdf",
            "g1.yaml",
            "Unitree G1 humanoid, right arm, on two rectangular soles (example-robot-data)",
        ),
    )
}
DEFAULT_ROBOT = "spot-arm"


def data_dir() -> Path:
    """Folder of the robot files shipped inside the package."""
    return Path(str(resources.files("steadyarm.robot") / "data"))


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data package.

    Raises:
        RobotDescriptionError: example-robot-data is not installed.
    """
    candidates = [*sys.path, *site.getsitepackages(), site.getusersitepackages()]
    for base in candidates:
        p = Path(base) / _ERD_ROBOTS
        if p.is_dir():
            return p
    raise RobotDescriptionError(
        "example-robot-data is not installed (pip install example-robot-data==6.0.0); "
        f"looked for {_ERD_ROBOTS} under {candidates}"
    )


def builtin_paths(name: str) -> tuple[Path, Path]:
    """Description and configuration paths of a built-in robot.

    Raises:
        RobotDescriptionError: Unknown name or missing files.
    """
    if name not in BUILTIN_ROBOTS:
        raise RobotDescriptionError(
            f"unknown robot {name!r}; built-in robots: {sorted(BUILTIN_ROBOTS)}, "
            "or give a path to a .urdf or MJCF .xml file"
        )
    robot = BUILTIN_ROBOTS[name]
    root = data_dir() if robot.source == "package" else example_robot_data_dir()
    description = root / robot.description
    if not description.is_file():
        raise RobotDescriptionError(f"robot {name!r}: description {description} is missing")
    return description, data_dir() / robot.config
