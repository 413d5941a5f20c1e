"""YAML files read the one way: safe, each key once per mapping, merge keys by the spec.

The robot configuration and the scenarios are read here, so both refuse a key written twice
(YAML itself lets the last one win silently) and both take anchors and merge keys (``<<``) with
the YAML merge spec's precedence: a mapping's own keys override merged ones, and in
``<<: [*a, *b]`` the first mapping wins (the pinned PyYAML's own merge gets that order wrong).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from steadyarm.errors import ConfigError


def read_yaml(path: str | Path, field: str) -> Any:
    """Parse a YAML file safely, refusing repeated keys, with YAML's merge keys (``<<``).

    Args:
        path: The file.
        field: The name errors give the file (``"config"``); a repeated key is ``<field>.<key>``.

    Returns:
        The parsed document (plain mappings, lists and scalars, as ``yaml.safe_load``).

    Raises:
        ConfigError: The file is unreadable, not YAML, or repeats a key in one mapping.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ConfigError(field, str(path), "a readable YAML file") from e
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # safe_load, duplicate keys refused
    except _DuplicateKey as e:
        raise ConfigError(f"{field}.{e.key}", e.line, f"each key once in {path}") from None
    except yaml.YAMLError as e:
        raise ConfigError(field, str(path), f"valid YAML ({e})") from e


class _DuplicateKey(Exception):
    """A mapping key given twice in a YAML file (raised inside the loader)."""

    def __init__(self, key: str, line: str) -> None:
        self.key = key
        self.line = line
        super().__init__(key)


class _UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses a key written twice in one mapping (YAML lets it win).

    Merge keys (``<<: *anchor`` or ``<<: [*a, *b]``) follow the YAML merge spec: the mapping's
    own keys override merged ones, and an earlier mapping in a merge list overrides a later one.
    Only keys written in one mapping itself count as repeats.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._flat: set[int] = set()

    def flatten_mapping(self, node: yaml.MappingNode) -> None:
        """Replace the merge key of ``node`` by the pairs it brings in, lowest precedence first.

        Our own version, not PyYAML's: PyYAML 6.0.4 drops merged pairs by the identity of the key
        string, so the winner of a clash depends on whether Python interned the key
        (yaml/pyyaml#953). Here the constructor's last-wins does the overriding.
        """
        if id(node) in self._flat:  # a mapping merged or built before: done, and now flat
            return
        self._flat.add(id(node))
        self._refuse_repeats(node)  # before the merged pairs hide which keys were written here
        merged: list[tuple[yaml.Node, yaml.Node]] = []
        own: list[tuple[yaml.Node, yaml.Node]] = []
        for key_node, value_node in node.value:
            if key_node.tag != _MERGE_TAG:
                own.append((key_node, value_node))
                continue
            sources = (
                value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
            )
            for source in reversed(sources):  # the first in a merge list wins: it goes last
                if not isinstance(source, yaml.MappingNode):
                    raise yaml.constructor.ConstructorError(
                        "while merging", node.start_mark, "expected a mapping", source.start_mark
                    )
                self.flatten_mapping(source)
                merged.extend(source.value)
        # One pair per key node, its last place kept: an anchor merged along several paths
        # neither changes the winner nor grows the list exponentially.
        last = {id(k): i for i, (k, _) in enumerate(merged)}
        node.value = [p for i, p in enumerate(merged) if last[id(p[0])] == i] + own

    def _refuse_repeats(self, node: yaml.MappingNode) -> None:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                key: Any = "<<"  # two merge keys in one mapping are a repeat too
            else:
                key = self.construct_object(key_node)
            try:
                duplicate = key in seen
            except TypeError:  # unhashable: the base class reports it
                return
            if duplicate:
                raise _DuplicateKey(str(key), f"line {key_node.start_mark.line + 1}")
            seen.add(key)


_MERGE_TAG = "tag:yaml.org,2002:merge"
