"""A robot drawn as a body with its attitude (the quadrotor: a frame, four arms, four rotor disks).

The robot gives ``attitudes(states) -> (N, 3, 3)`` rotations of its body; the body is drawn
where the robot is, turned by them, every frame, in the live page and in the recording (as
transforms over time). The navigation visualizer's sphere for the robot is hidden.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Box, Cylinder, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

#: Colours of the frame and arms, and of the rotor disks.
FRAME = Rgba(0.15, 0.15, 0.2, 1.0)
ROTORS = Rgba(0.1, 0.3, 0.9, 0.55)
#: Seconds between frames (the navigation visualizer's).
BODY_PERIOD = 0.1


class MeshcatBodyVisualizer(LeafSystem):
    """Draws a four-armed body of the robot's size under ``path``, posed every frame.

    Input ports:
        robot_state: (state_size,) for the attitude.
        robot_position: (3,) [m].
    """

    def __init__(self, meshcat, path: str, attitudes, state_size: int, radius: float, *, hide: str | None = None,
                 period: float = BODY_PERIOD):
        super().__init__()
        self.meshcat, self.path, self.attitudes, self.radius, self.hide = meshcat, path, attitudes, radius, hide
        self.robot_state_input = self.DeclareVectorInputPort("robot_state", int(state_size))
        self.robot_position_input = self.DeclareVectorInputPort("robot_position", 3)
        self.DeclareInitializationPublishEvent(self._draw)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)

    def _draw(self, context) -> None:
        m, r = self.meshcat, self.radius
        m.Delete(self.path)
        m.SetObject(f"{self.path}/body/frame", Box(0.3 * r, 0.3 * r, 0.12 * r), FRAME)
        arm = 0.7 * r  # the rotors' centres; their disks reach the radius
        for k, angle in enumerate(np.arange(4) * np.pi / 2):
            direction = np.array([np.cos(angle), np.sin(angle), 0.0])
            m.SetObject(f"{self.path}/body/arm{k}", Box(arm, 0.08 * r, 0.05 * r), FRAME)
            m.SetTransform(f"{self.path}/body/arm{k}",
                           RigidTransform(RotationMatrix.MakeZRotation(angle), 0.5 * arm * direction))
            m.SetObject(f"{self.path}/body/rotor{k}", Cylinder(0.3 * r, 0.02 * r), ROTORS)
            m.SetTransform(f"{self.path}/body/rotor{k}", RigidTransform(arm * direction + [0.0, 0.0, 0.04 * r]))
        if self.hide is not None:
            m.SetProperty(self.hide, "visible", False)
        self._publish(context)

    def _publish(self, context) -> None:
        state = self.robot_state_input.Eval(context)
        if not np.all(np.isfinite(state)):
            return
        rotation = self.attitudes(state[None, :])[0]
        pose = RigidTransform(RotationMatrix(rotation), self.robot_position_input.Eval(context))
        self.meshcat.SetTransform(f"{self.path}/body", pose, context.get_time())
