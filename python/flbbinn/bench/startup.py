"""How long the command line takes to start: ``flbbinn --help`` against a bare
``python -c pass`` (the floor no Python program beats) and against importing the
compute (flbbinn.api: numpy, pydantic, the scenarios and the native module), which is
what every command paid before the package loaded lazily (flbbinn._lazy). Each command
runs `--runs` times, interleaved, in fresh processes; the table gives the median and
the fastest wall time.

Run: ``python -m flbbinn.bench.startup [--runs 20] [--out docs/benchmarks/startup.md]``
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

from .._io import atomic_write_bytes
from .._version import __version__

#: (label, argv): what is timed
COMMANDS: list[tuple[str, list[str]]] = [
    ("python -c pass (the floor)", [sys.executable, "-c", "pass"]),
    ("import flbbinn", [sys.executable, "-c", "import flbbinn"]),
    ("flbbinn --help", [sys.executable, "-m", "flbbinn.cli", "--help"]),
    ("flbbinn plan --help", [sys.executable, "-m", "flbbinn.cli", "plan", "--help"]),
    ("import flbbinn.api (the compute, eagerly)", [sys.executable, "-c", "import flbbinn.api"]),
]


def measure(runs: int) -> dict[str, list[float]]:
    """Wall seconds of each command, `runs` times, the commands interleaved."""
    times: dict[str, list[float]] = {label: [] for label, _ in COMMANDS}
    for _ in range(runs):
        for label, argv in COMMANDS:
            t = time.perf_counter()
            subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            times[label].append(time.perf_counter() - t)
    return times


def table(times: dict[str, list[float]]) -> str:
    runs = len(next(iter(times.values())))
    lines = [
        f"# Start-up time of the command line (flbbinn {__version__})",
        "",
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
        f"{runs} runs of each, interleaved, each in a fresh process (wall time). "
        "Target (issue 18): `flbbinn --help` under 0.3 s.",
        "",
        "| command | median s | fastest s |",
        "| --- | --- | --- |",
    ]
    for label, ts in times.items():
        lines.append(f"| `{label}` | {statistics.median(ts):.3f} | {min(ts):.3f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=20, help="runs of each command (default 20)")
    ap.add_argument("--out", type=Path, help="write the markdown table here too")
    args = ap.parse_args(argv)
    md = table(measure(args.runs))
    print(md, end="")
    if args.out is not None:
        atomic_write_bytes(args.out, md.encode())


if __name__ == "__main__":
    main()
