"""The closed loop: scenarios, composable wiring, simulation and results.

- ``scenario``: Scenario (world, path, name, plan and its NavigationConfig).
- ``run_config``: NavigationConfig (robot, governor, path gain, sensor, simulator, t_final).
- ``diagram``: add_navigation (named, composable, returns handles), add_loggers,
  build_navigation_diagram.
- ``simulate``: simulate, with an arrival monitor.
- ``result``: NavigationResult and its .npz file.
"""

from drake_gov.navigation.diagram import NavigationHandles, add_loggers, add_navigation, build_navigation_diagram
from drake_gov.navigation.result import NavigationResult
from drake_gov.navigation.run_config import NavigationConfig
from drake_gov.navigation.scenario import Scenario, run_robot
from drake_gov.navigation.simulate import ARRIVAL_TOLERANCE, SETTLE_TIME, SimulationError, simulate

__all__ = ["Scenario", "NavigationConfig", "add_navigation", "add_loggers", "build_navigation_diagram",
           "NavigationHandles", "simulate", "run_robot", "NavigationResult",
           "ARRIVAL_TOLERANCE", "SETTLE_TIME", "SimulationError"]
