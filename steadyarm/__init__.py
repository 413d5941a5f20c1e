"""steadyarm: limit an arm's joint torques so its legged base neither tips nor slides.

The public API: load a robot, build its joint-torque-limit model at a pose, or run both loops
of the arm controller on it.
"""

from steadyarm.controller import ArmCommand, ArmController, BaseUpdate, Diagnostics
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
from steadyarm.params import FootGround, LimiterParams, StanceParams
from steadyarm.robot import Robot, RobotConfig, load_robot
from steadyarm.stabilizer import TorqueLimitModel, torque_limit_model

__all__ = [
    "ArmCommand",
    "ArmController",
    "BaseUpdate",
    "ConfigError",
    "Diagnostics",
    "FootGround",
    "InfeasibleBaseError",
    "InvalidFrame",
    "InvalidJoint",
    "LimiterParams",
    "NoSolutionFound",
    "Robot",
    "RobotConfig",
    "RobotDescriptionError",
    "SolverNotFound",
    "StanceParams",
    "SteadyArmError",
    "TorqueLimitModel",
    "load_robot",
    "torque_limit_model",
]
