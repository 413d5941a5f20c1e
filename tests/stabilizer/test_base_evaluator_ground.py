"""Base evaluator on any ground: soles, slopes, steps, feet in swing, a robot not standing.

Each allowable set is checked against the LP of :mod:`tests.stabilizer.contact_lp`, whose
contacts are written here from the feet's positions and the ground (not taken from the model).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from steadyarm import ArmController, ConfigError, InfeasibleBaseError, load_robot
from steadyarm.params import FootGround, StanceParams
from steadyarm.robot.robot import Robot, RobotState
from steadyarm.spatial import gravity_wrench, shift_matrix
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet, BaseEvaluator
from steadyarm.stabilizer.contact_surfaces import ContactSurface, PointContact, SoleContact
from tests.fixtures import g1_on_two_points
from tests.stabilizer.contact_lp import ray_limit

MU, FMIN = 0.6, 15.0
_robots: dict[str, Robot] = {}


def robot_named(name: str) -> Robot:
    if name not in _robots:
        _robots[name] = load_robot(name)
    return _robots[name]


def _limits(
    base: AllowableBaseWrenchSet, contacts: list[ContactSurface], sides: int, n: int = 12
) -> tuple[np.ndarray, np.ndarray]:
    """Model and LP limits along ``n`` random external-wrench rays about the CoM.

    The LP's contacts are about the model's reference point (their own positions, world).
    """
    rng = np.random.default_rng(3)
    o, c = base.reference, base.com
    w0 = -gravity_wrench(base.mass, c, o)
    S = shift_matrix(c - o)
    model, lp = [], []
    for _ in range(n):
        d = rng.normal(size=6)
        d[3:] *= 0.2  # moments of the size an arm's reach gives
        Ad = base.A @ d
        model.append(float(np.min(base.b[Ad > 1e-12] / Ad[Ad > 1e-12])))
        lp.append(ray_limit(contacts, sides, w0, -S @ d))
    return np.array(model), np.array(lp)


def _assert_matches(base: AllowableBaseWrenchSet, contacts: list[ContactSurface], sides: int):
    model, lp = _limits(base, contacts, sides)
    if base.contact_set.exact:
        assert np.allclose(model, lp, rtol=5e-3, atol=1e-6)
    else:  # inner, within its certificate
        assert np.all(model <= lp * (1 + 1e-6) + 1e-6)
        assert np.all(model >= lp * (1 - 0.02) - 1e-6)


def _points(contacts_world: np.ndarray, o: np.ndarray, normal: np.ndarray) -> list:
    return [
        PointContact(position=p - o, normal=normal, friction=MU, min_normal_force=FMIN)
        for p in contacts_world
    ]


def _moved_state(state: RobotState, feet: np.ndarray) -> RobotState:
    return dataclasses.replace(state, foot_points=feet)


def test_flat_ground_given_equals_the_default() -> None:
    """FootGround() under every foot is today's flat model, row for row."""
    robot = robot_named("spot-arm")
    state = robot.evaluate(robot.pose())
    default = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN).evaluate(state)
    flat = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN, ground=FootGround())
    given = flat.evaluate(state)
    assert np.array_equal(default.A, given.A) and np.array_equal(default.b, given.b)


QUADRUPEDS = ["spot-arm", "b1-z1", "anymal-kinova"]


@pytest.mark.parametrize("name", QUADRUPEDS)
def test_a_foot_in_swing_is_no_support(name: str) -> None:
    """A foot given in_contact false: three feet, the LP's three-foot limits.

    The foot whose triangle of the other three keeps the centre of gravity farthest inside.
    """
    from steadyarm.stabilizer.base_evaluator import point_in_polygon, support_polygon

    robot = robot_named(name)
    state = robot.evaluate(robot.pose())
    margins = [
        point_in_polygon(state.com[:2], support_polygon(np.delete(state.foot_points, i, 0)[:, :2]))
        for i in range(4)
    ]
    lifted = int(np.argmax(margins))
    ground = [FootGround(in_contact=i != lifted) for i in range(4)]
    base = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN, ground=ground).evaluate(state)
    feet = np.delete(state.foot_points, lifted, axis=0)
    feet[:, 2] = feet[:, 2].mean()
    assert len(base.foot_points) == 3
    _assert_matches(base, _points(feet, base.reference, np.array([0, 0, 1.0])), 8)


def test_a_lifted_foot_in_swing_builds() -> None:
    """spot-arm's hind foot lifted 6 cm and given in_contact false: modelled on three feet."""
    robot = robot_named("spot-arm")
    q = robot.pose()
    q[robot.model.joints[robot.model.getJointId("hl_kn")].idx_q] -= 0.25
    state = robot.evaluate(q)
    lifted = int(np.argmax(state.foot_points[:, 2]))
    assert state.foot_points[lifted, 2] - state.foot_points[:, 2].min() > 0.05
    ground = [FootGround(in_contact=i != lifted) for i in range(4)]
    base = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN, ground=ground).evaluate(state)
    assert len(base.foot_points) == 3


