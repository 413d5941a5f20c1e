"""Randomized sweeps: one shipped scenario, many random draws, each run limiter on and off.

A sweep is a scenario, a robot, a number of runs, a seed and what varies::

    friction=0.4:0.9        the friction the controller is told, uniform in [0.4, 0.9] [-]
    true_friction=1.0:1.3   the floor's true friction as a multiple of the told one [-]
                            (default 1.0:1.3: at or above what the controller is told)
    payload=0:3             an unknown mass in the hand [kg], uniform (0: none)
    direction=cone:30       the task's push/pull/swing direction, uniform in a cone of 30 deg
                            about the scenario's
    stance=stiff,balance    the simulated legs: a PD gains preset (stiff, menagerie) or the
                            torque-controlled balance stance (balance), uniform
    limit_fraction=0.7:0.9  the limiter's share of the quasi-static limit [-]

and what the controller is told of a PD stance (``told``): ``rigid`` (the rigid quasi-static
set, the default) or ``gains``: the simulated legs' joint gain as ``leg_joint_stiffness`` and
:data:`TOLD_BOUND` as ``max_base_displacement`` (what a user of position-controlled legs knows:
claim 2's metric, the stiffness-shared load); the balance stance is always told the rigid set.

Run ``i`` draws its parameters from ``numpy.random.default_rng([seed, i])``: the same seed gives
the same draws, whichever process or machine runs them, in any order. Each run is the scenario
limiter on and off on that draw; its record (:func:`run_one`) is one JSON object:
``{"schema": "steadyarm.sweep/1", "index", "seed", "params", "on", "off"}`` with ``on`` and
``off`` each ``{"failed", "failure", "max_tilt_deg", "max_foot_slip_m", "max_foot_lift_m",
"sustained_ee_force_N", "quasi_static_limit_N", "limit_fraction_used", "limit_bound_by"}``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from steadyarm.errors import ConfigError
from steadyarm.sim.runner import load_scenario_robot, run_scenario
from steadyarm.sim.scenario import TASK_PARAMETERS, scenario_dir, scenario_from_dict
from steadyarm.sim.scenario_extends import read_scenario_file
from steadyarm.sim.stance import STANCE_GAIN_PRESETS, stance_gains

SCHEMA = "steadyarm.sweep/1"
"""Schema name of a sweep record."""
RANGES = ("friction", "true_friction", "payload", "limit_fraction")
"""Parameters drawn uniformly from ``lo:hi``."""
DEFAULT_TRUE_FRICTION = (1.0, 1.3)
"""The floor's friction as a multiple of the told one, when not varied [-]."""
DIRECTION_KEYS = ("direction", "axis")
"""Task parameters holding the task's direction (the first one the task has)."""
BALANCE = "balance"
"""The ``stance`` choice that stands the robot on :mod:`steadyarm.sim.balance_stance`."""
TOLD = ("rigid", "gains")
"""What the controller may be told of a PD stance (see the module docstring)."""
TOLD_BOUND = (0.02, 0.087)
"""The displacement bound told with ``gains``: a run's slip and tilt thresholds [m], [rad]."""


@dataclass(frozen=True)
class Vary:
    """One varied parameter.

    Attributes:
        name: ``friction``, ``true_friction``, ``payload``, ``limit_fraction``, ``direction``
            or ``stance``.
        low: Lower bound (ranges) [unit of the parameter].
        high: Upper bound (ranges); the cone's half angle for ``direction`` [deg].
        choices: The values of ``stance``.
    """

    name: str
    low: float = 0.0
    high: float = 0.0
    choices: tuple[str, ...] = ()


