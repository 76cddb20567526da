"""Geometry: convex obstacles, the World and its exact clearances.

- ``obstacles``: parsing and the Obstacle type.
- ``merge``: exact merging of 2-D pieces whose union is convex.
- ``scene``: the broad phase: SceneGraph tiles, slivers, candidate lists.
- ``narrow_2d``: exact 2-D distances (points, polygons, arc hulls), compiled with numba.
- ``narrow_3d``: exact 3-D polytope distances (NNLS), certified.
- ``narrow_ellipsoid``: exact ellipsoid-polytope distances (2-D and 3-D), compiled with numba.
- ``narrow_qp``: certified QP distances (the 3-D polytope fallback), SolverFailure.
- ``caches``: the query caches, in one place.
- ``world``: the World facade; ``world_like``: the WorldLike protocol.
"""

from drake_gov.geometry.narrow_qp import SolverFailure
from drake_gov.geometry.obstacles import Obstacle, box_vertices, parse_obstacle
from drake_gov.geometry.world import World
from drake_gov.geometry.world_like import WorldDefaults, WorldLike, as_world

__all__ = ["World", "WorldLike", "WorldDefaults", "as_world",
           "SolverFailure", "Obstacle", "parse_obstacle", "box_vertices"]
