"""Occupancy maps and their file formats: ROS ``map_server`` (yaml + pgm/png) and
MovingAI (``.map``, ``.scen``).

Convention: ``OccupancyMap.occupancy[j, i]`` is cell ``(i, j)``, column ``i`` (x to the
right) and row ``j`` counted **from the bottom** (y up), as in ROS; ``origin_m`` is the
world position of the lower-left corner of cell ``(0, 0)``. Image files store the top
row first; the readers and writers flip them.

Occupancy values follow ``nav_msgs/OccupancyGrid``: 0 free, 100 occupied, -1 unknown.
Unknown cells are never silently free: ``blocked`` counts them as obstacles unless the
map was loaded with ``unknown="free"``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, overload

import numpy as np
import yaml

from . import _core
from ._io import atomic_write, atomic_write_bytes, available_memory_bytes, read_input
from ._yaml import read_yaml
from .errors import MapError, MapFormatError, MapTooLargeError

FREE, OCCUPIED, UNKNOWN = 0, 100, -1
UnknownPolicy = Literal["obstacle", "free"]

MOVINGAI_PASSABLE = frozenset(".GS")
MOVINGAI_BLOCKED = frozenset("@OTW")


@dataclass
class OccupancyMap:
    """A 2-D occupancy grid with its resolution and origin."""

    occupancy: np.ndarray
    resolution_m: float = 1.0
    origin_m: tuple[float, float] = (0.0, 0.0)
    unknown: UnknownPolicy = "obstacle"
    source: str = "<memory>"
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        raw = np.asarray(self.occupancy)
        if raw.ndim != 2 or 0 in raw.shape:
            raise MapFormatError(f"{self.source}: occupancy must be a non-empty 2-D array")
        if raw.dtype != np.int8:
            if not (np.issubdtype(raw.dtype, np.integer) or np.issubdtype(raw.dtype, np.floating) or raw.dtype == bool):
                raise MapFormatError(f"{self.source}: occupancy of dtype {raw.dtype} must hold the numbers {UNKNOWN}, {FREE} and {OCCUPIED}")
        bad = ~np.isin(raw, (UNKNOWN, FREE, OCCUPIED))
        if bad.any():
            j, i = (int(v) for v in np.argwhere(bad)[0])
            raise MapFormatError(
                f"{self.source}: occupancy[{j}, {i}] = {raw[j, i]!r}: must be {FREE} (free), {OCCUPIED} (occupied) or {UNKNOWN} (unknown); "
                "OccupancyMap.from_occupancy_grid or from_blocked classify other values"
            )
        self.occupancy = raw.astype(np.int8)
        try:
            ox, oy = self.origin_m
            self.origin_m = (float(ox), float(oy))
        except (TypeError, ValueError):
            raise MapFormatError(f"{self.source}: origin_m = {self.origin_m!r}: must be two numbers (x, y) in metres") from None
        if not all(math.isfinite(v) and abs(v) <= 1e12 for v in self.origin_m):
            raise MapFormatError(f"{self.source}: origin_m = {self.origin_m!r}: must be finite, within 1e12 m")
        if isinstance(self.resolution_m, bool) or not isinstance(self.resolution_m, (int, float, np.floating, np.integer)):
            raise MapFormatError(f"{self.source}: resolution {self.resolution_m!r} must be a positive number")
        if not (math.isfinite(self.resolution_m) and 1e-9 <= self.resolution_m <= 1e6):
            raise MapFormatError(f"{self.source}: resolution {self.resolution_m:.6g} m must be a positive number from 1e-9 to 1e6 m")
        self.resolution_m = float(self.resolution_m)
        if self.unknown not in ("obstacle", "free"):
            raise MapFormatError(f"{self.source}: unknown={self.unknown!r} must be 'obstacle' or 'free'")

    def cropped(self, x0: int, y0: int, width: int, height: int) -> OccupancyMap:
        """The window of `width` x `height` cells whose lower-left cell is (x0, y0), in the
        same world frame (the origin moves with the window)."""
        if x0 < 0 or y0 < 0 or width < 1 or height < 1 or x0 + width > self.width or y0 + height > self.height:
            raise MapFormatError(f"{self.source}: crop {x0},{y0} {width}x{height} does not fit the {self.width}x{self.height} map")
        origin = (self.origin_m[0] + x0 * self.resolution_m, self.origin_m[1] + y0 * self.resolution_m)
        occ = self.occupancy[y0 : y0 + height, x0 : x0 + width].copy()
        meta = {**self.meta, "crop": [x0, y0, width, height]}
        return OccupancyMap(occ, self.resolution_m, origin, self.unknown, f"{self.source}[crop {x0},{y0} {width}x{height}]", meta)

    def known_part(self) -> OccupancyMap:
        """The map with every border row and column that is all unknown cut away, in the
        same world frame (itself when there is none, or when unknown cells are free):
        `learn` and the feature-map files work on it, so that a map and the same map
        cropped by a user to its known area give the same feature map and the same
        plans."""
        if self.unknown != "obstacle":
            return self
        known = self.occupancy != UNKNOWN
        rows, cols = np.flatnonzero(known.any(axis=1)), np.flatnonzero(known.any(axis=0))
        if rows.size == 0:
            return self
        y0, y1, x0, x1 = int(rows[0]), int(rows[-1]), int(cols[0]), int(cols[-1])
        if (x0, y0, x1, y1) == (0, 0, self.width - 1, self.height - 1):
            return self
        out = self.cropped(x0, y0, x1 - x0 + 1, y1 - y0 + 1)
        return OccupancyMap(out.occupancy, out.resolution_m, out.origin_m, out.unknown, self.source, {**self.meta, "known_part": out.meta["crop"]})

    def resampled(self, resolution_m: float) -> OccupancyMap:
        """The map at another resolution, same origin and extent (rounded up to whole
        cells): each new cell takes the value of the old cell its centre lies in
        (nearest neighbour), as a map saved at a finer or coarser resolution would."""
        if not (math.isfinite(resolution_m) and resolution_m > 0):
            raise MapFormatError(f"{self.source}: resolution {resolution_m!r} must be a positive number")
        w = max(1, math.ceil(self.width * self.resolution_m / resolution_m - 1e-9))
        h = max(1, math.ceil(self.height * self.resolution_m / resolution_m - 1e-9))
        ii = np.minimum(((np.arange(w) + 0.5) * resolution_m / self.resolution_m).astype(np.int64), self.width - 1)
        jj = np.minimum(((np.arange(h) + 0.5) * resolution_m / self.resolution_m).astype(np.int64), self.height - 1)
        occ = self.occupancy[np.ix_(jj, ii)]
        meta = {**self.meta, "resampled_from_m": self.resolution_m}
        return OccupancyMap(occ, float(resolution_m), self.origin_m, self.unknown, f"{self.source}@{resolution_m:g}m", meta)

    @classmethod
    def from_blocked(cls, blocked: np.ndarray, resolution_m: float = 1.0, origin_m: tuple[float, float] = (0.0, 0.0), source: str = "<memory>") -> OccupancyMap:
        """A map from a boolean (height, width) array, bottom row first: True blocked,
        False free; `resolution_m` metres a cell, the lower-left corner at `origin_m`."""
        occ = np.where(np.asarray(blocked, dtype=bool), OCCUPIED, FREE).astype(np.int8)
        return cls(occ, resolution_m, (origin_m[0], origin_m[1]), source=source)

    @classmethod
    def from_occupancy_grid(cls, msg, unknown: UnknownPolicy = "obstacle", occupied_thresh: float = 0.65, free_thresh: float = 0.196) -> OccupancyMap:
        """A map from a ROS ``nav_msgs/OccupancyGrid`` (rclpy's, a bag library's, or any
        object with its fields: ``info.resolution``, ``info.width``, ``info.height``,
        ``info.origin.position`` and ``.orientation``, ``data``, ``header.frame_id``), no
        ROS install needed. Cells of ``data`` run row by row from the origin (the bottom
        row first, as here); -1 is unknown, values from ``occupied_thresh`` x 100 up are
        occupied, up to ``free_thresh`` x 100 free, between them unknown (map_server's
        trinary reading). A rotated origin is refused (the grid must be axis-aligned)."""
        try:
            info = msg.info
            w, h, res = int(info.width), int(info.height), float(info.resolution)
            pos, q = info.origin.position, info.origin.orientation
            ox, oy = float(pos.x), float(pos.y)
            qx, qy, qz, qw = (float(v) for v in (q.x, q.y, q.z, q.w))
            data = np.asarray(msg.data, dtype=np.int16)
            frame = str(getattr(getattr(msg, "header", None), "frame_id", "") or "")
        except (AttributeError, TypeError, ValueError) as e:
            raise MapFormatError(f"<OccupancyGrid>: not an OccupancyGrid message ({e})") from None
        where = f"<OccupancyGrid {frame}>" if frame else "<OccupancyGrid>"
        if w < 1 or h < 1 or data.size != w * h:
            raise MapFormatError(f"{where}: data has {data.size} cells, info says {w} x {h}")
        if abs(qx) > 1e-9 or abs(qy) > 1e-9 or abs(2 * math.atan2(qz, qw)) > 1e-9:
            raise MapFormatError(f"{where}: the origin is rotated (quaternion {qx, qy, qz, qw}); flbbinn reads axis-aligned grids only")
        grid = data.reshape(h, w)
        occ = np.full((h, w), UNKNOWN, dtype=np.int8)
        occ[(grid >= 0) & (grid <= free_thresh * 100)] = FREE
        occ[grid >= occupied_thresh * 100] = OCCUPIED
        return cls(occ, res, (ox, oy), unknown, where, {"format": "occupancy_grid", "frame_id": frame})

    def to_occupancy_grid(self, msg=None, frame_id: str = "map"):
        """The map as a ``nav_msgs/OccupancyGrid``: fills the fields of `msg` (e.g. rclpy's
        ``OccupancyGrid()``) and returns it, or returns a namespace with the same fields.
        Free cells are 0, occupied 100, unknown -1; the origin is the lower-left corner,
        not rotated."""
        from types import SimpleNamespace as NS

        if msg is None:
            quat = NS(x=0.0, y=0.0, z=0.0, w=1.0)
            msg = NS(header=NS(frame_id=frame_id), info=NS(origin=NS(position=NS(x=0.0, y=0.0, z=0.0), orientation=quat)), data=None)
        msg.header.frame_id = frame_id
        info = msg.info
        info.resolution, info.width, info.height = float(self.resolution_m), self.width, self.height
        info.origin.position.x, info.origin.position.y = float(self.origin_m[0]), float(self.origin_m[1])
        info.origin.orientation.x = info.origin.orientation.y = info.origin.orientation.z = 0.0
        info.origin.orientation.w = 1.0
        msg.data = self.occupancy.astype(np.int8).ravel().tolist()
        return msg

    @property
    def width(self) -> int:
        """Cells across (i)."""
        return int(self.occupancy.shape[1])

    @property
    def height(self) -> int:
        """Cells down (j)."""
        return int(self.occupancy.shape[0])

    @property
    def blocked(self) -> np.ndarray:
        """Boolean (height, width), bottom row first; unknown cells per the map's policy."""
        b = self.occupancy == OCCUPIED
        if self.unknown == "obstacle":
            b = b | (self.occupancy == UNKNOWN)
        return b

    def free_count(self) -> int:
        """How many cells are free (unknown ones by the map's policy)."""
        return int((~self.blocked).sum())

    # The one world <-> cell conversion on the Python side; the core's Grid mirrors it.
    # Cell (i, j) spans [i, i + 1) x [j, j + 1) in grid coordinates; numpy arrays of
    # coordinates convert element-wise.
    @overload
    def cell_center(self, i: float, j: float) -> tuple[float, float]: ...
    @overload
    def cell_center(self, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
    def cell_center(self, i: float | np.ndarray, j: float | np.ndarray) -> tuple[float | np.ndarray, float | np.ndarray]:
        """World position (m) of the centre of cell (i, j)."""
        return (self.origin_m[0] + (i + 0.5) * self.resolution_m, self.origin_m[1] + (j + 0.5) * self.resolution_m)

    def world_to_grid(self, x: float, y: float) -> tuple[float, float]:
        """Continuous grid coordinates of a world point."""
        return ((x - self.origin_m[0]) / self.resolution_m, (y - self.origin_m[1]) / self.resolution_m)

    def grid_to_world(self, gx: float, gy: float) -> tuple[float, float]:
        """The world point (m) of continuous grid coordinates."""
        return (self.origin_m[0] + gx * self.resolution_m, self.origin_m[1] + gy * self.resolution_m)

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """The cell containing a world point (which may lie off the map)."""
        gx, gy = self.world_to_grid(x, y)
        return (math.floor(gx), math.floor(gy))

    def contains_cell(self, i: int, j: int) -> bool:
        """Whether cell (i, j) is on the map."""
        return 0 <= i < self.width and 0 <= j < self.height

    def why_blocked(self, i: int, j: int, radius_m: float) -> str:
        """Why a robot of `radius_m` cannot stand at cell (i, j), which the planning grid
        blocks: in unknown space, inside an obstacle, or closer to one than its radius."""
        if not self.contains_cell(i, j):
            return "off the map"
        v = int(self.occupancy[j, i])
        if v == UNKNOWN and self.unknown == "obstacle":
            return "in unknown space (unknown cells are obstacles)"
        if v == OCCUPIED:
            return "inside an obstacle"
        return f"closer to an obstacle than the robot's radius {radius_m:g} m"

    def files(self) -> list[str]:
        """The files this map was read from (a ROS map's yaml and its image; a MovingAI
        ``.map``): what a command must not write over."""
        if not self.source or not os.path.exists(self.source):
            return []
        out = [self.source]
        image = self.meta.get("image")
        if isinstance(image, str):
            out.append(image if os.path.isabs(image) else os.path.join(os.path.dirname(self.source), image))
        return out

    def extent_m(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) in world metres, for plots."""
        x0, y0 = self.origin_m
        return (x0, x0 + self.width * self.resolution_m, y0, y0 + self.height * self.resolution_m)


def _mark(path: Path, line: int | None) -> str:
    return f"{path}:{line}" if line else str(path)


# ---------------------------------------------------------------- ROS map_server


def read_ros(path: str | os.PathLike, unknown: UnknownPolicy = "obstacle") -> OccupancyMap:
    """Reads a ROS ``map_server`` map: the yaml and the image it names.

    Honours ``negate``, ``occupied_thresh``, ``free_thresh``, ``mode`` (trinary, scale,
    raw) and ``origin`` exactly as ``map_server`` does. In ``scale`` mode the
    intermediate band (costs 1-99) and in ``raw`` mode values other than 0..100 are
    treated like unknown cells, since the planner's grid is binary."""
    path = Path(path)
    text, doc, _ = read_yaml(path, MapFormatError)
    if not isinstance(doc, dict):
        raise MapFormatError(f"{path}: a map_server yaml must be a mapping with image, resolution, origin")
    lines = {k: n + 1 for n, row in enumerate(text.splitlines()) for k in [row.split(":", 1)[0].strip()] if ":" in row}

    def req(key):
        if key not in doc:
            raise MapFormatError(f"{path}: missing field {key!r}")
        return doc[key]

    def num(key, default=None, lo=-math.inf, hi=math.inf):
        v = doc.get(key, default) if default is not None else req(key)
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise MapFormatError(f"{_mark(path, lines.get(key))}: {key} = {doc.get(key)!r} is not a number") from None
        if not (math.isfinite(v) and lo <= v <= hi):
            raise MapFormatError(f"{_mark(path, lines.get(key))}: {key} = {v!r} must lie in [{lo}, {hi}]")
        return v

    res = num("resolution", lo=1e-9)
    if res <= 0:
        raise MapFormatError(f"{_mark(path, lines.get('resolution'))}: resolution = {res!r} must be positive")
    origin = req("origin")
    if not (isinstance(origin, list) and len(origin) in (2, 3) and all(isinstance(v, (int, float)) and math.isfinite(v) for v in origin)):
        raise MapFormatError(f"{_mark(path, lines.get('origin'))}: origin = {origin!r} must be [x, y, yaw]")
    if len(origin) == 3 and origin[2] != 0:
        raise MapFormatError(f"{_mark(path, lines.get('origin'))}: origin yaw {origin[2]} is not supported (only 0)")
    occ_t = num("occupied_thresh", 0.65, 0.0, 1.0)
    free_t = num("free_thresh", 0.196, 0.0, 1.0)
    if free_t > occ_t:
        raise MapFormatError(f"{path}: free_thresh {free_t} exceeds occupied_thresh {occ_t}")
    negate_v = num("negate", 0, 0, 1)
    if negate_v not in (0.0, 1.0):
        raise MapFormatError(f"{_mark(path, lines.get('negate'))}: negate = {doc.get('negate')!r} must be 0 or 1")
    negate = int(negate_v)
    mode = doc.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise MapFormatError(f"{_mark(path, lines.get('mode'))}: mode {mode!r} must be trinary, scale or raw")
    image = req("image")
    if not isinstance(image, str):
        raise MapFormatError(f"{_mark(path, lines.get('image'))}: image must be a file name")
    img_path = (path.parent / image) if not os.path.isabs(image) else Path(image)
    pixels = _read_image(img_path)
    occ = _classify(pixels, mode, negate, occ_t, free_t)
    meta = {"image": image, "mode": mode, "negate": negate, "occupied_thresh": occ_t, "free_thresh": free_t}
    return OccupancyMap(occ[::-1].copy(), res, (float(origin[0]), float(origin[1])), unknown, str(path), meta)


def _read_image(path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    if not path.exists():
        raise MapFormatError(f"{path}: image file not found")
    _regular(path)
    try:
        with Image.open(path) as im:
            # the header's size is checked before a pixel is read
            if im.size[0] * im.size[1] > MAX_IMAGE_PIXELS:
                raise MapTooLargeError(f"{path}: a {im.size[0]} x {im.size[1]} image is over {MAX_IMAGE_PIXELS} pixels")
            # and against the memory this process may take: the pixels, a float copy
            # (three for colour) and the grids made from them
            need = im.size[0] * im.size[1] * (8 * (3 if im.mode in ("RGB", "RGBA", "P", "PA", "LA") else 1) + 24)
            have = available_memory_bytes()
            if need > 0.8 * have:
                raise MapTooLargeError(
                    f"{path}: a {im.size[0]} x {im.size[1]} image needs about {need / 2**30:.1f} GiB to read; this process may use {have / 2**30:.1f} GiB"
                )
            im.load()
            if im.mode in ("RGB", "RGBA", "LA", "P", "PA"):
                # map_server averages the colour channels and ignores alpha
                arr = np.asarray(im.convert("RGB"), dtype=np.float64).mean(axis=2)
            elif im.mode in ("L", "1"):
                arr = np.asarray(im.convert("L"), dtype=np.float64)
            elif im.mode.startswith("I"):
                # 16-bit: Pillow scales a PGM's maxval to 65535 and keeps a PNG's 0-65535,
                # so the full scale is 65535 (never the brightest pixel: a dark map stays dark)
                arr = np.asarray(im, dtype=np.float64)
                if arr.size and (arr.min() < 0 or arr.max() > 65535):
                    raise MapFormatError(f"{path}: {im.mode} image values beyond 0-65535 (a 16-bit map image is read)")
                arr = arr * (255.0 / 65535.0)
            else:
                raise MapFormatError(f"{path}: unsupported image mode {im.mode}")
    except MapTooLargeError:
        raise
    except (UnidentifiedImageError, Image.DecompressionBombError, OSError, SyntaxError, ValueError) as e:
        raise MapFormatError(f"{path}: malformed or unsupported image: {e}") from e
    return arr


#: The largest map image read (pixels); a header claiming more is refused unread.
MAX_IMAGE_PIXELS = 1 << 28


def _regular(path: Path) -> None:
    """Maps are read from regular files only (not a device such as /dev/zero, a FIFO or a folder)."""
    if path.exists() and not path.is_file():
        raise MapFormatError(f"{path}: not a regular file")


def _classify(pixels: np.ndarray, mode: str, negate: int, occ_t: float, free_t: float) -> np.ndarray:
    out = np.full(pixels.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":
        v = np.rint(pixels).astype(np.int64)
        ok = (v >= 0) & (v <= 100)
        out[ok & (v >= occ_t * 100)] = OCCUPIED
        out[ok & (v <= free_t * 100)] = FREE
        return out
    p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
    out[p > occ_t] = OCCUPIED
    out[p < free_t] = FREE
    return out


def write_ros(m: OccupancyMap, yaml_path: str | os.PathLike, image_name: str | None = None) -> Path:
    """Writes a map as ``map_saver`` does: trinary PGM (free 254, occupied 0, unknown
    205) with occupied_thresh 0.65 and free_thresh 0.196. Files appear whole or not at all."""
    from PIL import Image

    yaml_path = Path(yaml_path)
    image_name = image_name or yaml_path.with_suffix(".pgm").name
    pix = np.full(m.occupancy.shape, 205, dtype=np.uint8)
    pix[m.occupancy == FREE] = 254
    pix[m.occupancy == OCCUPIED] = 0
    doc = {
        "image": image_name,
        "mode": "trinary",
        "resolution": float(m.resolution_m),
        "origin": [float(m.origin_m[0]), float(m.origin_m[1]), 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    img_path = yaml_path.parent / image_name
    atomic_write(img_path, lambda f: Image.fromarray(pix[::-1]).save(f, format="PPM"))
    atomic_write_bytes(yaml_path, yaml.safe_dump(doc, sort_keys=False).encode())
    return yaml_path


# ---------------------------------------------------------------- MovingAI


def read_movingai(path: str | os.PathLike) -> OccupancyMap:
    """Reads a MovingAI ``.map`` (``type octile``). Passable: ``. G S``; blocked:
    ``@ O T W``. Cells are 1 m; MovingAI cell (x, y) with y counted from the top is
    our cell (x, height - 1 - y)."""
    path = Path(path)
    lines = read_input(path, MapFormatError).splitlines()
    header: dict[str, str] = {}
    n = 0
    while n < len(lines) and lines[n].strip() != "map":
        parts = lines[n].split()
        if len(parts) != 2 or parts[0] not in ("type", "height", "width"):
            raise MapFormatError(f"{path}:{n + 1}: expected 'type', 'height', 'width' or 'map', got {lines[n]!r}")
        header[parts[0]] = parts[1]
        n += 1
    for key in ("type", "height", "width"):
        if key not in header:
            raise MapFormatError(f"{path}: header lacks {key!r}")
    if n == len(lines):
        raise MapFormatError(f"{path}: no 'map' line")
    try:
        h, w = int(header["height"]), int(header["width"])
    except ValueError:
        raise MapFormatError(f"{path}: height and width must be integers") from None
    if h <= 0 or w <= 0:
        raise MapFormatError(f"{path}: size {w}x{h} has no cells")
    rows = lines[n + 1 : n + 1 + h]
    extra = [x for x in lines[n + 1 + h :] if x.strip()]
    if len(rows) != h or extra:
        raise MapFormatError(f"{path}: header says height {h} but {len(rows) + len(extra)} rows follow")
    occ = np.empty((h, w), dtype=np.int8)
    for r, row in enumerate(rows):
        line_no = n + 2 + r
        if len(row) != w:
            raise MapFormatError(f"{path}:{line_no}: row has {len(row)} cells, header says width {w}")
        bad = set(row) - MOVINGAI_PASSABLE - MOVINGAI_BLOCKED
        if bad:
            raise MapFormatError(f"{path}:{line_no}: unknown terrain {''.join(sorted(bad))!r}")
        occ[h - 1 - r] = [FREE if ch in MOVINGAI_PASSABLE else OCCUPIED for ch in row]
    return OccupancyMap(occ, 1.0, (0.0, 0.0), "obstacle", str(path), {"format": "movingai", "type": header["type"]})


def write_movingai(m: OccupancyMap, path: str | os.PathLike) -> Path:
    """Writes a MovingAI ``.map``: ``.`` free, ``@`` blocked (unknown per the map's policy)."""
    path = Path(path)
    rows = ["".join("@" if b else "." for b in row) for row in m.blocked[::-1]]
    text = f"type octile\nheight {m.height}\nwidth {m.width}\nmap\n" + "\n".join(rows) + "\n"
    atomic_write_bytes(path, text.encode())
    return path


@dataclass(frozen=True)
class ScenQuery:
    """One ``.scen`` line; start/goal in MovingAI cells (x = column, y = row from the top)."""

    bucket: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float


def read_scen(path: str | os.PathLike) -> list[ScenQuery]:
    """Reads a MovingAI ``.scen`` file (``version 1`` and the older headerless form)."""
    path = Path(path)
    lines = read_input(path, MapFormatError).splitlines()
    out = []
    for n, line in enumerate(lines, 1):
        if not line.strip() or (n == 1 and line.startswith("version")):
            continue
        parts = line.split("\t") if "\t" in line else line.split()
        if len(parts) != 9:
            raise MapFormatError(f"{path}:{n}: expected 9 fields, got {len(parts)}")
        try:
            b, w, h, sx, sy, gx, gy = (int(parts[i]) for i in (0, 2, 3, 4, 5, 6, 7))
            opt = float(parts[8])
        except ValueError:
            raise MapFormatError(f"{path}:{n}: malformed numbers in {line!r}") from None
        out.append(ScenQuery(b, parts[1], w, h, (sx, sy), (gx, gy), opt))
    return out


def check_scen_queries(grid: OccupancyMap, queries: list[ScenQuery], source: str) -> None:
    """`MapError` unless every query is for this map's size and inside it."""
    for n, q in enumerate(queries):
        if (q.width, q.height) != (grid.width, grid.height):
            raise MapError(f"{source}: query {n} is for a {q.width}x{q.height} map, {grid.source} is {grid.width}x{grid.height}")
        for what, p in (("start", q.start), ("goal", q.goal)):
            if not grid.contains_cell(p[0], p[1]):
                raise MapError(f"{source}: query {n} {what} {p} is outside the {grid.width}x{grid.height} map")


# ---------------------------------------------------------------- dispatch


def load_map(path: str | os.PathLike, unknown: UnknownPolicy = "obstacle") -> OccupancyMap:
    """Loads a map file by its extension: ``.yaml``/``.yml`` (ROS) or ``.map`` (MovingAI)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return read_ros(path, unknown)
    if suffix == ".map":
        return read_movingai(path)
    raise MapFormatError(f"{path}: unknown map format {suffix or '(no extension)'!r}; expected .yaml (ROS map_server) or .map (MovingAI)")


# ---------------------------------------------------------------- the planning grid


def planning_blocked(grid: OccupancyMap, radius_m: float) -> np.ndarray:
    """The grid the planner and the field see: obstacles inflated by the robot radius
    (the core's one inflation rule)."""
    return _core.inflate(np.ascontiguousarray(grid.blocked), grid.resolution_m, float(radius_m))
