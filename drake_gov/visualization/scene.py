"""The scene a playback shows around a run: the world drawn once, the camera framing it.

``draw_world`` draws a World's obstacles, inflated bands and workspace walls under one
meshcat path (every navigation sharing the meshcat shares the drawing); ``set_camera``
frames the scenario's scene box (``scene_box``), which the recorded file's and the live
page's framing script keep whole in any window (visualization.playback, live_page).
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Box, Rgba
from pydrake.math import RigidTransform
from scipy.spatial import ConvexHull

from drake_gov.visualization.outlines import prism_mesh

OBSTACLE = Rgba(0.05, 0.05, 0.05, 1.0)
INFLATED = Rgba(0.72, 0.72, 0.72, 1.0)  # opaque: the bands are one union, nothing overlaps

#: Width of the 2-D workspace walls drawn (fraction of the workspace's size).
WALL_WIDTH = 0.004
#: Ambient light intensity of 2-D scenes, the only light there: three.js's Phong
#: materials then show about their own colour (measured in Chromium: black stays black,
#: the grey band its grey, the robot one blue).
FLAT_LIGHT = 3.0
#: Empty space around the scene in a 2-D view (fraction of its size).
FRAME_MARGIN = 0.08


def draw_world(meshcat, world_model, world: str, dim: int) -> None:
    """Draws a World under the meshcat path ``world``: the obstacles (black; 3-D translucent
    grey), in 2-D their bands inflated by the robot radius (one grey union) and the workspace
    walls as thin boxes (3-D: its box's edges)."""
    m, rho = meshcat, world_model.robot_radius
    m.Delete(world)
    if dim == 2 and world_model.obstacles:
        v, f = band_mesh(world_model.obstacles, rho, -0.035)
        m.SetTriangleMesh(f"{world}/inflated", v, f, INFLATED)
    for i, vertices in enumerate(world_model.obstacles):
        if dim == 2:
            v, f = prism_mesh(vertices, -0.02, 0.0)
            m.SetTriangleMesh(f"{world}/obstacles/{i}", v, f, OBSTACLE)
        else:
            hull = ConvexHull(vertices)
            m.SetTriangleMesh(f"{world}/obstacles/{i}", vertices.T.copy(),
                              hull.simplices.T.astype(np.int32).copy(), Rgba(0.2, 0.2, 0.2, 0.6))
    if world_model.workspace is not None:
        lower, upper = world_model.workspace
        if dim == 2:
            # Thin black boxes, not a line: WebGL draws lines one pixel wide at any zoom.
            width = WALL_WIDTH * float(np.max(upper - lower))
            walls = [((lower[0], lower[1] - width), (upper[0], lower[1])),
                     ((lower[0], upper[1]), (upper[0], upper[1] + width)),
                     ((lower[0] - width, lower[1] - width), (lower[0], upper[1] + width)),
                     ((upper[0], lower[1] - width), (upper[0] + width, upper[1] + width))]
            for k, (a, b) in enumerate(walls):
                a, b = np.asarray(a), np.asarray(b)
                m.SetObject(f"{world}/workspace/{k}", Box(*(b - a), 0.02), OBSTACLE)
                m.SetTransform(f"{world}/workspace/{k}", RigidTransform(np.r_[0.5 * (a + b), -0.01]))
        else:
            c = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
            c = lower + c * (upper - lower)
            order = [0, 1, 3, 2, 0, 4, 5, 7, 6, 4, 5, 1, 3, 7, 6, 2]
            m.SetLine(f"{world}/workspace", c[order].T.copy(), 2.0, OBSTACLE)


def set_camera(meshcat, scenario) -> None:
    """Points meshcat's camera at the scenario's scene box: in 2-D an orthographic camera
    straight down at its centre, flat ambient light only; in 3-D a perspective view from the side."""
    low, high = scene_box(scenario)
    centre = 0.5 * (low + high)
    if scenario.dim == 2:
        half = 0.5 * (high - low) * (1.0 + FRAME_MARGIN)
        # Meshcat keeps the orthographic camera's height and fits the width to
        # the window: with the height at least the width, any landscape window
        # shows all of it.
        top = float(max(half[0], half[1]))
        camera = meshcat.OrthographicCamera()
        camera.left, camera.right, camera.top, camera.bottom = -top * 1.6, top * 1.6, top, -top
        meshcat.SetCamera(camera)
        # Straight down at the centre (the tiny y offset makes +y the screen's up).
        meshcat.SetCameraPose(np.r_[centre, 10.0] - [0.0, 1e-3, 0.0], np.r_[centre, 0.0])
        for path in ("/Background", "/Grid", "/Axes"):
            meshcat.SetProperty(path, "visible", False)
        # Flat colours, the same on every side of a 2-D scene: only the ambient light,
        # bright enough that each material shows its own colour (no white-washed faces).
        for light in ("PointLightNegativeX", "PointLightPositiveX", "FillLight", "SpotLight"):
            meshcat.SetProperty(f"/Lights/{light}", "visible", False)
        meshcat.SetProperty("/Lights/AmbientLight/<object>", "intensity", FLAT_LIGHT)
    else:
        meshcat.SetCameraPose(centre + np.array([-0.55, -0.75, 0.6]) * (high - low).max() * 1.3, centre)


#: Segments per quarter circle of the drawn bands' rounded corners (drawing only:
#: the safety levels use the exact inflated obstacles).
BAND_SEGMENTS = 16


def band_mesh(obstacles, radius: float, z: float):
    """(3, V) vertices and (3, F) faces of the union of the obstacles inflated by ``radius``
    (shapely's buffer, its arcs as chords of BAND_SEGMENTS per quarter turn), flat at height z:
    one smooth outline where the bands of neighbouring pieces meet, no overlapping disks."""
    import shapely  # (GEOS) only to draw a 2-D world

    union = shapely.unary_union([shapely.Polygon(v).buffer(radius, quad_segs=BAND_SEGMENTS)
                                 for v in obstacles])
    vertices, faces = [], []
    for triangle in shapely.get_parts(shapely.constrained_delaunay_triangles(union)):
        corners = np.asarray(triangle.exterior.coords)[:3]
        faces.append([len(vertices), len(vertices) + 1, len(vertices) + 2])
        vertices.extend(corners)
    vertices = np.column_stack([np.asarray(vertices), np.full(len(vertices), z)])
    return vertices.T.copy(), np.asarray(faces, dtype=np.int32).T.copy()


def scene_box(scenario) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of what a view must show: the workspace, else the obstacles and the path."""
    world = scenario.world
    if world.workspace is not None:
        lower, upper = world.workspace
        return np.asarray(lower, float), np.asarray(upper, float)
    points = np.vstack(world.obstacles + [scenario.path])
    return points.min(axis=0) - world.robot_radius, points.max(axis=0) + world.robot_radius
