"""NavigationResult: what one governed run did, and its .npz file."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from drake_gov.robots.base import Series  # noqa: F401 (re-exported: its home was here)

#: Fields stored as JSON metadata in a saved .npz file.
_META = ("dim", "travel_time", "min_clearance", "max_speed", "wall_time_s", "steps", "sim_time",
         "scenario", "prediction", "robot", "order", "warnings", "notes", "collision_time", "sensing")


#: {0.3's unit-less summary key: the key with its unit}; summary() gives both for one release.
UNITLESS_KEYS = {"travel_time": "travel_time_s", "min_clearance": "min_clearance_m", "max_speed": "max_speed_m_s",
                 "sim_time": "sim_time_s", "collision_time": "collision_time_s",
                 "collision_position": "collision_position_m", "explored_area": "explored_area_m2"}


@dataclass
class NavigationResult:
    """What one governed run did. Arrays are per logged sample (every log period).

    Attributes:
        times: (N,) [s].
        states: (N, state_size) robot states (the robot's own layout).
        positions: (N, d) robot positions [m].
        governor: (N, d) governor positions [m].
        safety_level: (N,) sigma [m].
        speeds: (N,) robot speeds [m/s] (as the robot defines them).
        dim: d.
        travel_time: first time the robot came within the arrival tolerance
            of the goal [s], or None.
        min_clearance: min over samples of world.clearance(position) [m].
        max_speed: max of ``speeds`` [m/s].
        wall_time_s, steps, sim_time: cost of the run (the wall time of the simulation alone).
        compile_time_s: seconds numba spent compiling kernels during the run (a first run on
            a machine; 0 once they are cached), left out of wall_time_s.
        scenario, prediction, robot: labels; order: the integrator-chain
            order (None for other robots).
        warnings: every distinct warning a block logged.
        notes: what the run chose for itself (the continuous governor's step limit), not
            warnings: a default configuration has none of those.
        headings: (N,) robot headings [rad] for robots that have one, else None.
        collision_time, collision_position: the first logged sample at which the
            robot's clearance was negative (it touched an inflated obstacle)
            [s], (d,) [m]; None when it never did.
        sensing: for a run that saw its world through a sensor (drake_gov.sensing),
            {"replans", "explored_area" [m^2], "no_path", "planner_failed", "stop_reason" (why
            the run ended early, in words, or None), "looks" (times a unicycle looked around
            mid-run, sensing.look_around)}; else None.
        known_map, planned_path: a sensed run's last KnownMap and (m, 2) planned path, for
            figures (not saved to .npz); else None.
        robot_figures: the robot's own figures of the run (a quadrotor's max_tilt_deg,
            min_thrust_n, max_thrust_n), in the summary; else None.
        logs: the robot's own logged quantities {name: (N, k)} (RobotSystems.logged: a
            quadrotor's propeller_force), saved to .npz; else None.
        series: the robot's own quantities over time to plot (``Series``: a quadrotor's tilt and
            rotor forces with their limits), not saved; else None.
        moving: for a run among moving obstacles (navigation.moving_figures), {"min_clearance_moving",
            "collisions" (contacts of a moving robot), "struck_at_rest", "contacts", "holds",
            "uncertified", "evasions"}; else None.
        robust: for a run with robust bounds (robust), {"robust_margin_m": the margin every
            certificate kept, "disturbance_ratio" and "state_error_ratio": the largest realised
            size over its bound (above 1: the guarantee did not cover the run), "holds"}.
    """

    times: np.ndarray
    states: np.ndarray
    positions: np.ndarray
    governor: np.ndarray
    safety_level: np.ndarray
    speeds: np.ndarray
    dim: int
    travel_time: float | None
    min_clearance: float
    max_speed: float
    wall_time_s: float
    steps: int
    sim_time: float
    compile_time_s: float = 0.0
    scenario: str = ""
    prediction: str = ""
    robot: str = ""
    order: int | None = None
    warnings: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    headings: np.ndarray | None = None  # (N,) [rad], for robots with a heading
    collision_time: float | None = None
    collision_position: np.ndarray | None = None
    sensing: dict | None = None
    known_map: object = None
    planned_path: np.ndarray | None = None
    robot_figures: dict | None = None
    logs: dict | None = None
    series: list | None = None
    moving: dict | None = None
    robust: dict | None = None

    @property
    def collision(self) -> bool:
        """True when the robot touched an inflated obstacle at a logged sample, or a moving one
        while it moved (faster than navigation.moving_figures.REST_SPEED)."""
        moved_into = self.moving is not None and self.moving["collisions"] > 0
        return self.collision_time is not None or self.min_clearance < 0.0 or moved_into

    @property
    def reached(self) -> bool:
        return self.travel_time is not None

    @property
    def realtime_factor(self) -> float:
        return self.sim_time / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def summary(self) -> dict:
        """A JSON-serialisable dict of the run's figures (the same keys for every robot). Keys
        name their units (``travel_time_s``, ``min_clearance_m``, ...); the unit-less names of
        0.3 (``travel_time``, ...) are kept beside them for one release (UNITLESS_KEYS)."""
        figures = self._figures()
        figures.update({new: figures[old] for old, new in UNITLESS_KEYS.items() if old in figures})
        return figures

    def _figures(self) -> dict:
        return {
            "travel_time": None if self.travel_time is None else float(self.travel_time),
            "reached": bool(self.reached),
            "min_clearance": float(self.min_clearance),
            "max_speed": float(self.max_speed),
            "wall_time_s": float(self.wall_time_s),
            "compile_time_s": float(self.compile_time_s),
            "steps": int(self.steps),
            "sim_time": float(self.sim_time),
            "realtime_factor": float(self.realtime_factor),
            "samples": int(self.times.size),
            "collision": bool(self.collision),
            "collision_time": None if self.collision_time is None else float(self.collision_time),
            "collision_position": None if self.collision_position is None
            else [float(v) for v in self.collision_position],
            "warnings": list(self.warnings),
            "notes": list(self.notes),
            **({} if self.sensing is None else
               {k: self.sensing.get(k) for k in ("replans", "explored_area", "no_path", "planner_failed",
                                                 "stop_reason", "looks")}),
            **(self.robot_figures or {}),
            **({} if self.moving is None else {k: self.moving[k] for k in (
                "min_clearance_moving", "collisions", "struck_at_rest", "contacts", "holds", "uncertified",
                "evasions")}),
            **(self.robust or {}),
        }

    def save(self, path) -> None:
        """Writes the result to an .npz file."""
        meta = {k: getattr(self, k) for k in _META}
        extra = {} if self.headings is None else {"headings": self.headings}
        if self.collision_position is not None:
            extra["collision_position"] = self.collision_position
        extra.update({f"log_{k}": v for k, v in (self.logs or {}).items()})
        np.savez(path, times=self.times, states=self.states, positions=self.positions,
                 governor=self.governor, safety_level=self.safety_level, speeds=self.speeds,
                 meta=np.array(json.dumps(meta)), **extra)

    @classmethod
    def load(cls, path) -> NavigationResult:
        """Reads a result written by :meth:`save` (files of version 0.1 too)."""
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            states = data["states"]
            # 0.1 files had no positions: their integrator-chain states start with them.
            positions = data["positions"] if "positions" in data else states[:, :meta["dim"]]
            return cls(times=data["times"], states=states, positions=positions,
                       governor=data["governor"], safety_level=data["safety_level"],
                       speeds=data["speeds"], headings=data["headings"] if "headings" in data else None,
                       collision_position=data["collision_position"] if "collision_position" in data else None,
                       logs={k[4:]: data[k] for k in data.files if k.startswith("log_")} or None,
                       **{k: v for k, v in meta.items() if k in _META})
