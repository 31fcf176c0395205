"""The ``flbbinn`` command line: the commands of each module, registered on one app."""

from __future__ import annotations

import signal
import sys

from ..errors import FlbbinnError
from .common import app, console

# isort: off
# each module registers its commands on `app`, in the order `--help` lists them
from . import runs, learning, tools, bench, plan  # noqa: F401, E402

# isort: on


def _terminated(signum, frame) -> None:
    """SIGTERM ends a command as Ctrl-C does, its scratch folders removed on the way out."""
    raise SystemExit(128 + signum)


def main() -> None:
    """The `flbbinn` command line."""
    signal.signal(signal.SIGTERM, _terminated)
    try:
        app()
    except FlbbinnError as e:  # pragma: no cover - commands handle their own
        console.print(f"error: {e}", style="red", markup=False)
        sys.exit(2)


__all__ = ["app", "main"]
