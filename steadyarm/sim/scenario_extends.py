"""A scenario file that extends another: ``extends:`` and the keys that change.

A variant of a scenario (a fault injected, another floor) repeats every parameter of the
scenario it varies unless it can name it::

    extends: push-wall           # a shipped scenario by name, or a file (``../push-wall.yaml``,
                                 # relative to this file's folder)
    name: push-wall-shove
    faults:
      - {kind: shove, force: [0, 100, 0], start: 2.5, duration: 0.2}

The mapping read is the extended one's with this file's keys on top: a mapping (``task``,
``limiter``, ``robots``, ...) merges key by key, at every depth; anything else (a list such as
``faults`` or ``gait``, a scalar, ``limiter: off``) replaces the extended value. A chain of
files may extend each other; a cycle is a :class:`~steadyarm.errors.ConfigError`. Relative robot
files keep meaning the extended file's folder.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from steadyarm.errors import ConfigError
from steadyarm.yaml_file import read_yaml

SHIPPED_DIR = Path(__file__).with_name("scenarios")
"""Where a scenario named without a file suffix is looked up (the shipped scenarios)."""


def read_scenario_file(path: str | Path) -> dict[str, Any]:
    """The mapping of a scenario file, ``extends:`` resolved (the module docstring).

    Args:
        path: The scenario file.

    Raises:
        ConfigError: A file is missing or not YAML, ``extends`` names no scenario, or the
            files extend each other in a cycle.
    """
    return _read(Path(path), ())


def resolve_extends(raw: Any, base_dir: Path | None) -> Any:
    """``raw`` with its ``extends:`` (if any) resolved against ``base_dir`` (default: cwd).

    A mapping that is not a scenario is returned as it is, for the scenario's own checks.
    """
    if not isinstance(raw, Mapping) or "extends" not in raw:
        return raw
    return _extend(raw, base_dir or Path.cwd(), ())


def _read(path: Path, chain: tuple[Path, ...]) -> dict[str, Any]:
    here = path.resolve()
    if here in chain:
        names = " -> ".join(p.name for p in (*chain, here))
        raise ConfigError("extends", str(path), f"a scenario that does not extend itself ({names})")
    raw = read_yaml(path, "scenario")
    if not isinstance(raw, Mapping):
        raise ConfigError("scenario", raw, f"a mapping of scenario keys in {path}")
    out = _extend(raw, path.parent, (*chain, here))
    robot = out.get("robot")
    if isinstance(robot, Mapping):  # relative files mean this file's folder wherever it is read
        out["robot"] = {
            k: str(here.parent / v) if isinstance(v, str) and not Path(v).is_absolute() else v
            for k, v in robot.items()
        }
    return out


def _extend(raw: Mapping[str, Any], folder: Path, chain: tuple[Path, ...]) -> dict[str, Any]:
    if "extends" not in raw:
        return dict(raw)
    base = _read(_extended_file(raw["extends"], folder), chain)
    own = {k: v for k, v in raw.items() if k != "extends"}
    return _merge(base, own)


def _extended_file(value: Any, folder: Path) -> Path:
    path = None
    if isinstance(value, str) and value:
        if value.endswith((".yaml", ".yml")) or "/" in value:
            path = Path(value) if Path(value).is_absolute() else folder / value
        else:
            path = SHIPPED_DIR / f"{value}.yaml"
    if path is None or not path.is_file():
        shipped = ", ".join(sorted(p.stem for p in SHIPPED_DIR.glob("*.yaml")))
        where = "a scenario file" if path is None else f"an existing file ({path})"
        raise ConfigError("extends", value, f"a shipped scenario ({shipped}) or {where}")
    return path


def _merge(base: Mapping[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        below = out.get(key)
        if isinstance(value, Mapping) and isinstance(below, Mapping):
            out[key] = _merge(below, value)
        else:
            out[key] = value
    return out
