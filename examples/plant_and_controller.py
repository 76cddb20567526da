"""Compose plant + PhD controller by hand and check both motion range predictions.

A third-order robot starts moving (random velocity and acceleration) and is
steered to rest at a fixed goal y. Its whole trajectory stays inside the
Lyapunov ball and the Vandermonde simplex predicted from its initial state.

    python examples/plant_and_controller.py
"""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_gov import IntegratorChainPlant, LyapunovEllipsoid, PhDController, VandermondeSimplex, default_roots

order, dim = 3, 2
roots = default_roots(order)  # -1, -1.5, -2
goal = np.array([1.0, 0.5])

builder = DiagramBuilder()
plant = builder.AddSystem(IntegratorChainPlant(order, dim))
controller = builder.AddSystem(PhDController.from_roots(roots, dim))
source = builder.AddSystem(ConstantVectorSource(goal))
builder.Connect(plant.get_output_port(0), controller.GetInputPort("robot_state"))
builder.Connect(source.get_output_port(), controller.GetInputPort("governor_position"))
builder.Connect(controller.GetOutputPort("u"), plant.GetInputPort("u"))
logger = LogVectorOutput(plant.GetOutputPort("robot_position"), builder, publish_period=0.01)
diagram = builder.Build()

simulator = Simulator(diagram)
simulator.get_mutable_integrator().set_target_accuracy(1e-9)
state = np.r_[0.0, 0.0, 1.2, -0.8, -0.5, 1.0]  # position, velocity, acceleration
plant.set_initial_state(plant.GetMyContextFromRoot(simulator.get_mutable_context()), state)
simulator.AdvanceTo(20.0)
trajectory = logger.FindLog(simulator.get_context()).data().T

lyapunov = LyapunovEllipsoid.from_roots(roots, dim)
vandermonde = VandermondeSimplex(roots, dim)
radius = lyapunov.radius(state, goal)
farthest = np.linalg.norm(trajectory - goal, axis=1).max()
print(f"Lyapunov ball radius {radius:.3f} m; farthest the robot went from y: {farthest:.3f} m")
simplex = vandermonde.motion_range(state, goal)  # a Drake VPolytope
outside = [p for p in trajectory if not simplex.PointInSet(p, 1e-6)]
print(f"Vandermonde simplex vertices:\n{vandermonde.vertices(state, goal)}")
print(f"samples outside the simplex: {len(outside)} of {len(trajectory)}")
assert farthest <= radius + 1e-6 and not outside
print(f"final position {trajectory[-1]} (goal {goal})")
