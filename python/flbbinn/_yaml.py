"""Reading YAML files (scenarios, ROS map_server maps, sweeps) with every failure
named by file, line and column."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from ._io import read_input

#: yaml's C parser where it is built (libyaml), else its pure-Python one
_Composer = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _UniqueKeys(yaml.constructor.SafeConstructor):
    """yaml's safe constructor, but a key given twice in one mapping is an error (the
    safe loader keeps the last and drops the first without a word)."""

    def construct_mapping(self, node, deep=False):  # type: ignore[no-untyped-def]
        seen: dict = {}
        for k, _ in node.value:
            key = self.construct_object(k, deep=deep)
            try:
                dup = key in seen
            except TypeError:
                continue
            if dup:
                raise yaml.constructor.ConstructorError(None, None, f"key {key!r} given twice (first at line {seen[key]})", k.start_mark)
            seen[key] = k.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | os.PathLike, error: type[Exception]) -> tuple[str, Any, yaml.Node | None]:
    """Reads a YAML file; returns (text, data, node tree). Any failure raises `error`
    with the file and, for a syntax error, its line and column. The text is parsed once
    (by libyaml where built); the data are built from the node tree, so a refusal of a
    million-point file comes in seconds. Only a regular file is read
    (`_io.read_input`)."""
    path = Path(path)
    text = read_input(path, error)
    try:
        root = yaml.compose(text, Loader=_Composer)
        data = None if root is None else _UniqueKeys().construct_document(root)
    except RecursionError:
        raise error(f"{path}: malformed yaml: nested too deeply") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
        raise error(f"{where}: malformed yaml: {getattr(e, 'problem', None) or e}") from e
    return text, data, root
