"""What a run asks of a reference planner beyond its ports, declared with defaults.

A planner is any Drake system with a ``governor_position`` input and a ``reference`` output.
A run also asks three optional things of it; PlannerDefaults declares them with their defaults
(the built-in planners derive from it), and ``planner_hooks`` gives any other planner those
defaults, once, where it is added, so the loop never probes a planner for what it has.
"""

from __future__ import annotations

from drake_gov._stand_in import StandIn


class PlannerDefaults:
    """The optional members of a reference planner, with their defaults.

    Members:
        reference_horizon: 1/k_P [s] of a planner whose reference points at most this far
            ahead in time (path pursuit's), bounding the governor's step so it never passes
            the plan's goal; None for no bound.
        stop_reason(context): why the run must end now (a sensed planner's "no path"), or None.
        plan(context): the planner's current plan (a sensed run's replanned path), or None.
    """

    reference_horizon = None

    def stop_reason(self, context) -> str | None:
        return None

    def plan(self, context):
        return None


class _Hooks(StandIn, PlannerDefaults):
    """A planner's own members where it has them, PlannerDefaults' otherwise."""


def planner_hooks(planner) -> PlannerDefaults:
    """``planner`` itself when it derives from PlannerDefaults, else its hooks with defaults."""
    return planner if isinstance(planner, PlannerDefaults) else _Hooks(planner)


def has_stop_reason(hooks: PlannerDefaults) -> bool:
    """True when the planner has a stop_reason of its own (not PlannerDefaults' None): only then
    does a run ask it at every step."""
    return getattr(hooks.stop_reason, "__func__", None) is not PlannerDefaults.stop_reason
