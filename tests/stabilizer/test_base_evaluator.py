"""Base evaluator: hand-computed tipping and sliding limits, LP agreement, infeasible bases."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from steadyarm import InfeasibleBaseError, torque_limit_model
from steadyarm.robot.robot import GRAVITY, Robot
from steadyarm.stabilizer.base_evaluator import BaseEvaluator, shift_matrix
from tests.fixtures import box_robot, standing_q
from tests.lp_reference import max_force_along

G = -GRAVITY[2]


def test_box_tips_at_hand_computed_force(tmp_path: Path) -> None:
    """A horizontal push at height h tips the box at F = (m g - 4 f_min) a / h."""
    a, h, fmin = 0.3, 0.8, 10.0
    robot = box_robot(tmp_path, a, 0.2, h)
    model = torque_limit_model(robot, standing_q(robot), friction=2.0, min_normal_force=fmin)
    expected = (robot.mass * G - 4 * fmin) * a / h
    for d in ([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]):
        F = model.max_ee_force(np.array(d))
        assert F == pytest.approx(expected, rel=1e-6)


def test_box_slides_at_coulomb_limit(tmp_path: Path) -> None:
    """A low push slides the box at mu m g, whatever the min normal force."""
    a, h, mu, fmin = 0.4, 0.15, 0.3, 5.0
    robot = box_robot(tmp_path, a, 0.3, h)
    model = torque_limit_model(robot, standing_q(robot), friction=mu, min_normal_force=fmin)
    expected = mu * robot.mass * G
    assert model.max_ee_force(np.array([0.0, 1.0, 0.0])) == pytest.approx(expected, rel=1e-6)


def test_reserved_preload_slides_earlier(tmp_path: Path) -> None:
    """With the reserved preload the box slides at mu (m g - 4 f_min)."""
    a, h, mu, fmin = 0.4, 0.15, 0.3, 5.0
    robot = box_robot(tmp_path, a, 0.3, h)
    model = torque_limit_model(
        robot, standing_q(robot), friction=mu, min_normal_force=fmin, min_force_model="reserved"
    )
    expected = mu * (robot.mass * G - 4 * fmin)
    assert model.max_ee_force(np.array([0.0, 1.0, 0.0])) == pytest.approx(expected, rel=1e-6)


def test_box_sideways_tipping_uses_half_width(tmp_path: Path) -> None:
    """A sideways push tips about the side feet: F = (m g - 4 f_min) b / h."""
    b, h, fmin = 0.15, 1.0, 0.0
    robot = box_robot(tmp_path, 0.4, b, h)
    model = torque_limit_model(robot, standing_q(robot), friction=3.0, min_normal_force=fmin)
    assert model.max_ee_force(np.array([0.0, -1.0, 0.0])) == pytest.approx(
        robot.mass * G * b / h, rel=1e-6
    )


def test_pull_up_limited_by_weight_minus_preload(tmp_path: Path) -> None:
    """Pulling the world up (the robot pushed down) is free; pushing the world down lifts it."""
    robot = box_robot(tmp_path, 0.3, 0.2, 0.6)
    fmin = 12.0
    model = torque_limit_model(robot, standing_q(robot), friction=0.5, min_normal_force=fmin)
    # the end effector pushing the world down (-z) lifts the robot: limit m g - 4 f_min
    assert model.arm_set.contains(np.array([0, 0, -(robot.mass * G - 4 * fmin) + 1e-6, 0, 0, 0]))
    assert not model.arm_set.contains(
        np.array([0, 0, -(robot.mass * G - 4 * fmin) - 1e-3, 0, 0, 0])
    )


@pytest.mark.parametrize("min_force_model", ["exact", "reserved"])
@pytest.mark.parametrize("direction", [[1, 0, 0], [0, 1, 0], [0.6, -0.8, 0], [0.3, 0.2, -0.9]])
def test_spot_axis_limits_match_lp(direction: list[float], min_force_model: str) -> None:
    """The model's largest force along a direction equals the contact-force LP's."""
    from steadyarm import load_robot

    robot = load_robot("spot-arm")
    model = torque_limit_model(
        robot, robot.pose(), friction=0.6, min_normal_force=15.0, min_force_model=min_force_model
    )
    d = np.array(direction, dtype=float)
    d /= np.linalg.norm(d)
    F = np.concatenate([d, np.zeros(3)])
    s_base = float(
        np.min(
            model.arm_set.b[model.arm_set.A @ F > 1e-12]
            / (model.arm_set.A @ F)[model.arm_set.A @ F > 1e-12]
        )
    )
    lp = max_force_along(
        model.state,
        d,
        friction=0.6,
        min_normal_force=15.0,
        reserved_preload=min_force_model == "reserved",
    )
    assert s_base == pytest.approx(lp, rel=1e-6, abs=1e-6)


def test_reserved_preload_is_inside_the_exact_set() -> None:
    """The reserved-preload set is inside 'f in cone and f_z >= f_min' (it is never unsafe)."""
    from steadyarm import load_robot

    robot = load_robot("spot-arm")
    model = torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=15.0)
    for d in np.random.default_rng(3).normal(size=(6, 3)):
        d /= np.linalg.norm(d)
        reserved = max_force_along(
            model.state, d, friction=0.6, min_normal_force=15.0, reserved_preload=True
        )
        exact = max_force_along(model.state, d, friction=0.6, min_normal_force=15.0)
        assert reserved <= exact * (1 + 1e-6)


def test_com_outside_support_is_reported(tmp_path: Path) -> None:
    """A centre of gravity beyond the feet raises InfeasibleBaseError naming the reason."""
    robot = box_robot(tmp_path, 0.2, 0.2, 0.6, com_x=0.35)
    with pytest.raises(InfeasibleBaseError) as info:
        torque_limit_model(robot, standing_q(robot), friction=0.5, min_normal_force=0.0)
    assert info.value.reason == "com_outside_support"
    assert info.value.details["com_margin_m"] < 0


def test_preload_beyond_weight_is_reported(tmp_path: Path) -> None:
    """Asking every foot for more than a quarter of the weight is infeasible, with its reason."""
    robot = box_robot(tmp_path, 0.2, 0.2, 0.6)
    with pytest.raises(InfeasibleBaseError) as info:
        torque_limit_model(robot, standing_q(robot), friction=0.5, min_normal_force=60.0)
    assert info.value.reason == "min_normal_force_unreachable"


def test_shift_matrix_moves_moments_like_cross_products() -> None:
    """S(r) [f; n] = [f; n + r x f], checked on random values."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        r, f, n = rng.normal(size=(3, 3))
        np.testing.assert_allclose(
            shift_matrix(r) @ np.concatenate([f, n]), np.concatenate([f, n + np.cross(r, f)])
        )