@pytest.mark.parametrize("name", QUADRUPEDS)
def test_front_feet_on_a_step(name: str) -> None:
    """Front feet 15 cm higher, each on its own ground height: modelled as they stand."""
    robot = robot_named(name)
    state = robot.evaluate(robot.pose())
    feet = state.foot_points.copy()
    front = feet[:, 0] > feet[:, 0].mean()
    feet[front, 2] += 0.15
    base_z = float(state.foot_points[:, 2].min())
    ground = [FootGround(height=base_z + (0.15 if f else 0.0)) for f in front]
    evaluator = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN, ground=ground)
    base = evaluator.evaluate(_moved_state(state, feet))
    expected = feet.copy()
    expected[:, 2] = base_z + 0.15 * front
    assert np.allclose(np.sort(base.foot_points, axis=0), np.sort(expected, axis=0), atol=1e-9)
    _assert_matches(base, _points(expected, base.reference, np.array([0, 0, 1.0])), 8)
    # told flat ground of unknown height, the same feet are refused: not on one plane
    with pytest.raises(InfeasibleBaseError) as info:
        BaseEvaluator(robot, friction=MU, min_normal_force=FMIN).evaluate(_moved_state(state, feet))
    assert info.value.reason == "foot_off_ground"


@pytest.mark.parametrize("name", QUADRUPEDS)
@pytest.mark.parametrize("slope_deg", [10.0, 20.0])
def test_standing_on_a_slope_facing_up(slope_deg: float, name: str) -> None:
    """All feet on one inclined plane: pyramids about its normal; the LP agrees."""
    robot = robot_named(name)
    state = robot.evaluate(robot.pose())
    a = math.radians(slope_deg)
    feet = state.foot_points.copy()
    feet[:, 2] += (feet[:, 0] - feet[:, 0].mean()) * math.tan(a)  # rising along +x
    normal = np.array([-math.sin(a), 0.0, math.cos(a)])
    ground = FootGround.from_mapping({"slope_deg": slope_deg, "azimuth_deg": 180.0})
    assert np.allclose(ground.normal, normal)
    base = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN, ground=ground).evaluate(
        _moved_state(state, feet)
    )
    # a sphere foot touches the slope along -normal, not straight below its centre
    radius = np.array([f.radius for f in robot.feet])[:, None]
    touch = feet + radius * (np.array([0, 0, 1.0]) - normal)
    assert np.allclose(base.foot_points, touch, atol=1e-9)
    _assert_matches(base, _points(touch, base.reference, normal), 8)
    # on the slope the downhill push the feet can hold is not the flat one
    flat = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN).evaluate(state)
    down = np.array([-1.0, 0, 0, 0, 0, 0])
    assert _ray(base, down) != pytest.approx(_ray(flat, down), rel=0.01)


def _ray(base: AllowableBaseWrenchSet, d: np.ndarray) -> float:
    Ad = base.A @ d
    return float(np.min(base.b[Ad > 1e-12] / Ad[Ad > 1e-12]))


@pytest.mark.parametrize("name", QUADRUPEDS)
def test_per_foot_friction(name: str) -> None:
    """One pair of feet on slippery ground (mu 0.2): the LP with the same frictions agrees."""
    robot = robot_named(name)
    state = robot.evaluate(robot.pose())
    rear = state.foot_points[:, 0] < state.foot_points[:, 0].mean()
    ground = [FootGround(friction=0.2 if r else None) for r in rear]
    base = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN, ground=ground).evaluate(state)
    feet = state.foot_points.copy()
    feet[:, 2] = feet[:, 2].mean()
    contacts: list[ContactSurface] = [
        PointContact(position=p - base.reference, friction=0.2 if r else MU, min_normal_force=FMIN)
        for p, r in zip(feet, rear, strict=True)
    ]
    _assert_matches(base, contacts, 8)


def test_g1_stands_on_two_soles() -> None:
    """The built-in G1's rectangular soles: an exact set, the LP of the 8 corners agrees.

    The minimum normal force holds per sole (its corners' sum), not per corner.
    """
    robot = robot_named("g1")
    assert all(f.sole is not None for f in robot.feet)
    state = robot.evaluate(robot.pose())
    base = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN).evaluate(state)
    assert base.contact_set.exact and len(base.foot_points) == 8
    o = base.reference
    contacts: list[ContactSurface] = []
    assert state.foot_rotations is not None
    for i, foot in enumerate(robot.feet):
        R = state.foot_rotations[i]  # level soles at this pose
        assert np.allclose(R[:, 2], [0, 0, 1], atol=1e-9)
        assert foot.sole is not None
        contacts.append(
            SoleContact(
                centre_position=state.foot_points[i] - o, rotation=R, length=foot.sole[0],
                width=foot.sole[1], friction=MU, min_normal_force=FMIN,
            )
        )  # fmt: skip
    _assert_matches(base, contacts, 8)


