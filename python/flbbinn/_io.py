"""Small I/O helpers shared by every reader and writer: YAML with its node tree (for
error lines), and writes that land whole or not at all."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO

from .errors import OutputError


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


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """`atomic_write` of bytes already made."""
    return atomic_write(path, lambda f: f.write(data))


#: prefix of the scratch folders outputs are written in before they move in
SCRATCH_PREFIX = ".flbbinn-"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def scratch_dir(out_dir: Path) -> Iterator[Path]:
    """A hidden scratch folder inside `out_dir` (created when missing), removed at the
    end whatever happens; outputs are written there and then moved in, so nothing
    half-written lands. Its name holds this process's id: scratch folders that a killed
    run left (their process gone) are swept away first."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for old in out_dir.glob(f"{SCRATCH_PREFIX}*"):
        pid = old.name[len(SCRATCH_PREFIX) :].split("-", 1)[0]
        if old.is_dir() and not old.is_symlink() and pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(old, ignore_errors=True)
    tmp = Path(tempfile.mkdtemp(dir=out_dir, prefix=f"{SCRATCH_PREFIX}{os.getpid()}-"))
    try:
        yield tmp
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _writable_dir(d: Path, what: str) -> None:
    """`d` (or the nearest folder above it that exists) is a folder this process may write in."""
    probe = d
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise OutputError(f"{what} {d}: {probe} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {d}: {probe} is not writable")


def check_output_dir(path: str | os.PathLike, what: str = "--out") -> Path:
    """Before any work: `path` is (or can be made) a folder this process may write in."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"{what} {p}: exists and is not a folder")
    _writable_dir(p, what)
    return p


def check_output_file(path: str | os.PathLike, what: str = "--out") -> Path:
    """Before any work: `path` is a regular file (or none yet) in a folder this process
    may write in; never a device, a FIFO or a folder, which a write would replace."""
    p = Path(path)
    if p.exists() or p.is_symlink():
        if not p.is_file() or p.is_symlink():
            raise OutputError(f"{what} {p}: exists and is not a regular file (a device, a FIFO, a link or a folder is never replaced)")
    _writable_dir(p.parent, what)
    return p


def safe_name(name: str) -> str:
    """`name` as one file name: no folder separators, no leading dots (a scenario's name
    cannot put a figure outside its folder)."""
    out = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name).lstrip(".")
    return out or "unnamed"
