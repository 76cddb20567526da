"""The five blocks wired by hand in a DiagramBuilder (what build_navigation_diagram does).

    python examples/wire_by_hand.py
"""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_gov import (
                       IntegratorChainPlant,
                       PathPursuitPlanner,
                       PhDController,
                       ReferenceGovernor,
                       SafetyAssessment,
                       VandermondeSimplex,
                       default_roots,
                       scenarios,
)

scenario = scenarios.cluttered()
world, path = scenario.world, scenario.path
order, dim = 3, 2
roots = default_roots(order)

builder = DiagramBuilder()
plant = builder.AddSystem(IntegratorChainPlant(order, dim, initial_position=path[0]))
controller = builder.AddSystem(PhDController.from_roots(roots, dim))
safety = builder.AddSystem(SafetyAssessment(world, VandermondeSimplex(roots, dim)))
governor = builder.AddSystem(ReferenceGovernor(dim, gain=4.0, initial_position=path[0]))
planner = builder.AddSystem(PathPursuitPlanner(path, world, gain=1.0))

builder.Connect(plant.GetOutputPort("robot_state"), controller.GetInputPort("robot_state"))
builder.Connect(plant.GetOutputPort("robot_state"), safety.GetInputPort("robot_state"))
builder.Connect(governor.GetOutputPort("governor_position"), controller.GetInputPort("governor_position"))
builder.Connect(governor.GetOutputPort("governor_position"), safety.GetInputPort("governor_position"))
builder.Connect(governor.GetOutputPort("governor_position"), planner.GetInputPort("governor_position"))
builder.Connect(controller.GetOutputPort("u"), plant.GetInputPort("u"))
builder.Connect(safety.GetOutputPort("safety_level"), governor.GetInputPort("safety_level"))
builder.Connect(planner.GetOutputPort("reference"), governor.GetInputPort("reference"))
robot_log = LogVectorOutput(plant.GetOutputPort("robot_position"), builder, publish_period=0.05)
sigma_log = LogVectorOutput(safety.GetOutputPort("safety_level"), builder, publish_period=0.05)
diagram = builder.Build()

simulator = Simulator(diagram)
simulator.AdvanceTo(40.0)
context = simulator.get_context()
positions = robot_log.FindLog(context).data().T
sigma = sigma_log.FindLog(context).data().ravel()
print(f"final position {positions[-1]}, goal {path[-1]}")
print(f"min clearance along the run {min(world.clearance(p) for p in positions):.3f} m")
print(f"safety level: max {sigma.max():.3f} m, zero at {np.sum(sigma == 0)} of {sigma.size} samples")
