"""Occupancy-grid maps (ROS map_server) as worlds, and worlds as maps.

A map is a YAML file::

    image: floor.pgm          # relative to the YAML file
    resolution: 0.05          # metres per cell
    origin: [x, y, yaw]       # the lower-left cell's corner, and the map's rotation [rad]
    occupied_thresh: 0.65
    free_thresh: 0.196
    negate: 0
    mode: trinary             # or scale, raw

and an image read with Pillow. As map_server does, a pixel's occupancy is
p = (255 - v) / 255 (p = v / 255 with ``negate``; in ``raw`` mode p = v / 100,
255 unknown); p > occupied_thresh is occupied, p < free_thresh free, anything
between unknown. Unknown cells are obstacles by default (the safe side).

Occupied cells become obstacles exactly: the union of occupied cells, merged
into few axis-aligned rectangles (maximal runs in each row, merged down the
rows while they repeat), rotated about the origin by its yaw. The map's border
is the workspace (an unrotated map) or walls one cell thick around it (a
rotated one). Nothing is approximated: every cell centre that is occupied lies
in an obstacle, every free one outside.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
import yaml

from drake_gov._validation import InputError
from drake_gov.geometry import World
from drake_gov.geometry.obstacles import polygon_obstacles

MODES = ("trinary", "scale", "raw")
#: The unknown value of a raw map (map_server's convention).
RAW_UNKNOWN = 255


class MapFileError(InputError):
    """A map that cannot be read: names the file and what is wrong."""


@dataclass
class OccupancyMap:
    """A map's cells and where they are.

    Attributes:
        occupied: (rows, cols) bool, row 0 the image's top row.
        unknown: (rows, cols) bool.
        resolution: cell size [m].
        origin: (x, y, yaw) of the lower-left cell's outer corner [m, m, rad].
    """

    occupied: np.ndarray
    unknown: np.ndarray
    resolution: float
    origin: tuple

    @property
    def shape(self) -> tuple:
        return self.occupied.shape

    def cell_centres(self) -> np.ndarray:
        """(rows, cols, 2) world coordinates of every cell's centre."""
        rows, cols = self.shape
        r, c = np.mgrid[:rows, :cols]
        local = np.stack([(c + 0.5) * self.resolution, (rows - 1 - r + 0.5) * self.resolution], axis=-1)
        return self.to_world(local)

    def to_world(self, local: np.ndarray) -> np.ndarray:
        """Map-frame points (..., 2) [m] to the world: rotated by yaw about the origin."""
        x, y, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        return np.stack([x + c * local[..., 0] - s * local[..., 1], y + s * local[..., 0] + c * local[..., 1]],
                        axis=-1)


def _number(data: dict, key: str, source: str, default=None) -> float:
    if key not in data:
        if default is None:
            raise MapFileError(f"{source}: {key}: missing")
        return default
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MapFileError(f"{source}: {key}: expected a number, got {value!r}")
    return float(value)


def load_map(path, unknown: str = "occupied") -> OccupancyMap:
    """An OccupancyMap from a map_server YAML file and its image.

    Args:
        path: the YAML file.
        unknown: "occupied" (the safe side, default) or "free".

    Raises:
        MapFileError: one line naming the file and the entry.
    """
    from PIL import Image, UnidentifiedImageError  # Pillow: loaded by the first map

    source = str(path)
    if unknown not in ("occupied", "free"):
        raise MapFileError(f"{source}: unknown: expected occupied or free, got {unknown!r}")
    try:
        with open(path, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except OSError as error:
        raise MapFileError(f"{source}: cannot read the map file ({error.strerror})") from None
    except yaml.YAMLError as error:
        raise MapFileError(f"{source}: not a map file (YAML: {str(error).splitlines()[0]})") from None
    if not isinstance(data, dict) or "image" not in data:
        raise MapFileError(f"{source}: not a map file: expected image, resolution and origin entries")
    resolution = _number(data, "resolution", source)
    if resolution <= 0:
        raise MapFileError(f"{source}: resolution: expected a number > 0 [m], got {resolution}")
    origin = data.get("origin")
    if not (isinstance(origin, list) and len(origin) == 3 and all(isinstance(v, (int, float)) for v in origin)):
        raise MapFileError(f"{source}: origin: expected [x, y, yaw], got {origin!r}")
    occupied_thresh = _number(data, "occupied_thresh", source, 0.65)
    free_thresh = _number(data, "free_thresh", source, 0.196)
    if not 0.0 <= free_thresh <= occupied_thresh <= 1.0:
        raise MapFileError(f"{source}: free_thresh {free_thresh} and occupied_thresh {occupied_thresh}: "
                           "expected 0 <= free_thresh <= occupied_thresh <= 1")
    mode = data.get("mode", "trinary")
    if mode not in MODES:
        raise MapFileError(f"{source}: mode: expected one of {', '.join(MODES)}, got {mode!r}")
    negate = bool(data.get("negate", 0))
    image_path = os.path.join(os.path.dirname(os.path.abspath(source)), str(data["image"]))
    try:
        with Image.open(image_path) as image:
            pixels = np.asarray(image.convert("L"), dtype=float)
    except FileNotFoundError:
        raise MapFileError(f"{source}: image: {data['image']} does not exist") from None
    except (UnidentifiedImageError, OSError) as error:
        raise MapFileError(f"{source}: image: {data['image']} is not an image ({error})") from None
    if mode == "raw":
        unknown_cells = pixels == RAW_UNKNOWN
        p = np.where(unknown_cells, np.nan, pixels / 100.0)
    else:
        p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
        unknown_cells = np.zeros(p.shape, bool)
    occupied = p > occupied_thresh
    free = p < free_thresh
    unknown_cells = unknown_cells | ~(occupied | free)
    if unknown == "occupied":
        occupied = occupied | unknown_cells
    return OccupancyMap(occupied=occupied, unknown=unknown_cells, resolution=resolution,
                        origin=(float(origin[0]), float(origin[1]), float(origin[2])))


def rectangles(occupied: np.ndarray) -> list[tuple[int, int, int, int]]:
    """The occupied cells as disjoint rectangles (row0, row1, col0, col1), half-open:
    maximal runs of each row, merged down the rows while the same run repeats."""
    rows = occupied.shape[0]
    open_runs: dict = {}  # (col0, col1) -> first row
    found = []
    for r in range(rows + 1):
        runs = set()
        if r < rows:
            line = np.r_[False, occupied[r], False].astype(np.int8)
            edges = np.flatnonzero(np.diff(line))
            runs = set(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))
        for run in list(open_runs):
            if run not in runs:
                found.append((open_runs.pop(run), r, run[0], run[1]))
        for run in runs:
            open_runs.setdefault(run, r)
    return found


