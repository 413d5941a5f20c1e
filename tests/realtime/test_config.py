"""ControllerSpec and RealtimeConfig: typed, checked when built, picklable."""

from __future__ import annotations

import pickle

import pytest

from steadyarm import ConfigError
from steadyarm.params import LimiterParams, StanceParams
from steadyarm.realtime import ControllerSpec, RealtimeConfig
from tests.realtime.logs import ROBOT


def test_spec_from_fields_routes_each_field_to_its_type() -> None:
    """Keyword fields land in the stance or the limiter parameters."""
    spec = ControllerSpec.from_fields(friction=0.5, min_normal_force=10.0, projection="euclidean")
    assert spec.stance == StanceParams(0.5, 10.0)
    assert spec.limiter == LimiterParams(projection="euclidean")


def test_spec_builds_a_controller_with_its_params() -> None:
    """build() gives an ArmController on the spec's stance and limiter."""
    spec = ControllerSpec(stance=StanceParams(0.7, 12.0), limiter=LimiterParams(limit_fraction=0.8))
    ctrl = spec.build(ROBOT)
    assert ctrl.robot is ROBOT
    assert ctrl.stance == spec.stance and ctrl.limiter_params == spec.limiter


def test_spec_survives_pickling() -> None:
    """The spec crosses into the base process by pickle, unchanged."""
    spec = ControllerSpec.from_fields(
        friction=0.6, min_normal_force=15.0, observer_options={"gain": 40.0}
    )
    assert pickle.loads(pickle.dumps(spec)) == spec


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"stance": {"friction": 0.6}}, "stance"), ({"limiter": "task"}, "limiter")],
)
def test_spec_refuses_untyped_params(kwargs: dict[str, object], field: str) -> None:
    """A stance or limiter that is not of its type is refused naming the field."""
    with pytest.raises(ConfigError) as info:
        ControllerSpec(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


def test_spec_from_fields_refuses_unknown_and_missing_fields() -> None:
    """An unknown field, or a stance without its required fields, is refused naming it."""
    with pytest.raises(ConfigError) as info:
        ControllerSpec.from_fields(friction=0.6, min_normal_force=15.0, frictoin=0.5)
    assert info.value.field == "frictoin"
    with pytest.raises(ConfigError) as info:
        ControllerSpec.from_fields(friction=0.6)
    assert info.value.field == "min_normal_force"


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"arm_hz": 0.0}, "arm_hz"),
        ({"base_hz": 2000.0}, "base_hz"),
        ({"duration": -1.0}, "duration"),
        ({"base_mode": "fiber"}, "base_mode"),
        ({"spin": 2e-3}, "spin"),
        ({"switch_interval": 0.0}, "switch_interval"),
        ({"priority": 100}, "priority"),
        ({"priority": 0}, "priority"),
        ({"priority": True}, "priority"),
        ({"warmup_ticks": -1}, "warmup_ticks"),
        ({"cpus": ()}, "cpus"),
        ({"cpus": 1}, "cpus"),
        ({"cpus": (0, 0)}, "cpus"),
        ({"cpus": (-1,)}, "cpus"),
        ({"cpus": (True,)}, "cpus"),
        ({"cpus": (5000,)}, "cpus"),
        ({"base_cpus": "0"}, "base_cpus"),
        ({"cpus": (1,), "base_cpus": (0, 1)}, "base_cpus"),
        ({"lock_memory": 1}, "lock_memory"),
        ({"probe_misses": "yes"}, "probe_misses"),
    ],
)
def test_config_errors_name_the_field(kwargs: dict[str, object], field: str) -> None:
    """RealtimeConfig checks its fields when built."""
    with pytest.raises(ConfigError) as info:
        RealtimeConfig(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


def test_cpu_sets_are_kept_as_sorted_tuples() -> None:
    """A list of CPUs (as YAML gives) becomes a sorted tuple; the config still pickles."""
    cfg = RealtimeConfig(cpus=[1], base_cpus=[3, 0], lock_memory=True)  # type: ignore[arg-type]
    assert cfg.cpus == (1,) and cfg.base_cpus == (0, 3)
    assert pickle.loads(pickle.dumps(cfg)) == cfg
    assert RealtimeConfig().cpus is None and RealtimeConfig().lock_memory is False