def parse_vary(text: str) -> Vary:
    """``name=lo:hi``, ``direction=cone:DEG`` or ``stance=a,b`` (see the module docstring).

    Raises:
        ConfigError: Unknown name or a malformed or out-of-range value (``vary.NAME``).
    """
    name, sep, value = text.partition("=")
    field = f"vary.{name}"
    if not sep:
        raise ConfigError("vary", text, "NAME=VALUE, e.g. friction=0.4:0.9")
    if name == "stance":
        choices = tuple(c.strip() for c in value.split(",") if c.strip())
        known = [*STANCE_GAIN_PRESETS, BALANCE]
        if not choices or any(c not in known for c in choices):
            raise ConfigError(field, value, f"comma-separated names among {known}")
        return Vary(name, choices=choices)
    if name == "direction":
        kind, _, deg = value.partition(":")
        try:
            angle = float(deg)
        except ValueError:
            angle = math.nan
        if kind != "cone" or not 0.0 <= angle <= 90.0:
            raise ConfigError(field, value, "cone:DEG with 0 <= DEG <= 90")
        return Vary(name, high=angle)
    if name not in RANGES:
        raise ConfigError("vary", name, f"one of {[*RANGES, 'direction', 'stance']}")
    lo, _, hi = value.partition(":")
    try:
        low, high = float(lo), float(hi)
    except ValueError:
        raise ConfigError(field, value, "LOW:HIGH, two numbers") from None
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low <= high):
        raise ConfigError(field, value, "0 <= LOW <= HIGH, finite")
    if name in ("friction", "true_friction") and low <= 0.0:
        raise ConfigError(field, value, "LOW > 0")
    if name == "limit_fraction" and not 0.0 < low <= high <= 1.0:
        raise ConfigError(field, value, "0 < LOW <= HIGH <= 1")
    return Vary(name, low, high)


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs.

    Attributes:
        scenario: Shipped scenario name or a scenario YAML file.
        robot: Built-in robot name; None keeps the scenario's.
        runs: Number of random draws [-], >= 1.
        seed: Seed of the draws.
        varies: The varied parameters, each name at most once.
        told: What the controller is told of a PD stance, one of :data:`TOLD`.
    """

    scenario: str
    robot: str | None
    runs: int
    seed: int = 0
    varies: tuple[Vary, ...] = ()
    told: str = "rigid"
    # the scenario as read and checked once (set in __post_init__)
    _raw: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)
    _friction: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.runs < 1:
            raise ConfigError("runs", self.runs, "at least 1")
        if self.told not in TOLD:
            raise ConfigError("told", self.told, f"one of {TOLD}")
        names = [v.name for v in self.varies]
        if len(set(names)) != len(names):
            raise ConfigError("vary", names, "each parameter at most once")
        # read and checked once, here: a missing scenario or robot is an error now, not in a
        # worker, and no draw parses the file again
        path = self.scenario_path()
        raw = read_scenario_file(path)
        if self.robot is not None:
            raw["robot"] = self.robot
        scenario = scenario_from_dict(raw, base_dir=path.parent, source=path)
        if self.told == "gains" and any(
            f.sole is not None for f in load_scenario_robot(scenario).feet
        ):
            raise ConfigError(
                "told",
                self.told,
                "rigid for a robot on soles (the stance compliance models point or sphere feet)",
            )
        rest = scenario.limiter.rest_limit_fraction
        for v in self.varies:
            if v.name == "limit_fraction" and rest is not None and v.high > rest:
                raise ConfigError(
                    "vary",
                    f"limit_fraction={v.low:g}:{v.high:g}",
                    f"at most the scenario's rest_limit_fraction {rest:g}",
                )
        object.__setattr__(self, "_raw", raw)
        object.__setattr__(self, "_friction", scenario.friction)

    def scenario_path(self) -> Path:
        """The scenario file: a path, or a shipped scenario's name."""
        path = Path(self.scenario)
        if path.suffix in (".yaml", ".yml"):
            return path
        return scenario_dir() / f"{self.scenario}.yaml"

    def base(self) -> dict[str, Any]:
        """The scenario's raw mapping on :attr:`robot` (a copy: the caller may edit it)."""
        return copy.deepcopy(self._raw)

    @property
    def friction(self) -> float:
        """The friction the scenario tells the controller [-]."""
        return float(self._friction)


def draw(spec: SweepSpec, index: int) -> dict[str, Any]:
    """The parameters of run ``index``: a pure function of ``(spec.seed, index)``.

    Returns:
        ``friction``, ``true_friction`` (absolute), ``payload`` [kg], ``direction`` (unit,
        world) or None when not varied, ``stance`` (a preset name) or None,
        ``limit_fraction`` or None, and ``told`` (the spec's).
    """
    rng = np.random.default_rng([spec.seed, index])
    varies = {v.name: v for v in spec.varies}
    out: dict[str, Any] = {"friction": spec.friction}
    # every parameter consumes its draws whether varied or not: adding a --vary keeps the others
    u = rng.uniform(size=len(RANGES) + 3)
    for k, name in enumerate(RANGES):
        v = varies.get(name)
        if v is not None:
            out[name] = v.low + (v.high - v.low) * float(u[k])
    if "true_friction" not in varies:
        lo, hi = DEFAULT_TRUE_FRICTION
        out["true_friction"] = lo + (hi - lo) * float(u[1])
    out["true_friction"] = out["true_friction"] * out["friction"]
    out.setdefault("payload", 0.0)
    out.setdefault("limit_fraction", None)
    out["direction"] = None
    if "direction" in varies:
        task = spec.base()["task"]
        key = _direction_key(task["kind"])
        d0 = [float(x) for x in task.get(key, TASK_PARAMETERS[task["kind"]][key][0])]
        out["direction"] = _in_cone(d0, math.radians(varies["direction"].high), u[-3], u[-2])
    out["stance"] = None
    if "stance" in varies:
        choices = varies["stance"].choices
        out["stance"] = choices[min(int(u[-1] * len(choices)), len(choices) - 1)]
    out["told"] = spec.told
    return out