def test_a_robot_above_the_floor_is_refused() -> None:
    """Ground at z = 0 given, the robot held 0.3 m above it: which foot, how far."""
    robot = robot_named("spot-arm")
    q = robot.pose()
    state = robot.evaluate(q)
    q[2] += 0.3 - float(state.foot_points[:, 2].min())
    evaluator = BaseEvaluator(
        robot, friction=MU, min_normal_force=FMIN, ground=FootGround(height=0)
    )
    with pytest.raises(InfeasibleBaseError) as info:
        evaluator.evaluate(robot.evaluate(q))
    assert info.value.reason == "foot_off_ground"
    assert "cm above its ground" in str(info.value)
    assert info.value.details["distance_m"] >= 0.3 - 1e-9
    # on the ground it builds
    q[2] -= 0.3
    assert evaluator.evaluate(robot.evaluate(q)).contact_set is not None


def test_ground_per_base_tick() -> None:
    """The controller takes the ground each base tick: a fault while it is wrong, then back."""
    robot = robot_named("spot-arm")
    q = robot.pose()
    z = float(robot.evaluate(q).foot_points[:, 2].min())
    ctrl = ArmController(robot, friction=MU, min_normal_force=FMIN)
    assert ctrl.base_tick(q, None, t=0.0, ground=FootGround(height=z)).fault is None
    update = ctrl.base_tick(q, None, t=0.005, ground=FootGround(height=z + 0.1))
    assert update.fault == "no_allowable_set" and "below its ground" in update.detail
    assert ctrl.base_tick(q, None, t=0.01).fault == "no_allowable_set"  # kept
    assert ctrl.base_tick(q, None, t=0.015, ground=FootGround()).fault is None
    bad = ctrl.base_tick(q, None, t=0.02, ground=[FootGround()] * 3)
    assert bad.fault == "input_invalid" and "one ground per configured foot" in bad.detail


def test_stiffness_sharing_refuses_a_stance_it_cannot_model() -> None:
    """The stance compliance models all feet down on flat ground: a swing foot is refused."""
    robot = robot_named("spot-arm")
    evaluator = BaseEvaluator(
        robot, friction=MU, min_normal_force=FMIN, leg_stiffness=(2e4, 2e4, 4e4),
        ground=[FootGround(in_contact=i != 0) for i in range(4)],
    )  # fmt: skip
    with pytest.raises(InfeasibleBaseError) as info:
        evaluator.evaluate(robot.evaluate(robot.pose()))
    assert info.value.reason == "stance_unsupported"
    with pytest.raises(ConfigError, match="leg_joint_stiffness"):
        BaseEvaluator(
            robot_named("g1"), friction=MU, min_normal_force=FMIN, leg_stiffness=(1, 1, 1)
        )


@pytest.mark.parametrize(
    ("raw", "field"),
    [
        ({"height": "low"}, "ground.height"),
        ({"normal": [0, 0, -1]}, "ground.normal"),
        ({"friction": 0}, "ground.friction"),
        ({"in_contact": 1}, "ground.in_contact"),
        ({"slope_deg": 95}, "ground.slope_deg"),
        ({"slope": 5}, "ground.slope"),
        ([{"height": 0}, {"friction": -1}], "ground[1].friction"),
    ],
)
def test_bad_ground_names_the_field(raw: object, field: str) -> None:
    with pytest.raises(ConfigError) as info:
        StanceParams(friction=MU, min_normal_force=FMIN, ground=raw)  # type: ignore[arg-type]
    assert info.value.field == field


def test_two_point_feet_are_refused_with_the_reason(tmp_path: object) -> None:
    """Two point feet cannot stand; the message says why (a sole alone can)."""
    robot = g1_on_two_points()
    with pytest.raises(ConfigError, match="at least 3 contact points"):
        BaseEvaluator(robot, friction=MU, min_normal_force=FMIN)


def test_one_sole_or_the_other_each_reports_its_own_polygon() -> None:
    """G1 on one sole: refused (its centre of gravity is beside the sole), each by its own margin.

    Both one-sole stances have the same shape about their centroid and share one contact set;
    the support polygon must still be the sole the robot stands on.
    """
    from steadyarm.stabilizer.base_evaluator import point_in_polygon, support_polygon

    robot = robot_named("g1")
    state = robot.evaluate(robot.pose())
    evaluator = BaseEvaluator(robot, friction=MU, min_normal_force=FMIN)
    corners = np.split(BaseEvaluator(robot, friction=MU, min_normal_force=FMIN).evaluate(
        state).foot_points, 2)  # fmt: skip
    for stand in (0, 1):
        ground = [FootGround(in_contact=i == stand) for i in range(2)]
        with pytest.raises(InfeasibleBaseError) as info:
            evaluator.evaluate(state, ground=ground)
        expected = point_in_polygon(state.com[:2], support_polygon(corners[stand][:, :2]))
        assert info.value.details["com_margin_m"] == pytest.approx(expected, abs=1e-9)
