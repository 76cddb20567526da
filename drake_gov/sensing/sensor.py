"""The range sensor: its parameters, its scans against the true world, and its LeafSystem."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._log import WarnOnce
from drake_gov._validation import InputError
from drake_gov.sensing.params import SensorParams
from drake_gov.sensing.scan import ARC_STEP, cast_rays, sensor_edges, visible_polygon


@dataclass
class Scan:
    """One scan: where it was taken, what it saw. Immutable once made.

    Attributes:
        position: (2,) [m]; heading [rad].
        visible: (k, 2) the visible region's polygon (inscribed, scan.py).
        owners: (k,) the obstacle index each vertex lies on (-1: range arc or apex, -2: wall).
        angles: (N,) the beams' absolute angles [rad].
        junctions: (j, 2) vertices of ``visible`` where the boundary passes from one
            obstacle to another, listed again with junction_owners (j,), their second owners
            (scan.visible_polygon): with visible and owners, every point seen on each obstacle.
        ranges: (N,) the beams' free lengths [m], cast when first read (the loop itself needs
            only the visible region; the beams are for the ranges port, plots and playback).
    """

    position: np.ndarray
    heading: float
    visible: np.ndarray
    owners: np.ndarray
    angles: np.ndarray
    model: RangeSensorModel = field(repr=False)
    junctions: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    junction_owners: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64), repr=False)

    @cached_property
    def ranges(self) -> np.ndarray:
        model = self.model
        return cast_rays(float(self.position[0]), float(self.position[1]), float(model.params.range), self.angles,
                         model.starts, model.vectors, model.owners)

    def __deepcopy__(self, memo):
        return self  # immutable: Drake's copies of a context share it


class RangeSensorModel:
    """The sensor's geometry against a World's true obstacles and workspace walls."""

    def __init__(self, world, params: SensorParams):
        if world.dim != 2:
            raise InputError("a range sensor needs a 2-D world (3-D: see docs/design.md, 'Sensing in 3-D')")
        self.params = params.check()
        self.starts, self.vectors, self.owners = sensor_edges(world)
        self.fov = math.radians(params.fov)
        self.full = params.fov >= 360.0

    def beam_angles(self, heading: float) -> np.ndarray:
        """(N,) the beams' absolute angles [rad]: spread over the field of view, centred on the heading."""
        n = self.params.beams
        if self.full:
            return heading + 2.0 * math.pi * np.arange(n) / n
        return heading - 0.5 * self.fov + self.fov * (np.arange(n) + 0.5) / n

    def scan(self, position, heading: float = 0.0) -> Scan:
        """The scan at ``position`` (2,) facing ``heading`` [rad]."""
        px, py = float(position[0]), float(position[1])
        base = heading - 0.5 * self.fov if not self.full else heading
        visible, owners, junctions, junction_owners = visible_polygon(
            px, py, float(self.params.range), base, self.fov if not self.full else 2.0 * math.pi, self.starts,
            self.vectors, self.owners, ARC_STEP)
        return Scan(np.array([px, py]), float(heading), visible, owners, self.beam_angles(heading), self, junctions,
                    junction_owners)


def placed_scan(scan: Scan, offset, scale: float) -> Scan:
    """The scan as a noisy sensor places it in the map: its ranges scaled by ``scale`` about the
    sensor (each ray's range moves by at most |scale - 1| R) and everything moved by ``offset``
    (2,) [m] (a pose error); owners and beams as they were."""
    centre = scan.position
    offset = np.asarray(offset, float)

    def move(points):
        return centre + offset + scale * (points - centre) if len(points) else points

    return Scan(centre + offset, scan.heading, move(scan.visible), scan.owners, scan.angles, scan.model,
                move(scan.junctions), scan.junction_owners)


