"""The arm's branch: the same arm rows of M and of C dq + g as the whole model, on every robot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from steadyarm import load_robot
from steadyarm.robot.arm_branch import arm_branch

ROBOTS = ["spot-arm", "b1-z1", "anymal-kinova", "g1"]


@pytest.mark.parametrize("name", ROBOTS)
def test_arm_rows_equal_the_whole_models(name: str) -> None:
    robot = load_robot(name)
    model = robot.model
    branch = arm_branch(model, robot.arm_joints)
    assert branch is not None and branch.model.nv < model.nv  # the legs were dropped
    assert branch.model.nv == len(branch.v_index) and branch.model.nq == len(branch.q_index)
    data, bdata = model.createData(), branch.model.createData()
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        q[:3] = rng.normal(size=3)
        dq = rng.normal(size=model.nv)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        n = pin.nonLinearEffects(model, data, q, dq)
        qb, dqb = q[branch.q_index], dq[branch.v_index]
        Mb = pin.crba(branch.model, bdata, qb)
        Mb = np.triu(Mb) + np.triu(Mb, 1).T
        nb = pin.nonLinearEffects(branch.model, bdata, qb, dqb)
        rows = M[robot.arm_v]
        scale = 1.0 + np.abs(rows).max()
        np.testing.assert_allclose(Mb[branch.arm_v], rows[:, branch.v_index], atol=1e-12 * scale)
        dropped = np.delete(rows, branch.v_index, axis=1)
        assert np.abs(dropped).max(initial=0.0) == 0.0  # the dropped joints couple to no arm row
        atol = 1e-10 * (1.0 + np.abs(n).max())
        np.testing.assert_allclose(nb[branch.arm_v], n[robot.arm_v], atol=atol)
