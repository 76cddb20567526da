"""The query caches of the World, in one place, each with the reason it exists.

Every cache here holds only what a query can rebuild; none changes an answer.
Measured with benchmarks/bench_safety.py (sigma per state, 2 cores):

- ``radius_hint``: the SceneGraph query radius last needed, per query kind
  (point or set). FCL's cost grows with the geometries inside the radius, so
  starting from the last radius needed (instead of growing from a fixed one)
  avoids repeated queries for a robot that moves a little per step.
- ``last_set_query``: (point, radius, obstacle ids) of the last 2-D set query
  with many results: the next one, a few centimetres away, is answered from
  that list with one compiled exact pass instead of SceneGraph's results one
  by one (scene.BroadPhase._reuse; corridor runs about 10% faster).
- ``distance_programs``: one Drake ``MathematicalProgram`` per (3-D obstacle,
  vertex count), built once and re-solved with new coefficients; building one
  costs several times a solve.

The first two serve the SceneGraph broad phase (3-D, and 2-D with
``broad_phase="scenegraph"``); the 2-D grid needs neither.
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: Starting query radius [m] before any query has been made.
INITIAL_RADIUS_HINT = 1.0
#: A new hint is this factor times the radius just needed (plus 1 mm), so the
#: next query of a slowly moving set usually needs no second SceneGraph call;
#: small, because in thin-walled worlds every extra result costs (corridor:
#: 1.5 gave 30 results per query, 1.1 about half; bench_safety.py).
RADIUS_HINT_MARGIN = 1.1


@dataclass
class QueryCaches:
    """Caches of one World (see the module docstring for why each exists)."""

    radius_hint: dict = field(default_factory=lambda: {False: INITIAL_RADIUS_HINT,
                                                       True: INITIAL_RADIUS_HINT})
    distance_programs: dict = field(default_factory=dict)
    last_set_query: tuple | None = None

    def programs_of(self, index: int) -> dict:
        """The distance programs of obstacle ``index``, by vertex count."""
        return self.distance_programs.setdefault(index, {})

    def clear(self) -> None:
        """Forgets everything (answers do not change; the next queries are slower)."""
        self.radius_hint.update({False: INITIAL_RADIUS_HINT, True: INITIAL_RADIUS_HINT})
        self.distance_programs.clear()
        self.last_set_query = None