def _direction_key(kind: str) -> str:
    """The task parameter holding the task's direction (the first of :data:`DIRECTION_KEYS`).

    Raises:
        ConfigError: The task has no direction.
    """
    for key in DIRECTION_KEYS:
        if key in TASK_PARAMETERS[kind]:
            return key
    raise ConfigError("vary.direction", kind, "a task with a direction or axis")


def _in_cone(axis: Sequence[float], half_angle: float, u1: float, u2: float) -> list[float]:
    """A unit vector uniform on the spherical cap of ``half_angle`` [rad] about ``axis``."""
    a = np.asarray(axis, dtype=float)
    a /= np.linalg.norm(a)
    cos_t = 1.0 - u1 * (1.0 - math.cos(half_angle))
    sin_t = math.sqrt(max(0.0, 1.0 - cos_t * cos_t))
    phi = 2.0 * math.pi * u2
    helper = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    d = cos_t * a + sin_t * (math.cos(phi) * e1 + math.sin(phi) * e2)
    return [float(x) for x in d / np.linalg.norm(d)]


def scenario_raw(spec: SweepSpec, params: Mapping[str, Any], limiter: bool) -> dict[str, Any]:
    """The scenario mapping of one run with ``params`` applied, limiter on or off."""
    raw = spec.base()
    raw["name"] = f"{raw['name']}-sweep"
    raw["friction"] = params["friction"]
    faults = [f for f in raw.get("faults", []) if f.get("kind") not in ("friction", "payload")]
    faults.append({"kind": "friction", "true_friction": params["true_friction"]})
    if params["payload"] > 0.0:
        faults.append({"kind": "payload", "mass": params["payload"]})
    raw["faults"] = faults
    if params["direction"] is not None:
        task = dict(raw["task"])
        task[_direction_key(task["kind"])] = params["direction"]
        raw["task"] = task
    if params["stance"] == BALANCE:
        # the robot's own stance QP assumes the friction steadyarm is told: a base cannot carry
        # tangential forces its controller will not distribute (with the QP's 0.5 against a told
        # 0.67-0.86, 10 of 31 balance draws tipped)
        stance = raw.get("stance_controller")
        options = dict(stance) if isinstance(stance, Mapping) else {}
        options.update(kind=BALANCE, friction=params["friction"])
        raw["stance_controller"] = options
    elif params["stance"] is not None:
        raw["stance_gains"] = params["stance"]
    if params.get("told") == "gains" and not _balance(raw):
        raw["leg_joint_stiffness"] = stance_gains(raw.get("stance_gains", "stiff")).leg_kp
        raw.setdefault("max_base_displacement", list(TOLD_BOUND))
    limiter_raw = dict(raw.get("limiter", {}))
    limiter_raw["enabled"] = limiter
    if params["limit_fraction"] is not None:
        limiter_raw["limit_fraction"] = params["limit_fraction"]
    raw["limiter"] = limiter_raw
    return raw


def _balance(raw: Mapping[str, Any]) -> bool:
    """Whether the scenario mapping stands the robot on the balance stance."""
    stance = raw.get("stance_controller", "pd")
    kind = stance.get("kind", "pd") if isinstance(stance, Mapping) else stance
    return bool(kind == BALANCE)


def _outcome(raw: dict[str, Any], path: Path) -> dict[str, Any]:
    result = run_scenario(scenario_from_dict(raw, base_dir=path.parent, source=path))
    m = result.metrics
    return {
        "failed": m.failed,
        "failure": list(m.failure),
        "max_tilt_deg": m.max_tilt_deg,
        "max_foot_slip_m": m.max_foot_slip_m,
        "max_foot_lift_m": m.max_foot_lift_m,
        "sustained_ee_force_N": m.sustained_ee_force_N,
        "quasi_static_limit_N": m.quasi_static_limit_N,
        "limit_fraction_used": m.limit_fraction_used,
        "limit_bound_by": result.limit_bound_by(),
    }


def run_one(spec: SweepSpec, index: int) -> dict[str, Any]:
    """Run draw ``index`` limiter on and off; its JSON record (see the module docstring)."""
    params = draw(spec, index)
    path = spec.scenario_path()
    return {
        "schema": SCHEMA,
        "index": index,
        "seed": spec.seed,
        "params": params,
        "on": _outcome(scenario_raw(spec, params, True), path),
        "off": _outcome(scenario_raw(spec, params, False), path),
    }
