"""Small I/O helpers shared by the map and scenario readers."""

from __future__ import annotations

import os
from pathlib import Path

import yaml


def read_yaml(path: str | os.PathLike, error: type[Exception]):
    """Reads a YAML file; returns (text, data, node tree). Any failure raises `error`
    with the file and, for a syntax error, its line and column."""
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise error(f"{path}: cannot read: {getattr(e, 'strerror', None) or e}") from e
    try:
        root = yaml.compose(text)
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
        raise error(f"{where}: malformed yaml: {getattr(e, 'problem', None) or e}") from e
    return text, data, root