def test_base_set_matches_lp_for_random_wrenches() -> None:
    """Allowable base wrench set membership agrees with the LP on random wrenches."""
    from steadyarm import load_robot
    from tests.lp_reference import wrench_feasible

    robot = load_robot("spot-arm")
    state = robot.evaluate(robot.pose())
    base = BaseEvaluator(robot, friction=0.6, min_normal_force=15.0).evaluate(state)
    rng = np.random.default_rng(1)
    agree = 0
    for _ in range(300):
        F = rng.normal(size=6) * np.array([80, 80, 80, 20, 20, 20]) * rng.uniform(0.1, 2.0)
        # the external wrench on the robot about the CoM from an EE wrench F on the world
        w_ext = -shift_matrix(state.ee_point - state.com) @ F
        model_says = base.margin(w_ext) <= 1e-9
        lp_says = wrench_feasible(state, F, friction=0.6, min_normal_force=15.0)
        agree += model_says == lp_says or abs(base.margin(w_ext)) < 1e-6
    assert agree == 300


def test_contact_set_is_rebuilt_only_when_feet_move() -> None:
    """The evaluator reuses its contact set for the same stance and rebuilds it after a step."""
    from steadyarm import load_robot

    robot = load_robot("spot-arm")
    # the leg's move below also raises its foot a few cm: allowed here, it is the cache's test
    ev = BaseEvaluator(
        robot, friction=0.6, min_normal_force=15.0, foot_tolerance=1e-3, ground_tolerance=0.1
    )
    q = robot.pose()
    ev.evaluate(robot.evaluate(q))
    q2 = q.copy()
    q2[robot.arm_q_idx[0]] += 0.3  # arm moves, feet stay
    ev.evaluate(robot.evaluate(q2))
    assert ev.contact_set_builds == 1
    q3 = q.copy()
    idx = robot.model.joints[robot.model.getJointId("fl_hx")].idx_q
    q3[idx] += 0.2  # a leg moves its foot
    ev.evaluate(robot.evaluate(q3))
    assert ev.contact_set_builds == 2


def test_displacement_metric_bounds_a_low_push_by_translation(tmp_path: Path) -> None:
    """Claim 2: a push at the feet plane moves the base F / (4 k): limit 4 k d_max."""
    k, d_max = 2.0e4, 0.002
    robot = box_robot(tmp_path, 0.4, 0.3, 0.101)  # arm tip 1 mm above the feet plane
    model = torque_limit_model(
        robot,
        standing_q(robot),
        friction=3.0,
        min_normal_force=0.0,
        max_base_displacement=(d_max, 1.0),
        leg_stiffness=(k, k, k),
    )
    assert model.max_ee_force(np.array([1.0, 0.0, 0.0])) == pytest.approx(4 * k * d_max, rel=2e-3)


