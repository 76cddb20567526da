"""Robustness: margins that keep certificates true under bounded disturbances and estimation
error (margins), the bounds a run assumes (bounds), and Drake systems that realise them in a
simulation (systems)."""

from drake_gov.robust.bounds import RobustBounds

__all__ = ["RobustBounds"]
