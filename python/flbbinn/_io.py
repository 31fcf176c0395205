"""Small I/O helpers shared by every reader and writer: YAML with its node tree (for
error lines), and writes that land whole or not at all."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import yaml


def atomic_write(path: str | os.PathLike, writer: Callable[[IO[bytes]], object]) -> Path:
    """Writes `path` whole or not at all: `writer` fills a temporary file beside it,
    which then replaces it. The file gets the mode any new file would (0666 less the
    umask), not the private mode of a temporary file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            writer(f)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def read_yaml(path: str | os.PathLike, error: type[Exception]) -> tuple[str, Any, yaml.Node | None]:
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