def test_displacement_metric_bounds_a_high_push_by_rotation(tmp_path: Path) -> None:
    """Claim 2: a push at height h pitches the base (F h + m g dx) / (4 k a^2 - m g z_c).

    The legs' tilt stiffness 4 k a^2 less gravity's m g z_c (the centre of gravity z_c above the
    feet moves with the tilt), and the weight carried forward by the base's dx = F / 4 k: the
    limit is (4 k a^2 - m g z_c) rot / (h + m g / 4 k).
    """
    k, a, h, rot = 2.0e4, 0.4, 0.8, 0.002
    robot = box_robot(tmp_path, a, 0.3, h)
    model = torque_limit_model(
        robot,
        standing_q(robot),
        friction=3.0,
        min_normal_force=0.0,
        max_base_displacement=(1.0, rot),
        leg_stiffness=(k, k, k),
    )
    z_c = robot.evaluate(standing_q(robot)).com[2]
    weight = robot.mass * G
    expected = (4 * k * a**2 - weight * z_c) * rot / (h + weight / (4 * k))
    assert expected < robot.mass * G * a / h  # the metric binds before tipping
    assert model.max_ee_force(np.array([1.0, 0.0, 0.0])) == pytest.approx(expected, rel=1e-6)
    delta = model.base_set.displacement(
        -shift_matrix(model.state.ee_point - model.state.com) @ np.array([expected, 0, 0, 0, 0, 0])
    )
    assert abs(delta[4]) == pytest.approx(rot, rel=1e-6)


def test_displacement_metric_needs_a_stiffness() -> None:
    """max_base_displacement without a leg stiffness names the missing field."""
    from steadyarm import ConfigError, load_robot

    robot = load_robot("spot-arm")
    with pytest.raises(ConfigError, match="leg_stiffness"):
        torque_limit_model(
            robot,
            robot.pose(),
            friction=0.6,
            min_normal_force=0.0,
            max_base_displacement=(0.01, 0.01),
        )


def _spot_with(tmp_path: Path, **extra: object) -> Robot:
    """spot-arm loaded from its shipped files with ``extra`` keys added to its YAML."""
    import yaml

    from steadyarm.robot import load_robot
    from steadyarm.robot.builtin import builtin_paths

    description, config = builtin_paths("spot-arm")
    raw = yaml.safe_load(config.read_text())
    raw.update(extra)
    path = tmp_path / "spot.yaml"
    path.write_text(yaml.safe_dump(raw))
    return load_robot(description, path)


def test_compliance_from_yaml_api_cli_and_scenario_is_one_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """leg_joint_stiffness + max_base_displacement: robot YAML, API, CLI, scenario agree."""
    import json

    from steadyarm.cli import main
    from steadyarm.robot import load_robot
    from steadyarm.sim.scenario import scenario_from_dict

    k, bound = 500.0, (0.02, 0.087)
    spot = load_robot("spot-arm")
    q = spot.pose("reach")
    api = torque_limit_model(
        spot, q, friction=0.6, min_normal_force=15.0,
        leg_joint_stiffness=k, max_base_displacement=bound,
    )  # fmt: skip
    yaml_robot = _spot_with(tmp_path, leg_joint_stiffness=k, max_base_displacement=list(bound))
    from_yaml = torque_limit_model(yaml_robot, q, friction=0.6, min_normal_force=15.0)
    scenario = scenario_from_dict(
        {
            "name": "s", "robot": "spot-arm", "task": {"kind": "push-wall"},
            "leg_joint_stiffness": k, "max_base_displacement": list(bound),
        }
    )  # fmt: skip
    from_scenario = torque_limit_model(spot, q, scenario.stance)
    assert main(
        ["model", "--pose", "reach", "--json", "--leg-joint-stiffness", "500",
         "--max-base-displacement", "0.02", "0.087"]
    ) == 0  # fmt: skip
    cli = json.loads(capsys.readouterr().out)
    rigid = torque_limit_model(spot, q, friction=0.6, min_normal_force=15.0)
    assert api.base_set.rows.shape[0] > rigid.base_set.rows.shape[0]
    for other in (from_yaml, from_scenario):
        assert np.allclose(other.base_set.A, api.base_set.A)
        assert np.allclose(other.base_set.b, api.base_set.b)
    assert np.allclose(np.array(cli["base_wrench_set"]["A"]), api.base_set.A)
    assert np.allclose(np.array(cli["base_wrench_set"]["b"]), api.base_set.b)


