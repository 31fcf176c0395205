"""Small I/O helpers shared by every reader and writer: YAML with its node tree (for
error lines), and writes that land whole or not at all."""

from __future__ import annotations

import contextlib
import errno
import os
import re
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import IO

from .errors import OutputError

#: The largest input file read whole (bytes): a scenario, a feature map, a ``.scen`` or a
#: MovingAI map beyond it is refused unread.
MAX_INPUT_BYTES = 1 << 30


def read_input(path: str | os.PathLike, error: type[Exception], what: str = "", limit: int = MAX_INPUT_BYTES) -> str:
    """The text of the regular file `path`, or `error` naming it: a FIFO, a device
    (``/dev/zero``), a folder or a file over `limit` bytes is refused unread (opened
    without blocking, so a FIFO with no writer never hangs the reader)."""
    path = Path(path)
    label = f"{path}" if not what else f"{what} {path}"
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise error(f"{label}: cannot read: {e.strerror or e}") from e
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{label}: not a regular file (a FIFO, a device or a folder is not read)")
        if st.st_size > limit:
            raise error(f"{label}: {st.st_size} bytes, over the {limit}-byte limit of an input file")
        try:
            data = f.read(limit + 1)
        except OSError as e:
            raise error(f"{label}: cannot read: {e.strerror or e}") from e
    if len(data) > limit:
        raise error(f"{label}: over the {limit}-byte limit of an input file")
    try:
        return data.decode()
    except UnicodeDecodeError as e:
        raise error(f"{label}: not UTF-8 text (byte {e.start})") from None


def _first_int(path: str, key: str | None = None) -> int | None:
    """An integer from a /proc or /sys file: its first word, or the number after `key`."""
    try:
        with open(path) as f:
            for line in f:
                if key is None:
                    word = line.split()[0] if line.split() else ""
                    return int(word) if word.isdigit() else None
                if line.startswith(key):
                    return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        pass
    return None


def available_memory_bytes() -> int:
    """The memory this process may still take, in bytes: the least of what the machine
    has free (MemAvailable), what its cgroup allows beyond what it uses (memory.max less
    memory.current, cgroup v2) and what its address-space limit (RLIMIT_AS) leaves
    beyond its current size."""
    free = _first_int("/proc/meminfo", "MemAvailable:")
    have = free * 1024 if free is not None else os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")
    try:
        with open("/proc/self/cgroup") as f:
            rel = next((ln.strip().split("::", 1)[1] for ln in f if ln.startswith("0::")), None)
    except OSError:
        rel = None
    if rel is not None:
        base = "/sys/fs/cgroup" + rel.rstrip("/")
        cap, used = _first_int(base + "/memory.max"), _first_int(base + "/memory.current")
        if cap is not None:
            have = min(have, max(cap - (used or 0), 0))
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY:
            size = _first_int("/proc/self/status", "VmSize:")
            have = min(have, max(soft - (size or 0) * 1024, 0))
    except (ImportError, OSError, ValueError):
        pass
    return have


def cannot_write(path: str | os.PathLike, e: OSError) -> OutputError:
    """The typed error of a failed write (a full disk, a file too large, a name too
    long, no permission, a read-only file system), naming the place."""
    why = {errno.ENOSPC: "the disk is full", errno.EFBIG: "the file would be too large", errno.ENAMETOOLONG: "the name is too long"}
    return OutputError(f"{path}: cannot write: {why.get(e.errno or 0, e.strerror or str(e))}; what was there before is as it was")


def atomic_write(path: str | os.PathLike, writer: Callable[[IO[bytes]], object]) -> Path:
    """Writes `path` whole or not at all: `writer` fills a temporary file beside it,
    which then replaces it. The file gets the mode any new file would (0666 less the
    umask), not the private mode of a temporary file. A failed write (`OSError`) is an
    `OutputError` naming `path`, the old file left as it was."""
    path = Path(path)
    try:
        return _atomic_write(path, writer)
    except OSError as e:
        raise cannot_write(path, e) from e


def _atomic_write(path: Path, writer: Callable[[IO[bytes]], object]) -> Path:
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


