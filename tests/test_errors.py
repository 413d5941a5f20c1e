"""steadyarm's exceptions cross process boundaries (a sweep's worker pool) with their fields."""

from __future__ import annotations

import pickle

import pytest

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


@pytest.mark.parametrize(
    "error",
    [
        ConfigError("feet", 2, "at least 3 contact points"),
        InvalidFrame("feet[0].frame", "nope", "a frame of the model"),
        InvalidJoint("arm_joints", "fl_kn", "not a leg joint"),
        InfeasibleBaseError("off the ground", reason="foot_off_ground", details={"foot": 1}),
        NoSolutionFound("polytope projection", "outside the set", result=[1.0, 2.0]),
        RobotDescriptionError("no such file"),
        SolverNotFound("qpsolvers: nope"),
    ],
)
def test_every_error_pickles_with_its_fields(error: SteadyArmError) -> None:
    """What a worker process raises arrives as the same type, message and fields."""
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is type(error) and str(back) == str(error)
    assert vars(back) == vars(error)
