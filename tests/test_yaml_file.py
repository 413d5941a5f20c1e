"""The one YAML reader: keys once per mapping, merge keys by the spec, for configs and scenarios."""

from __future__ import annotations

from pathlib import Path

import pytest

from steadyarm import ConfigError
from steadyarm.sim.scenario import load_scenario
from steadyarm.yaml_file import read_yaml


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "file.yaml"
    path.write_text(text)
    return path


def test_merge_keys_follow_the_spec(tmp_path: Path) -> None:
    """Own keys override merged ones; in a list of merges the first mapping wins."""
    data = read_yaml(
        write(
            tmp_path, "a: &a {k: 1, kk: 1}\nb: &b {k: 2, kk: 2, j: 2}\nc: {<<: [*a, *b], j: 3}\n"
        ),
        "file",
    )
    assert data["c"] == {"k": 1, "kk": 1, "j": 3}


def test_a_key_written_twice_is_refused(tmp_path: Path) -> None:
    """YAML would keep the last value silently; the reader names the key and the line."""
    with pytest.raises(ConfigError, match=r"^file\.x: got 'line 3'"):
        read_yaml(write(tmp_path, "a: 1\nx: 2\nx: 3\n"), "file")


def test_scenarios_take_anchors_and_refuse_repeats(tmp_path: Path) -> None:
    """A scenario file reads the same way as a robot configuration."""
    text = (
        "name: merged\nrobot: spot-arm\n"
        "limiter: &lim {enabled: true, limit_fraction: 0.8}\n"
        "task: {<<: {kind: push-wall, push_force: 30.0}, push_force: 40.0}\n"
    )
    scenario = load_scenario(write(tmp_path, text))
    assert scenario.task.params["push_force"] == 40.0 and scenario.limiter.limit_fraction == 0.8
    with pytest.raises(ConfigError, match=r"^scenario\.seed"):
        load_scenario(write(tmp_path, text + "seed: 1\nseed: 2\n"))
