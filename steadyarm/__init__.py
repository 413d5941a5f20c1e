"""steadyarm: limit an arm's joint torques so its legged base neither tips nor slides."""

from steadyarm.errors import (
    ConfigError,
    InfeasibleBaseError,
    InvalidFrame,
    InvalidJoint,
    NoSolutionFound,
    RobotDescriptionError,
    SolverNotFound,
    SteadyArmError,
)
from steadyarm.robot import Robot, RobotConfig, load_robot
from steadyarm.stabilizer import TorqueLimitModel, torque_limit_model

__all__ = [
    "ConfigError",
    "InfeasibleBaseError",
    "InvalidFrame",
    "InvalidJoint",
    "NoSolutionFound",
    "Robot",
    "RobotConfig",
    "RobotDescriptionError",
    "SolverNotFound",
    "SteadyArmError",
    "TorqueLimitModel",
    "load_robot",
    "torque_limit_model",
]
