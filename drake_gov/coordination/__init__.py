"""Many robots in one world, certified together (pairwise motion-range levels, one round of
proposals and acceptances per governor period)."""

from drake_gov.coordination.pairwise import Range, motion_range, pair_level
from drake_gov.coordination.team import Agent, Team, add_team, simulate_team

__all__ = ["Agent", "Range", "Team", "add_team", "motion_range", "pair_level", "simulate_team"]
