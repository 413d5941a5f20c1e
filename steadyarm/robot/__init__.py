"""Robot descriptions (URDF/MJCF via Pinocchio), their YAML configuration and built-in robots."""

from __future__ import annotations

from pathlib import Path

from steadyarm.errors import ConfigError
from steadyarm.robot.builtin import BUILTIN_ROBOTS, DEFAULT_ROBOT, builtin_paths
from steadyarm.robot.config import EndEffectorConfig, FootConfig, PoseConfig, RobotConfig
from steadyarm.robot.robot import GRAVITY, Foot, Robot, RobotState, build_model


def load_robot(
    description: str | Path = DEFAULT_ROBOT, config: str | Path | RobotConfig | None = None
) -> Robot:
    """Load a robot by built-in name or from a URDF/MJCF file.

    Args:
        description: A built-in name (``"spot-arm"``, ``"b1-z1"``, ``"anymal-kinova"``,
            ``"g1"``) or a path to a ``.urdf`` or MJCF ``.xml`` file.
        config: A YAML file or a :class:`RobotConfig`; required for a path, optional for a
            built-in robot (its shipped configuration is the default).

    Returns:
        The robot, with every frame and joint name checked; :attr:`Robot.description` is the
        file it was built from (the built-in's own file for a built-in name).

    Raises:
        RobotDescriptionError: The description cannot be found or parsed.
        ConfigError: The configuration is missing or wrong (the message names the field).
    """
    name = str(description)
    if name in BUILTIN_ROBOTS:
        path, default_config = builtin_paths(name)
    else:
        path, default_config = Path(description), None
        if not path.exists() and path.suffix.lower() not in (".urdf", ".xml", ".mjcf"):
            builtin_paths(name)  # raises: neither a built-in name nor a description file
        name = path.stem
        if config is None:
            raise ConfigError("config", None, f"a YAML configuration for description {path}")
    if config is None:
        assert default_config is not None
        config = default_config
    cfg = config if isinstance(config, RobotConfig) else RobotConfig.from_yaml(config)
    return Robot(build_model(path), cfg, name=name, description=path)


__all__ = [
    "BUILTIN_ROBOTS",
    "DEFAULT_ROBOT",
    "GRAVITY",
    "EndEffectorConfig",
    "Foot",
    "FootConfig",
    "PoseConfig",
    "Robot",
    "RobotConfig",
    "RobotState",
    "build_model",
    "load_robot",
]
