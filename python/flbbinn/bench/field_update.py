"""One synchronous field update: Rust core (1 and N threads) against a straightforward
vectorised numpy version of the same exact step, and against the bound that this
machine's memory bandwidth sets for one pass, all measured in the same run.

Run: ``python -m flbbinn.bench.field_update [--out docs/benchmarks/field_update.md]``
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from .. import _core

# one pass reads the activity (8 B) and the input code (1 B) and writes the activity (8 B)
BYTES_PER_NEURON = 17


def numpy_step(z: np.ndarray, inp: np.ndarray, dt: float, A: float = 5.0, B: float = 1.0, D: float = 1.0, mu: float = 1.0, E: float = 70.0) -> np.ndarray:
    """The exact step of plain BINN (beta = 0) on a zero-padded array, vectorised."""
    p = np.maximum(z, 0.0)
    wd = mu / np.sqrt(2.0)
    se = mu * (p[1:-1, 2:] + p[1:-1, :-2] + p[2:, 1:-1] + p[:-2, 1:-1]) + wd * (p[2:, 2:] + p[2:, :-2] + p[:-2, 2:] + p[:-2, :-2])
    se = se + E * (inp == 1)
    si = E * (inp == -1)
    rate = A + se + si
    zs = (B * se - D * si) / rate
    out = np.zeros_like(z)
    out[1:-1, 1:-1] = zs + (z[1:-1, 1:-1] - zs) * np.exp(-rate * dt)
    return out


def time_numpy(n: int, repeats: int) -> list[float]:
    """The seconds of each of `repeats` numpy updates of an n x n field (after three to warm up)."""
    z = np.zeros((n + 2, n + 2))
    inp = np.zeros((n, n), dtype=np.int8)
    inp[n // 2, n // 2] = 1
    for _ in range(3):
        z = numpy_step(z, inp, 0.1)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        z = numpy_step(z, inp, 0.1)
        times.append(time.perf_counter() - t)
    return times


def run(sizes: tuple[int, ...] = (70, 512, 2048), threads: int | None = None) -> dict:
    """Median time of one update over many (each timed alone), for every contender."""
    threads = threads or os.cpu_count() or 1
    bw = float(np.median([_core.bench_memory_bandwidth(256 << 20, 3, threads) for _ in range(5)]))
    bound = bw / BYTES_PER_NEURON
    rows = []
    for n in sizes:
        reps = max(30, int(1e8 / (n * n)))
        cells = n * n
        t1 = float(np.median(_core.bench_field_update(n, n, reps, 1)))
        tn = float(np.median(_core.bench_field_update(n, n, reps, threads)))
        tnp = float(np.median(time_numpy(n, max(10, reps // 10))))
        rows.append(
            {
                "size": f"{n}x{n}",
                "numpy_Mups": cells / tnp / 1e6,
                "rust_1t_Mups": cells / t1 / 1e6,
                "rust_nt_Mups": cells / tn / 1e6,
                "speedup_per_core": tnp / t1,
                "fraction_of_bound": (cells / tn) / bound,
            }
        )
    return {"threads": threads, "bandwidth_GBps": bw / 1e9, "bound_Mups": bound / 1e6, "rows": rows}


def to_markdown(r: dict) -> str:
    """The benchmark's table and the machine it ran on, as markdown."""
    lines = [
        "# Field update benchmark",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, numpy {np.__version__}. "
        f"Memory bandwidth (parallel copy of 256 MiB, read + written bytes, median of 5, {r['threads']} threads): "
        f"**{r['bandwidth_GBps']:.1f} GB/s**, so one pass "
        f"over {BYTES_PER_NEURON} B per neuron (read activity 8 B and input 1 B, write activity 8 B) is bounded "
        f"by **{r['bound_Mups']:.0f} M neuron-updates/s**.",
        "",
        f"| map | numpy (M/s) | Rust, 1 thread (M/s) | Rust, {r['threads']} threads (M/s) | Rust 1 thread / numpy | fraction of bandwidth bound |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for row in r["rows"]:
        lines.append(
            f"| {row['size']} | {row['numpy_Mups']:.1f} | {row['rust_1t_Mups']:.1f} | {row['rust_nt_Mups']:.1f} | "
            f"{row['speedup_per_core']:.1f}x | {100 * row['fraction_of_bound']:.0f} % |"
        )
    lines += [
        "",
        "One update is one synchronous exact step (equation (7), beta = 0, A = 5) of every neuron of an "
        "obstacle-free map, from a settled field so that every neuron takes the regular linear-arithmetic path; "
        "each figure is the median over many updates timed one by one. numpy is the same step written with array "
        "slicing (`flbbinn.bench.field_update.numpy_step`), single-threaded. M/s = million neuron-updates per second. "
        "The copy that sets the bound uses `memcpy` (`copy_from_slice`), which for large buffers may use non-temporal "
        "stores that skip the read-for-ownership the field update's stores pay; if so, the bound is on the strict side "
        "(not measured separately).",
        "",
        "Regenerate with `python -m flbbinn.bench.field_update --out docs/benchmarks/field_update.md`.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    """The command line: ``python -m flbbinn.bench.field_update``."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", help="write the markdown table here too")
    ap.add_argument("--sizes", default="70,512,2048")
    a = ap.parse_args()
    r = run(tuple(int(s) for s in a.sizes.split(",")))
    md = to_markdown(r)
    print(md)
    if a.out:
        os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
        with open(a.out, "w") as f:
            f.write(md)


if __name__ == "__main__":
    main()
