"""Reference planners: any system with a ``governor_position`` input and a
``reference`` output. ``path_pursuit``: the paper's path pursuit planner.
``paths``: plan_path, reference paths from a start and a goal (``visibility``,
``gcs``)."""

from drake_gov.planners.path_pursuit import PathPursuitPlanner, check_path, closest_path_point, projected_path_goal
from drake_gov.planners.paths import PathPlan, path_length, plan_path

__all__ = ["plan_path", "PathPlan", "path_length", "PathPursuitPlanner", "check_path", "projected_path_goal",
           "closest_path_point"]