def save_figure(fig: object, path: str | os.PathLike, **kwargs: object) -> Path:
    """A matplotlib figure written whole or not at all (`atomic_write`), in the format
    its file name says."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda f: fig.savefig(f, format=fmt, **kwargs))  # type: ignore[attr-defined]


#: prefix of the scratch folders outputs are written in before they move in: the full
#: name is ``.flbbinn-scratch-<pid>-<process start>-<random>``, which only we make
SCRATCH_PREFIX = ".flbbinn-scratch-"
_SCRATCH = re.compile(r"\.flbbinn-scratch-(\d+)-(\d+)-[A-Za-z0-9_]+")


def _started(pid: int) -> int | None:
    """When process `pid` started (clock ticks since boot, from /proc; 0 where there is
    no /proc), or None when no such process runs."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            # the name in parentheses may hold spaces: the fields after it are fixed
            return int(f.read().rsplit(b")", 1)[1].split()[19])
    except FileNotFoundError:
        return None
    except (OSError, ValueError, IndexError):
        pass
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        return 0
    return 0


def _ours_and_abandoned(folder: Path) -> bool:
    """Whether `folder` is a scratch folder a run of ours made (by its full name) whose
    process is gone (no process of that id, or one started at another time)."""
    m = _SCRATCH.fullmatch(folder.name)
    if m is None or not folder.is_dir() or folder.is_symlink():
        return False
    started = _started(int(m.group(1)))
    return started is None or (started != 0 and started != int(m.group(2)))


@contextlib.contextmanager
def scratch_dir(out_dir: Path) -> Iterator[Path]:
    """A hidden scratch folder inside `out_dir` (created when missing), removed at the
    end whatever happens; outputs are written there and then moved in, so nothing
    half-written lands. Its name holds this process's id and start time and a random
    part: scratch folders that a killed run of ours left (that process gone) are swept
    away first, and no folder of any other name is touched."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for old in out_dir.glob(f"{SCRATCH_PREFIX}*"):
        if _ours_and_abandoned(old):
            shutil.rmtree(old, ignore_errors=True)
    me = os.getpid()
    tmp = Path(tempfile.mkdtemp(dir=out_dir, prefix=f"{SCRATCH_PREFIX}{me}-{_started(me) or 0}-"))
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


def _check_new_dir(path: str | os.PathLike, what: str) -> Path:
    """`check_new_dir`'s checks."""
    p = Path(path)
    if p.exists() or p.is_symlink():
        raise OutputError(f"{what} {p}: already exists (it is written as a new folder)")
    _writable_dir(p.parent, what)
    return p


def _check_output_dir(path: str | os.PathLike, what: str = "--out") -> Path:
    """`check_output_dir`'s checks."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"{what} {p}: exists and is not a folder")
    _writable_dir(p, what)
    return p


def _place(what: str, path: str | os.PathLike, check: Callable[[], Path]) -> Path:
    """Runs an output place's `check`; an `OSError` on the way (a name too long for the
    file system, a folder that cannot be read) is an `OutputError` naming the place."""
    try:
        return check()
    except OSError as e:
        why = {errno.ENAMETOOLONG: "the name is too long for the file system"}.get(e.errno or 0, e.strerror or str(e))
        raise OutputError(f"{what} {path}: cannot be written: {why}") from None


def check_new_dir(path: str | os.PathLike, what: str) -> Path:
    """Before any work: `path` does not exist yet (not even as a dangling link) and its
    folder is one this process may write in (a bag is written as a new folder)."""
    return _place(what, path, lambda: _check_new_dir(path, what))


def check_output_dir(path: str | os.PathLike, what: str = "--out") -> Path:
    """Before any work: `path` is (or can be made) a folder this process may write in."""
    return _place(what, path, lambda: _check_output_dir(path, what))


def check_output_file(path: str | os.PathLike, what: str = "--out", reads: Iterable[str | os.PathLike | None] = ()) -> Path:
    """Before any work: `path` is a regular file (or none yet) in a folder this process
    may write in; never a device, a FIFO or a folder, which a write would replace, and
    none of the files the command `reads` (its own input is never written over)."""
    return _place(what, path, lambda: _check_output_file(path, what, reads))


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """Whether two paths name one file (the same inode, or the same resolved path when
    either is missing)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return Path(a).resolve() == Path(b).resolve()


def _check_output_file(path: str | os.PathLike, what: str = "--out", reads: Iterable[str | os.PathLike | None] = ()) -> Path:
    """`check_output_file`'s checks."""
    p = Path(path)
    for r in reads:
        if r is not None and same_file(p, r):
            raise OutputError(f"{what} {p}: is also an input of this command ({r}); no command writes over what it reads")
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