def map_obstacles(grid: OccupancyMap) -> list:
    """The rectangles of occupied cells as Obstacles (their corners, counter-clockwise, in the
    world), built without a hull each (geometry.obstacles.polygon_obstacles)."""

    rows = grid.shape[0]
    found = np.array(rectangles(grid.occupied), float).reshape(-1, 4)
    r0, r1, c0, c1 = found.T * grid.resolution
    # Image row r spans y in [(rows - 1 - r) res, (rows - r) res] in the map frame.
    top = rows * grid.resolution
    low_y, high_y = top - r1, top - r0
    corners = np.stack([np.column_stack([c0, low_y]), np.column_stack([c1, low_y]),
                        np.column_stack([c1, high_y]), np.column_stack([c0, high_y])], axis=1)
    return polygon_obstacles(grid.to_world(corners))


def map_bounds(grid: OccupancyMap) -> tuple[list[np.ndarray], tuple | None]:
    """(obstacles, workspace) of a map: its occupied cells' rectangles and its border as
    the workspace (lower, upper), or, for a rotated map, walls one cell thick around it
    among the obstacles and no workspace."""
    obstacles = map_obstacles(grid)
    rows, cols = grid.shape
    size = np.array([cols, rows]) * grid.resolution
    if grid.origin[2] == 0.0:
        lower = np.array(grid.origin[:2])
        return obstacles, (lower, lower + size)
    w = grid.resolution
    walls = [(-w, -w, size[0] + w, 0.0), (-w, size[1], size[0] + w, size[1] + w),
             (-w, 0.0, 0.0, size[1]), (size[0], 0.0, size[0] + w, size[1])]

    corners = np.array([[[x0, y0], [x1, y0], [x1, y1], [x0, y1]] for x0, y0, x1, y1 in walls])
    return obstacles + polygon_obstacles(grid.to_world(corners)), None


def map_world(grid: OccupancyMap, robot_radius: float):
    """The World of a map (map_bounds: its cells as obstacles, its border as the workspace)."""

    obstacles, workspace = map_bounds(grid)
    return World(obstacles, robot_radius, workspace)


def rasterize(world, resolution: float, out_yaml, image_name: str | None = None) -> OccupancyMap:
    """Writes a world as a map_server map (trinary PGM + YAML) over its workspace: a cell is
    occupied when its centre is in an obstacle (not inflated). Returns the map written.

    Raises:
        InputError: a 3-D world, a world without a workspace, resolution <= 0.
    """
    from PIL import Image  # Pillow: loaded by the first map

    if world.dim != 2 or world.workspace is None:
        raise InputError("rasterize needs a 2-D world with a workspace")
    if not (isinstance(resolution, (int, float)) and resolution > 0):
        raise InputError(f"resolution must be a number > 0 [m], got {resolution!r}")
    lower, upper = (np.asarray(v, float) for v in world.workspace)
    cols, rows = (int(math.ceil(v)) for v in (upper - lower) / resolution)
    grid = OccupancyMap(np.zeros((rows, cols), bool), np.zeros((rows, cols), bool), float(resolution),
                        (float(lower[0]), float(lower[1]), 0.0))
    centres = grid.cell_centres().reshape(-1, 2)
    inside = np.zeros(len(centres), bool)
    for obstacle in world.convex_obstacles:  # point in convex polygon: every facet inequality
        inside |= np.all(centres @ obstacle.normals.T <= obstacle.offsets + 1e-12, axis=1)
    grid.occupied[:] = inside.reshape(rows, cols)
    image_name = image_name or os.path.splitext(os.path.basename(str(out_yaml)))[0] + ".pgm"
    folder = os.path.dirname(os.path.abspath(str(out_yaml)))
    Image.fromarray(np.where(grid.occupied, 0, 254).astype(np.uint8), mode="L").save(os.path.join(folder, image_name))
    with open(out_yaml, "w", encoding="utf-8") as f:
        yaml.safe_dump({"image": image_name, "resolution": float(resolution), "origin": [float(lower[0]),
                        float(lower[1]), 0.0], "occupied_thresh": 0.65, "free_thresh": 0.196, "negate": 0,
                        "mode": "trinary"}, f, sort_keys=False)
    return grid
