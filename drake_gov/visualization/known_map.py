"""Drawing what a sensed run knew: the known free space K, what it saw of each obstacle, its last path."""

from __future__ import annotations

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, PathPatch
from matplotlib.path import Path

#: K's fill and frontier, the seen hulls, the last planned path.
KNOWN_FILL = "#9ecae1"
FRONTIER = "#3182bd"
SEEN = "#ff7f0e"
PLANNED = "#6a3d9a"


def _polygon_path(polygon) -> Path:
    """A matplotlib Path of a shapely polygon with its holes (even-odd filled)."""
    rings = [np.asarray(polygon.exterior.coords)] + [np.asarray(r.coords) for r in polygon.interiors]
    vertices = np.vstack(rings)
    codes = np.concatenate([[Path.MOVETO] + [Path.LINETO] * (len(r) - 2) + [Path.CLOSEPOLY] for r in rings])
    return Path(vertices, codes)


def plot_known_map(ax, known, planned_path=None) -> list:
    """Draws K (light fill, its frontier in blue), each obstacle's seen hull (red) and the last
    planned path (purple, dashed) on ``ax``; returns the legend handles."""
    for polygon in getattr(known.region, "geoms", [known.region]):
        if polygon.geom_type != "Polygon":
            continue
        ax.add_patch(PathPatch(_polygon_path(polygon), facecolor=KNOWN_FILL, edgecolor=FRONTIER, lw=0.8,
                               alpha=0.45, zorder=1))
    for hull in known.seen.values():
        points = np.asarray(hull.exterior.coords if hull.geom_type == "Polygon" else hull.coords)
        ax.plot(points[:, 0], points[:, 1], color=SEEN, lw=1.6, zorder=4)
    handles = [Patch(facecolor=KNOWN_FILL, edgecolor=FRONTIER, alpha=0.6, label="known free space K"),
               Line2D([], [], color=SEEN, lw=1.6, label="obstacle seen")]
    if planned_path is not None:
        ax.plot(planned_path[:, 0], planned_path[:, 1], "--", color=PLANNED, lw=1.2, zorder=3)
        handles.append(Line2D([], [], color=PLANNED, ls="--", label="last planned path"))
    return handles