def test_api_stiffness_wins_over_the_robot_config(tmp_path: Path) -> None:
    """The Python API's fields override the YAML's; a per-foot leg_stiffness overrides joints."""
    spot = _spot_with(tmp_path, leg_joint_stiffness=5000.0, max_base_displacement=[0.02, 0.087])
    q = spot.pose("reach")
    soft = BaseEvaluator(spot, friction=0.6, min_normal_force=15.0, leg_joint_stiffness=500.0)
    stiff = BaseEvaluator(spot, friction=0.6, min_normal_force=15.0)
    per_foot = BaseEvaluator(
        spot, friction=0.6, min_normal_force=15.0, leg_stiffness=(1e4, 1e4, 2e4)
    )
    K_soft = soft.evaluate(spot.evaluate(q)).base_stiffness
    K_stiff = stiff.evaluate(spot.evaluate(q)).base_stiffness
    assert K_soft is not None and K_stiff is not None
    assert K_stiff[2, 2] == pytest.approx(10 * K_soft[2, 2], rel=1e-9)
    base = per_foot.evaluate(spot.evaluate(q))
    assert base.compliance is not None and base.compliance.source == "leg_stiffness"


@pytest.mark.parametrize(
    ("fields", "field"),
    [
        ({"leg_joint_stiffness": -500.0}, "leg_joint_stiffness"),
        ({"leg_joint_stiffness": {"fl_hx": 500.0, "elbow": 3.0}}, "leg_joint_stiffness"),
        ({"max_base_displacement": (0.02, 0.087)}, "leg_joint_stiffness"),
        ({"load_sharing": "stiffness"}, "load_sharing"),
        ({"load_sharing": "lp"}, "load_sharing"),
    ],
)
def test_bad_compliance_settings_name_the_field(fields: dict[str, object], field: str) -> None:
    """Negative stiffness, an unknown joint, a displacement bound without any stiffness."""
    from steadyarm import ConfigError, load_robot

    robot = load_robot("spot-arm")
    with pytest.raises(ConfigError) as e:
        BaseEvaluator(robot, friction=0.6, min_normal_force=15.0, **fields)  # type: ignore[arg-type]
    assert e.value.field == field


def test_shared_load_rows_hold_the_feet_the_springs_load(tmp_path: Path) -> None:
    """At the stiffness-shared limit a foot's shared force meets its pyramid or f_min."""
    from steadyarm import load_robot
    from steadyarm.spatial import shift_matrix

    spot = load_robot("spot-arm")
    q = spot.pose("reach")
    model = torque_limit_model(
        spot, q, friction=0.6, min_normal_force=15.0, leg_joint_stiffness=500.0
    )
    rigid = torque_limit_model(spot, q, friction=0.6, min_normal_force=15.0)
    c = model.base_set.compliance
    assert c is not None
    angles = (2 * np.arange(8) + 1) * np.pi / 8
    u = np.column_stack([np.cos(angles), np.sin(angles)])  # the pyramid faces' directions
    for axis, d in zip(
        ("+x", "+y", "-z"), (np.eye(3)[0], np.eye(3)[1], -np.eye(3)[2]), strict=True
    ):
        F = float(model.ee_force_limits()[axis]["base_limit_N"])
        assert F <= float(rigid.ee_force_limits()[axis]["base_limit_N"]) + 1e-6
        # the shared force on every foot at the limit: gravity's least-norm share + the load's
        w = shift_matrix(model.state.ee_point - c.reference) @ np.concatenate([-F * d, [0, 0, 0]])
        f = c.foot_force_change(w)
        f[:, 2] += _least_norm(spot, q)
        faces = f[:, :2] @ u.T - 0.6 * np.cos(np.pi / 8) * f[:, 2:3]  # <= 0 inside
        assert faces.max() <= 1e-6 and f[:, 2].min() >= 15.0 - 1e-6
        assert max(faces.max(), 15.0 - f[:, 2].min()) == pytest.approx(0.0, abs=1e-6)


def _least_norm(robot: Robot, q: np.ndarray) -> np.ndarray:
    from steadyarm.stabilizer.base_evaluator import least_norm_weight_sharing

    state = robot.evaluate(q)
    return least_norm_weight_sharing(state.foot_points, state.com, state.mass)[:, 2]


