"""Meshcat playback of a governed run: scene, robot, governor, trails and motion range.

Meshcat recordings keep only transforms and properties over time, not new
shapes, so everything that moves is a fixed pool of objects moved by rigid
transforms: the robot, the governor, a ring buffer of trail dots, and the
motion range's outline drawn as a fixed number of dots spread along the
boundary of the current Lyapunov ball (ellipse) or Vandermonde simplex. The
governor's and the outline's colour show the safety level (green when safe,
through yellow, to red at sigma = 0).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Box, Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem
from scipy.spatial import ConvexHull

from drake_gov.robots.base import system_name
from drake_gov.visualization.keyframes import KEYFRAME_TOLERANCE, Keyframes
from drake_gov.visualization.outlines import key_segment, motion_range_loops, motion_range_outline, prism_mesh
from drake_gov.visualization.scene import draw_world, scene_box, set_camera

PATH = Rgba(0.85, 0.1, 0.1, 1.0)
ROBOT = Rgba(0.1, 0.3, 0.9, 0.9)
GOVERNOR = Rgba(0.1, 0.7, 0.2, 1.0)
RANGE = Rgba(1.0, 0.55, 0.0, 1.0)
#: Moving obstacles (people, carts): the static obstacles' black would hide that they move.
MOVING = Rgba(0.55, 0.2, 0.65, 0.9)
#: A known moving obstacle's path (its keyframes' polyline, a loop's jump not drawn): faint.
MOVING_PATH = Rgba(0.55, 0.2, 0.65, 0.35)


#: Safety level [m] drawn fully green; 0 is red.
SAFE_LEVEL = 0.5
#: Colour steps of the governor and the outline between sigma = 0 and SAFE_LEVEL.
COLOUR_BINS = 8
#: Seconds between meshcat frames: twice navigation's 0.05 s log period, so frames
#: add no integrator steps (results do not change) and a 100 s run records under 5 MB.
FRAME_PERIOD = 0.1


def _safety_colour(sigma: float, scale: float = SAFE_LEVEL) -> list[float]:
    """Red at sigma = 0, yellow at scale / 2, green from scale on."""
    level = float(np.clip(sigma / scale, 0.0, 1.0))
    return [min(1.0, 2.0 * (1.0 - level)), min(1.0, 2.0 * level), 0.1, 1.0]


@dataclass
class MeshcatNavigationVisualizerParams:
    """How a MeshcatNavigationVisualizer draws (Drake's ``MeshcatVisualizerParams`` idiom).

    Attributes:
        publish_period: seconds between frames.
        prefix: meshcat path of the run's objects; None for "drake_gov" (plus
            "/NAME" for a named navigation, so that several share one meshcat).
        outline_points: dots drawing the motion range's boundary.
        trail_points: dots in each trail's ring buffer.
        trail_spacing: simulated seconds between trail dots.
    """

    publish_period: float = FRAME_PERIOD
    prefix: str | None = None
    outline_points: int = 32
    trail_points: int = 240
    trail_spacing: float = 0.5


#: Worlds already drawn, by (id(meshcat), id(world)): each is drawn once per meshcat.
_DRAWN_WORLDS: set = set()
#: Marker radii as fractions of the scene's size: the motion range's dots overlap
#: into an outline on a set a metre across, trails and the governor show at any zoom.
RANGE_DOT_SIZE = 0.005
RANGE_LINE_WIDTH = 0.004
#: Shortest drawn edge [m]: a zero scale would make the box's transform singular.
MIN_EDGE = 1e-6
TRAIL_DOT_SIZE = 0.003
GOVERNOR_SIZE = 0.009
#: Seconds before a reused trail dot's jump at which its old place is keyframed.
TRAIL_JUMP = 1e-3




class MeshcatNavigationVisualizer(LeafSystem):
    """Draws the scene once and animates a governed run in meshcat.

    Input ports:
        robot_state: (state_size,) robot state (passed to the prediction only).
        robot_position: (d,) robot position [m].
        governor_position: (d,) governor position [m].
        safety_level: (1,) sigma [m].

    Publishes periodically. While ``meshcat`` records, every publish is also
    stored in the recording at the context's time, so ``meshcat.StaticHtml()``
    plays the run back offline. Recordings keep only transforms and the
    "visible" property reliably, so the safety colour is shown by COLOUR_BINS
    copies of the governor and of the outline, one visible at a time.
    """

    def __init__(self, meshcat, scenario, prediction, state_size: int, *, headings=None,
                 period: float = FRAME_PERIOD, prefix: str = "drake_gov", outline_points: int = 32,
                 outline_every: int = 1, trail_points: int = 240, trail_spacing: float = 0.5):
        """
        Args:
            meshcat: a ``pydrake.geometry.Meshcat``.
            scenario: the Scenario (world and path).
            prediction: the Prediction the safety assessment uses.
            state_size: length of the robot state.
            headings: f(states (N, state_size)) -> (N,) headings [rad] (a
                robot's ``headings``), drawn as a nose on the robot; None for none.
            period: seconds between frames.
            prefix: meshcat path under which everything is drawn.
            outline_points: dots drawing the motion range's boundary.
            outline_every: the outline moves every this many frames (file size).
            trail_points: dots in each trail's ring buffer.
            trail_spacing: simulated seconds between trail dots.
        """
        super().__init__()
        self.meshcat, self.scenario, self.prediction = meshcat, scenario, prediction
        self.headings = headings
        self.world = scenario.world
        self.dim = scenario.dim
        self.prefix = "/" + prefix.strip("/")
        #: Where the world is drawn: one drawing per meshcat and world, shared by every
        #: navigation on it (two navigations drew the translucent bands twice, darker).
        self.world_path = f"/drake_gov_world/{id(self.world):x}"
        self.outline_count = int(outline_points)
        self.outline_every = max(1, int(outline_every))
        self.trail_count = int(trail_points)
        self.trail_spacing = float(trail_spacing)
        self.robot_state_input = self.DeclareVectorInputPort("robot_state", int(state_size))
        self.robot_position_input = self.DeclareVectorInputPort("robot_position", self.dim)
        self.governor_position_input = self.DeclareVectorInputPort("governor_position", self.dim)
        self.safety_level_input = self.DeclareVectorInputPort("safety_level", 1)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._initialize)
        self._reset(None)

    @staticmethod
    def AddToBuilder(builder, handles, meshcat, params: MeshcatNavigationVisualizerParams | None = None):
        """Adds a visualizer of one navigation to ``builder``, named and wired (Drake's idiom).

        Args:
            builder: the DiagramBuilder holding the navigation.
            handles: the NavigationHandles that ``add_navigation`` returned.
            meshcat: a ``pydrake.geometry.Meshcat``.
            params: MeshcatNavigationVisualizerParams; None for the defaults.

        Returns:
            The visualizer, named ``meshcat_visualizer`` (prefixed like the navigation).
        """
        return add_meshcat_visualizer(builder, meshcat, handles, params=params)

    def _initialize(self, context) -> None:
        """The initialization event: draws the scene (the world once per meshcat) and starts a run."""
        self._draw_scene()
        self._reset(context)

    def _reset(self, context) -> None:
        """Starts a new run: empty trails, colour unknown.

        The trail dots are also hidden at the start time in the recording:
        an animation track holds its first keyframe before it, so a dot
        without this would show from t = 0 where it is placed later.
        """
        self._next_trail = 0
        self._trail_places = {}
        self._last_trail_time = -np.inf
        self._colour_bin = None
        self._frame = 0
        self._keys = {name: Keyframes(KEYFRAME_TOLERANCE) for name in ("robot", "governor", "heading")}
        self._keys.update({f"moving/{j}": Keyframes(KEYFRAME_TOLERANCE) for j in range(len(self.scenario.moving))})
        self._outline_keys = Keyframes(KEYFRAME_TOLERANCE)
        if context is None:
            return
        t = context.get_time()
        for name in ("robot_trail", "governor_trail"):
            for k in range(self.trail_count):
                self.meshcat.SetProperty(f"{self.prefix}/{name}/{k}", "visible", False, t)
        for b in range(COLOUR_BINS + 1):
            for part in ("governor", "range"):
                self.meshcat.SetProperty(f"{self.prefix}/{part}/{b}", "visible", False, t)

    # --------------------------------------------------------------- scene
    def _point3(self, p: np.ndarray, z: float = 0.0) -> np.ndarray:
        return np.r_[p, z] if self.dim == 2 else np.asarray(p, float)

    def _draw_scene(self) -> None:
        """The world once per meshcat (every navigation on it shares the drawing), then the run's objects."""
        key = (id(self.meshcat), id(self.world))
        world = self.world_path
        if key not in _DRAWN_WORLDS or not self.meshcat.HasPath(world):
            _DRAWN_WORLDS.add(key)
            draw_world(self.meshcat, self.world, self.world_path, self.dim)
        self._draw_run()
        self._draw_moving()

    def _draw_run(self) -> None:
        """This navigation's own objects: path, goal, robot, governor, motion range, trails."""
        m, root, rho = self.meshcat, self.prefix, self.world.robot_radius
        m.Delete(root)
        path = self.scenario.path
        m.SetLine(f"{root}/path", np.array([self._point3(p, 0.01) for p in path]).T.copy(), 3.0, PATH)
        goal = self._point3(path[-1], 0.005)
        if self.dim == 2:  # a red ring of the robot's size where it is to stop
            m.SetObject(f"{root}/goal/outer", Cylinder(rho, 0.004), PATH)
            m.SetObject(f"{root}/goal/inner", Cylinder(0.7 * rho, 0.006), Rgba(1.0, 1.0, 1.0, 1.0))
            m.SetTransform(f"{root}/goal/inner", RigidTransform([0.0, 0.0, 0.002]))
        else:
            m.SetObject(f"{root}/goal", Sphere(0.5 * rho), Rgba(0.85, 0.1, 0.1, 0.35))
        m.SetTransform(f"{root}/goal", RigidTransform(goal))
        set_camera(self.meshcat, self.scenario)

    def _draw_moving(self) -> None:
        m, root, rho = self.meshcat, self.prefix, self.world.robot_radius
        path = self.scenario.path
        low, high = scene_box(self.scenario)
        size = float(np.max(high - low))  # markers in proportion to the scene: visible at the fitted zoom
        if self.dim == 2:
            m.SetObject(f"{root}/robot", Cylinder(rho, 0.02), ROBOT)
        else:
            m.SetObject(f"{root}/robot", Sphere(rho), ROBOT)
        if self.headings is not None:
            m.SetObject(f"{root}/heading", Sphere(0.35 * rho), Rgba(1.0, 1.0, 1.0, 1.0))
        for b in range(COLOUR_BINS + 1):
            colour = Rgba(*_safety_colour(b / COLOUR_BINS * SAFE_LEVEL))
            m.SetObject(f"{root}/governor/{b}", Sphere(max(0.07, GOVERNOR_SIZE * size)), colour)
            m.SetProperty(f"{root}/governor/{b}", "visible", False)
            for k in range(self.outline_count):
                if self.dim == 2:  # an edge of the outline: a unit box stretched by its "scale"
                    m.SetObject(f"{root}/range/{b}/{k}", Box(1.0, RANGE_LINE_WIDTH * size, 0.004), colour)
                else:
                    m.SetObject(f"{root}/range/{b}/{k}", Sphere(RANGE_DOT_SIZE * size), colour)
            m.SetProperty(f"{root}/range/{b}", "visible", False)
        for name, colour in (("robot_trail", ROBOT), ("governor_trail", GOVERNOR)):
            for k in range(self.trail_count):
                m.SetObject(f"{root}/{name}/{k}", Sphere(TRAIL_DOT_SIZE * size), colour)
                m.SetProperty(f"{root}/{name}/{k}", "visible", False)
        start = self._point3(path[0])
        for name in ("robot", "governor"):
            m.SetTransform(f"{root}/{name}", RigidTransform(start))
        for j, obstacle in enumerate(self.scenario.moving):  # each shape once, moved by its transform
            shape = obstacle.path.vertices
            if self.dim == 2:
                v, f = prism_mesh(shape, 0.0, 0.03)
            else:
                v, f = shape.T.copy(), ConvexHull(shape).simplices.T.astype(np.int32).copy()
            m.SetTriangleMesh(f"{root}/moving/{j}", v, f, MOVING)
            m.SetTransform(f"{root}/moving/{j}", RigidTransform(self._point3(obstacle.path.position(0.0))))
            if obstacle.known and len(obstacle.path.points) >= 2:  # where it will go, as the robot knows it
                line = np.array([self._point3(p, 0.005) for p in obstacle.path.points]).T.copy()
                m.SetLine(f"{root}/moving_paths/{j}", line, 2.0, MOVING_PATH)

    # ------------------------------------------------------------- frames
    def flush(self, context=None) -> None:
        """Records the last samples held back by the keyframe simplification: call it at
        the end of a run, before ``meshcat.StopRecording()`` (simulate does)."""
        m, root = self.meshcat, self.prefix
        for name, keys in self._keys.items():
            for tk, pk in keys.flush():
                m.SetTransform(f"{root}/{name}", RigidTransform(pk), tk)
        if self._colour_bin is not None:
            for tk, ok in self._outline_keys.flush():
                self._key_outline(self._colour_bin, ok, tk)

    def _key_outline(self, colour_bin: int, outline: np.ndarray, t: float) -> None:
        """Places the outline: 2-D edges (k, 4) [ax, ay, bx, by] as stretched boxes, 3-D points as dots."""
        for k, item in enumerate(outline):
            path = f"{self.prefix}/range/{colour_bin}/{k}"
            if self.dim == 2:
                key_segment(self.meshcat, path, item[:2], item[2:], 0.02, t, MIN_EDGE)
            else:
                self.meshcat.SetTransform(path, RigidTransform(self._point3(item, 0.02)), t)

    def _outline(self, state: np.ndarray, y: np.ndarray) -> np.ndarray:
        """What _key_outline draws: 2-D, the closed loops' edges (outline_count, 4); 3-D, points."""
        if self.dim != 2:
            return motion_range_outline(self.prediction, state, y, self.outline_count)
        edges = [np.hstack([loop, np.roll(loop, -1, axis=0)])
                 for loop in motion_range_loops(self.prediction, state, y, self.outline_count)]
        return np.vstack(edges)

    def _publish(self, context) -> None:
        m, root = self.meshcat, self.prefix
        t = context.get_time()
        state = self.robot_state_input.Eval(context)
        x = self.robot_position_input.Eval(context)
        y = self.governor_position_input.Eval(context)
        sigma = float(self.safety_level_input.Eval(context)[0])
        moves = [("robot", self._point3(x)), ("governor", self._point3(y, 0.03))]
        moves += [(f"moving/{j}", self._point3(o.path.position(t))) for j, o in enumerate(self.scenario.moving)]
        if self.headings is not None:
            heading = float(self.headings(state[None, :])[0])
            nose = x + 0.6 * self.world.robot_radius * np.array([np.cos(heading), np.sin(heading)])
            moves.append(("heading", self._point3(nose, 0.03)))
        for name, p in moves:
            for tk, pk in self._keys[name].add(t, p):
                m.SetTransform(f"{root}/{name}", RigidTransform(pk), tk)
        colour_bin = 0 if np.isnan(sigma) else int(np.clip(sigma / SAFE_LEVEL, 0.0, 1.0) * COLOUR_BINS)
        if colour_bin != self._colour_bin:
            # One visibility switch per change of colour step: the recording stays small.
            if self._colour_bin is not None:
                for tk, ok in self._outline_keys.flush():
                    self._key_outline(self._colour_bin, ok, tk)
                self._outline_keys = Keyframes(KEYFRAME_TOLERANCE)
                for part in ("governor", "range"):
                    m.SetProperty(f"{root}/{part}/{self._colour_bin}", "visible", False, t)
            for part in ("governor", "range"):
                m.SetProperty(f"{root}/{part}/{colour_bin}", "visible", True, t)
            self._colour_bin = colour_bin
            self._frame = 0  # a newly shown outline is placed at once
        if self._frame % self.outline_every == 0 and np.all(np.isfinite(state)) and np.all(np.isfinite(y)):
            outline = self._outline(state, y)
            for tk, ok in self._outline_keys.add(t, outline):
                self._key_outline(colour_bin, ok, tk)
        self._frame += 1
        if t - self._last_trail_time >= self.trail_spacing - 1e-9:
            self._last_trail_time = t
            k = self._next_trail
            self._next_trail = (k + 1) % self.trail_count
            for name, p in (("robot_trail", x), ("governor_trail", y)):
                dot = f"{root}/{name}/{k}"
                old = self._trail_places.get(dot)
                if old is not None:
                    # A reused dot holds its old place until just before it jumps: the
                    # player interpolates between keyframes, and would slide it there.
                    m.SetTransform(dot, RigidTransform(old), t - TRAIL_JUMP)
                place = self._point3(p, 0.015)
                m.SetTransform(dot, RigidTransform(place), t)
                m.SetProperty(dot, "visible", True, t)
                self._trail_places[dot] = place


def add_meshcat_visualizer(builder, meshcat, handles, *, params: MeshcatNavigationVisualizerParams | None = None,
                           period: float | None = None, prefix: str | None = None) -> MeshcatNavigationVisualizer:
    """Adds a MeshcatNavigationVisualizer to ``builder``, wired to one navigation
    (``MeshcatNavigationVisualizer.AddToBuilder`` is the same).

    Args:
        builder: the DiagramBuilder holding the navigation.
        meshcat: a ``pydrake.geometry.Meshcat``.
        handles: the NavigationHandles that ``add_navigation`` returned.
        params: MeshcatNavigationVisualizerParams; None for the defaults.
        period, prefix: shorthands overriding ``params.publish_period`` and ``params.prefix``.

    Returns:
        The visualizer, named ``meshcat_visualizer`` (prefixed like the navigation).
    """
    params = MeshcatNavigationVisualizerParams() if params is None else params
    if period is not None:
        params = dataclasses.replace(params, publish_period=period)
    if prefix is not None:
        params = dataclasses.replace(params, prefix=prefix)
    prefix = params.prefix
    if prefix is None:
        prefix = system_name("drake_gov", handles.name) if handles.name else "drake_gov"
    visualizer = builder.AddNamedSystem(
        system_name(handles.name, "meshcat_visualizer"),
        MeshcatNavigationVisualizer(meshcat, handles.scenario, handles.robot.prediction,
                                    handles.robot.state_size, headings=handles.robot.headings,
                                    period=params.publish_period, prefix=prefix,
                                    outline_points=params.outline_points, trail_points=params.trail_points,
                                    trail_spacing=params.trail_spacing))
    builder.Connect(handles.robot_state, visualizer.robot_state_input)
    builder.Connect(handles.robot_position, visualizer.robot_position_input)
    builder.Connect(handles.governor_position, visualizer.governor_position_input)
    builder.Connect(handles.safety_level, visualizer.safety_level_input)
    return visualizer