class RangeSensor(LeafSystem):
    """A planar range sensor, scanning every period (and at initialization).

    Input ports:
        robot_position: (2,) [m].
        robot_state: (state_size,) for the heading (robots with ``headings``; else 0).
    Output ports:
        ranges: (N,) the beams' free lengths [m] of the last scan.
        scan: the last Scan (abstract: its visible region, owners and ranges).
    """

    def __init__(self, world, params: SensorParams, robot, noise=None):
        """
        Args:
            world: the true World.
            params: the SensorParams.
            robot: the Robot (its state size and headings).
            noise: a robust.RobustBounds whose range_noise and pose_error the scans realise (as
                its ``simulate`` says: adversarial overestimates every range and shifts the scan
                towards the nearest obstacle, random draws both), or None for an exact sensor.
        """
        super().__init__()
        self.model = RangeSensorModel(world, params)
        self.world = world
        self.noise = noise if noise is not None and noise.sensing > 0.0 and noise.simulate != "none" \
            and noise.scale > 0.0 else None
        self._rng = np.random.default_rng(0 if noise is None else noise.seed + 2)
        self.warn = WarnOnce("RangeSensor")
        self._headings = robot.headings
        if not self.model.full and not callable(self._headings):
            raise InputError(f"sensor fov {params.fov:g} < 360 needs a robot with a heading (a unicycle)")
        self.robot_position_input = self.DeclareVectorInputPort("robot_position", 2)
        self.robot_state_input = self.DeclareVectorInputPort("robot_state", robot.state_size)
        self._scan_index = self.DeclareAbstractState(Value[object](None))
        self.DeclarePeriodicUnrestrictedUpdateEvent(params.period, 0.0, self._update)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._update)
        ticket = {self.abstract_state_ticket(self._scan_index)}
        self.ranges_output = self.DeclareVectorOutputPort("ranges", params.beams, self._calc_ranges,
                                                          prerequisites_of_calc=ticket)
        self.scan_output = self.DeclareAbstractOutputPort("scan", lambda: Value[object](None), self._calc_scan,
                                                          prerequisites_of_calc=ticket)

    def _update(self, context, state) -> None:
        position = self.robot_position_input.Eval(context)
        heading = 0.0
        if callable(self._headings):
            heading = float(self._headings(self.robot_state_input.Eval(context)[None, :])[0])
        scan = self.model.scan(position, heading)
        if self.noise is not None:
            scan = self._noisy(scan, context.get_time())
        state.get_mutable_abstract_state(self._scan_index).set_value(scan)

    @property
    def warnings(self) -> list[str]:
        """Every distinct warning logged so far."""
        return list(self.warn.warnings)

    def _noisy(self, scan: Scan, t: float) -> Scan:
        from drake_gov.robust.systems import toward_obstacle  # only a noisy sensor aims

        noise, reach = self.noise, float(self.model.params.range)
        size_r, size_p = noise.scale * noise.range_noise, noise.scale * noise.pose_error
        if noise.simulate == "adversarial":
            aim = toward_obstacle(self.world, scan.position)
            scale, offset = 1.0 + size_r / reach, np.zeros(2) if aim is None else size_p * aim
        else:
            angle, radius = self._rng.uniform(0.0, 2.0 * math.pi), size_p * math.sqrt(self._rng.uniform())
            scale, offset = 1.0 + self._rng.uniform(-1.0, 1.0) * size_r / reach, radius * np.array(
                [math.cos(angle), math.sin(angle)])
        if noise.scale > 1.0 + 1e-9:
            self.warn("exceeded", f"range noise {size_r:.4g} and pose error {size_p:.4g} exceed the bounds "
                                  f"{noise.range_noise:g}, {noise.pose_error:g} the known space is eroded by "
                                  f"({noise.scale:.2f}x) at t = {t:.2f} s: the guarantee does not cover this run")
        return placed_scan(scan, offset, scale)

    def _calc_ranges(self, context, output: BasicVector) -> None:
        scan = context.get_abstract_state(self._scan_index).get_value()
        output.SetFromVector(np.full(self.model.params.beams, self.model.params.range) if scan is None
                             else scan.ranges)

    def _calc_scan(self, context, output) -> None:
        output.set_value(context.get_abstract_state(self._scan_index).get_value())