def test_eight_sole_corners_get_a_certified_set_inside_the_lp(tmp_path: Path) -> None:
    """G1 on its sole corners (8 contacts): built without 'reserved', within 2 % of the LP.

    Above four feet the exact set costs minutes; the model is the inner set certified within
    2 % along every ray: along each direction its limit is at most the LP's, and not more than
    2 % (plus rounding) below it.
    """
    import yaml

    from steadyarm import load_robot
    from steadyarm.robot.builtin import builtin_paths

    description, config = builtin_paths("g1")
    raw = yaml.safe_load(config.read_text())
    raw["feet"] = [
        {"frame": f"{side}_ankle_roll_link", "offset": [x, y, -0.03], "radius": 0.005}
        for side in ("left", "right")
        for x in (-0.05, 0.12)
        for y in (-0.03, 0.03)
    ]
    path = tmp_path / "g1_corners.yaml"
    path.write_text(yaml.safe_dump(raw))
    robot = load_robot(description, path)
    model = torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=5.0)
    contact = model.base_set.contact_set
    assert not contact.exact and 0.0 <= contact.shortfall <= 0.02
    for d in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.6, -0.8, 0.0])):
        F = np.concatenate([d, np.zeros(3)])
        rows = model.arm_set.A @ F
        s_base = float(np.min(model.arm_set.b[rows > 1e-12] / rows[rows > 1e-12]))
        lp = max_force_along(model.state, d, friction=0.6, min_normal_force=5.0)
        assert lp * (1 - 0.02) - 1e-6 <= s_base <= lp * (1 + 1e-6) + 1e-6


def test_a_lifted_foot_is_refused_naming_it_and_its_height() -> None:
    """A foot 1 cm+ above the others: not the flat stance the model assumes; a clear error."""
    from steadyarm import ArmController, load_robot

    robot = load_robot("spot-arm")
    q = robot.pose()
    idx = robot.model.joints[robot.model.getJointId("fl_kn")].idx_q
    q[idx] -= 0.25  # the front-left knee bends: that foot lifts 6.5 cm
    height = robot.evaluate(q).foot_points[:, 2]
    foot = int(np.argmax(height))
    lifted = float(height[foot] - height.min())
    assert lifted > 0.01
    with pytest.raises(InfeasibleBaseError) as info:
        torque_limit_model(robot, q, friction=0.6, min_normal_force=15.0)
    assert info.value.reason == "foot_off_ground" and info.value.details["foot"] == foot
    assert f"{100 * lifted:.1f} cm above the lowest foot" in str(info.value)
    # in the ticks: the no_allowable_set fault with that reason, a safe torque
    ctrl = ArmController(robot, friction=0.6, min_normal_force=15.0)
    update = ctrl.base_tick(q, None, t=0.0)
    assert update.model is None and update.fault == "no_allowable_set"
    # within the tolerance it builds
    assert torque_limit_model(
        robot, q, friction=0.6, min_normal_force=15.0, ground_tolerance=lifted + 0.01
    )


def test_feet_sliding_together_shed_less_than_each_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    """A +x push on kp 1000 legs slides both front feet at once: their pair row sets the limit.

    Alone, each front foot could shed its excess onto three others; sliding together they shed
    less (MuJoCo: first failure at 175 N; singles only 203 N, the pair's row 166 N). At the
    limit both feet's elastically shared forces are outside their own pyramids: they slide.
    """
    import steadyarm.stabilizer.base_evaluator as be
    from steadyarm import load_robot
    from steadyarm.spatial import shift_matrix

    spot = load_robot("spot-arm")
    q = spot.pose("reach")
    params = {
        "friction": 0.6, "min_normal_force": 0.0, "leg_joint_stiffness": 1000.0,
        "max_base_displacement": (0.02, np.radians(5.0)),
    }  # fmt: skip
    model = torque_limit_model(spot, q, **params)  # type: ignore[arg-type]
    F = float(model.ee_force_limits()["+x"]["base_limit_N"])
    monkeypatch.setattr(be, "MAX_SLIP_SET", 1)
    singles = torque_limit_model(spot, q, **params)  # type: ignore[arg-type]
    assert F < 0.9 * float(singles.ee_force_limits()["+x"]["base_limit_N"])
    c = model.base_set.compliance
    assert c is not None
    w = shift_matrix(model.state.ee_point - c.reference) @ np.concatenate([[-F, 0, 0], [0, 0, 0]])
    f = c.foot_force_change(w)
    f[:, 2] += _least_norm(spot, q)
    angles = (2 * np.arange(8) + 1) * np.pi / 8
    u = np.column_stack([np.cos(angles), np.sin(angles)])
    outside = (f[:, :2] @ u.T - 0.6 * np.cos(np.pi / 8) * f[:, 2:3]).max(axis=1) > 0.0
    assert outside.sum() == 2
