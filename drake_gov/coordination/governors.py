"""Many robots' sampled-data governors, updated together: a round of proposals and acceptances.

Robots i = 1..N share one world; robot i has a motion range prediction M_i, a radius rho_i,
a governor position y_i and a safety assessment of the static world. At each update t_k = k T
(one period T for all), with X_i(t_k) the robots' states:

1. Every robot's *held range* H_i: M_i(X_i(t_k), y_i) (y_i its current reference) for a robot
   whose range nests along a held loop (pairwise.range_nests: the chains, the unicycle's ball),
   else the range it was accepted with (kept in the system's state; the range at its start
   while it has accepted none, where it rests at y_i = x_i(0)).
2. In a priority order (rotated by one robot each period, so that no robot always goes
   last), robot i proposes a step y_i' along its reference r_i, halved until clear
   (governor.checked_step), and
   accepts it only if its new range N_i = M_i(X_i(t_k), y_i') is clear of the static world and
   sigma_ij(N_i, R_j) >= 0 for every other robot j, where R_j = N_j for a robot that accepted
   earlier in this round and R_j = H_j for every other (held, or not yet decided).
   A robot that accepts nothing holds: y_i stays, its range is H_i.
3. Every robot's level s_i is the least of its static clearance and its pairwise levels
   against the others' final ranges.

**Back-off** (the deadlock rule): a robot held ``patience`` rounds in a row proposes instead a
short step back along its reference, to its right or to its left (BACK_OFF_STEPS robot radii),
each checked exactly as any proposal in step 2 (the certified one with the largest level is
taken): a knot of robots that wait for one another loosens, and safety is untouched.

The step proposed is T k_g ||r_i|| ("greedy", the default) or the single-robot governor's
T k_g min(s_i, ||r_i||) ("level"; one robot alone then runs exactly as SampledDataGovernor).
Why greedy: with the level rule a step shrinks with the pairwise level, so robots that follow
one another in a cycle (a roundabout) slow down geometrically and never arrive; the check is
exact either way, so the rule changes speed, not safety.

**Claim.** Given robots at rest at their starts with pairwise levels >= 0 and each clear of
the static world, no two robots touch and no robot touches an obstacle, at any time, for any
gain and period.

*Proof.* Let F_i^k be robot i's final range of round k (N_i if it accepted, H_i if it held).
It suffices that after every round robot i's position stays in F_i^k while y_i is held from
t_k, each F_i^k is clear of the world and the F^k are pairwise >= rho_i + rho_j apart (call
it I_k). Containment: an accepted N_i = M_i(X_i(t_k), y_i') holds the motion from X_i(t_k)
(the defining property of a motion range prediction, from the exact state); a held robot's
motion from t_k is part of its motion from t_(k-1), so it stays in F_i^(k-1), and in H_i: for a
nesting range H_i = M_i(X_i(t_k), y_i) lies in F_i^(k-1) (the range nests) and holds the
motion by the same property; otherwise H_i is the range it was accepted with, F_i^(k-1). By
induction on k. World: an accepted N_i was checked; a held H_i lies in F_i^(k-1) (nesting) or
is it, and F_i^(k-1) is clear. Pairs (i, j), i decided before j in round k:
- j accepted: j's check compared N_j with R_i = F_i^k (i was decided);
- j held, i accepted: i's check compared N_i with H_j = F_j^k (j was not yet decided);
- both held: H_i and H_j lie in (or are) F_i^(k-1) and F_j^(k-1), which were apart (I_(k-1)),
  so they are apart (the distance between subsets is at least the distance between the sets).
Round 0 starts from rest at y_i = x_i(0), where every range is the start point.

**Decentralised form** (``communication_radius`` R): robot i checks only the robots within R
of it at t_k (the ones it can hear), and accepts a range only if it lies within the leash
L = (R - 2 rho_max) / 3 of its position x_i(t_k). *Claim:* the guarantee above still holds.
*Proof.* Let c_j be robot j's position when it last accepted a step (its start before that).
Its final range lies in B(c_j, L): an accepted one by the leash check, a held one because it
lies in the range it accepted (nesting) or is it. Robot j is in its range, so |x_j(t) - c_j| <= L and
the range lies in B(x_j(t_k), 2 L). A new range N_i lies in B(x_i(t_k), L). So for a pair
with |x_i(t_k) - x_j(t_k)| > R = 3 L + 2 rho_max, N_i and robot j's range are more than
rho_i + rho_j apart, whichever j's is (new or held): the checks skipped are the ones that
cannot fail. Pairs within R are checked as before, and both-held pairs as above. What each
robot needs is its neighbours' ranges and the round's order: a broadcast within R.

Everything is checked against each robot's exact state at t_k: for robots stepped exactly at
the period (robots.exact_chain) it is exact; a continuous plant (a unicycle) is integrated
between updates, as in a single-robot sampled-data run. The continuous-time governor is not
offered for many robots: its safety rests on an integrator step that cannot jump past a level
that now depends on every other robot's step as well.
"""

from __future__ import annotations

import math
import time

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._log import WarnOnce
from drake_gov._validation import InputError, check_positive_float, check_positive_int
from drake_gov.coordination.pairwise import Range, box_reaches, motion_range, pair_level, range_nests
from drake_gov.governor import DEFAULT_GOVERNOR_GAIN, checked_step
from drake_gov.names import STEP_RULES  # noqa: F401 (the proposal rules, the module docstring; re-exported)

#: Rounds held in a row before a robot backs off (1 s at 20 Hz: long enough that a robot waiting
#: for another to pass does not back off first).
DEFAULT_PATIENCE = 20
#: The back-off candidates' lengths [robot radii]: about one robot out of a knot, and less.
BACK_OFF_STEPS = (1.0, 0.5, 0.25)
#: What blocked_by records for a proposal refused because its range left the leash.
LEASH = "leash"


def _extent(region: Range, position: np.ndarray) -> float:
    """How far [m] the Range reaches from ``position`` (d,): max |p - position| + radius."""
    return float(np.max(np.linalg.norm(region.points - position, axis=1))) + region.radius


class CoordinatedGovernors(LeafSystem):
    """N robots' governors in one round per period (the module docstring proves it safe).

    Discrete state, per robot i: y_i (d,) [m] and s_i (1,) [m].

    Input ports, per robot (``names[i]``):
        ``{name}.reference``: (d,) r_i(y_i) from its planner.
        ``{name}.robot_state``: (state_size_i,) X_i.
    Output ports, per robot:
        ``{name}.governor_position``: (d,) y_i (no direct feedthrough).
        ``{name}.safety_level``: (1,) s_i as last checked.

    A numerical failure in a check is unsafe (the proposal is refused; safety.SafetyAssessment
    logs it once); an uncertified pairwise distance likewise, logged once here.
    """

    def __init__(self, names: list[str], safeties: list, radii: list[float], starts: list,
                 gain: float = DEFAULT_GOVERNOR_GAIN, period: float = 0.05,
                 reference_horizons: list[float | None] | None = None, step_rule: str = "greedy",
                 patience: int | None = DEFAULT_PATIENCE, communication_radius: float | None = None):
        """
        Args:
            names: the robots' names (unique).
            safeties: each robot's SafetyAssessment of the static world (its prediction and state size).
            radii: rho_i [m].
            starts: (d,) each robot's y_i(0) [m] (at rest there).
            gain: k_g > 0 [1/s], every robot's.
            period: T > 0 [s].
            reference_horizons: each planner's reference horizon [s] (governor.SampledDataGovernor), or None.
            step_rule: "greedy" (each proposal the step T k_g ||r_i||, halved until clear) or "level"
                (the single-robot governor's T k_g min(s_i, ||r_i||)).
            patience: rounds a robot is held in a row before it backs off (None: never).
            communication_radius: R [m] of the decentralised form (each robot checks only the robots
                within R of it, and keeps its ranges within the leash (R - 2 max rho) / 3 of its
                position); None: every robot checks every other.
        """
        super().__init__()
        count = len(names)
        if count < 1 or len(set(names)) != count:
            raise InputError(f"names must be unique and at least one, got {names}")
        if not (len(safeties) == len(radii) == len(starts) == count):
            raise InputError("names, safeties, radii and starts must have one entry per robot")
        dims = {safety.dim for safety in safeties}
        if len(dims) != 1:
            raise InputError(f"every robot must have the same dimension, got {sorted(dims)}")
        self.dim = dims.pop()
        self.names = list(names)
        self.safeties = list(safeties)
        self.radii = [float(r) for r in radii]
        self.gain = check_positive_float(gain, "gain")
        self.period = check_positive_float(period, "governor_period")
        self.horizons = [None] * count if reference_horizons is None else list(reference_horizons)
        if step_rule not in STEP_RULES:
            raise InputError(f"step_rule must be one of {', '.join(STEP_RULES)}, got {step_rule!r}")
        self.step_rule = step_rule
        self.patience = math.inf if patience is None else check_positive_int(patience, "patience")
        self.communication_radius, self.leash = None, None
        if communication_radius is not None:
            self.communication_radius = check_positive_float(communication_radius, "communication_radius")
            self.leash = (self.communication_radius - 2.0 * max(self.radii)) / 3.0
            if self.leash <= 0.0:
                raise InputError(f"communication_radius must exceed two robot diameters ({4 * max(self.radii):g} m), "
                                 f"got {communication_radius:g}")
        self.warn = WarnOnce("CoordinatedGovernors")
        #: Per robot: updates taken whole, taken after halving, held (no fraction clear).
        self.counts = [{"whole": 0, "halved": 0, "held": 0, "backed_off": 0} for _ in names]
        #: Per robot, per refused proposal: whose range refused it (None: the world; LEASH: the
        #: decentralised form's leash).
        self.blocked_by: list[list[str | None]] = [[] for _ in names]
        self._rounds, self._round_time = 0, 0.0
        self.reference_inputs, self.robot_state_inputs = [], []
        self._positions, self._levels = [], []
        for name, safety, start in zip(self.names, self.safeties, starts, strict=True):
            self.reference_inputs.append(self.DeclareVectorInputPort(f"{name}.reference", self.dim))
            self.robot_state_inputs.append(self.DeclareVectorInputPort(f"{name}.robot_state", safety.state_size))
            self._positions.append(self.DeclareDiscreteState(BasicVector(np.asarray(start, float))))
            self._levels.append(self.DeclareDiscreteState(BasicVector([np.nan])))  # NaN: not yet checked
        #: Rounds each robot has been held in a row (the back-off rule's count).
        self._streaks = self.DeclareDiscreteState(BasicVector(np.zeros(count)))
        #: Per robot: whether its range nests (else a held robot keeps its accepted range, the
        #: module docstring), and that range (None until it accepts one), an abstract state.
        self._nests = [range_nests(safety.prediction) for safety in self.safeties]
        self._accepted = self.DeclareAbstractState(Value[object]([None] * count))
        radii = np.asarray(self.radii)
        self._separations = radii[:, None] + radii[None, :]
        self._skip = np.eye(count, dtype=bool)  # row i: robot i itself
        self.governor_position_outputs = [self.DeclareStateOutputPort(f"{name}.governor_position", index)
                                          for name, index in zip(self.names, self._positions, strict=True)]
        self.safety_level_outputs = [self.DeclareStateOutputPort(f"{name}.safety_level", index)
                                     for name, index in zip(self.names, self._levels, strict=True)]
        # Unrestricted, as the single-robot governor's: exactly stepped robots move with this round's y.
        self.DeclarePeriodicUnrestrictedUpdateEvent(self.period, 0.0, self._update)

    @property
    def warnings(self) -> list[str]:
        """Every distinct warning logged so far."""
        return list(self.warn.warnings)

    @property
    def mean_round_us(self) -> float:
        """The mean wall time of one update's round so far [us] (NaN before the first)."""
        return 1e6 * self._round_time / self._rounds if self._rounds else math.nan

    def _range(self, i: int, state: np.ndarray, y: np.ndarray) -> Range:
        return motion_range(self.safeties[i].prediction, state, y)

    def _apart(self, i: int, candidate: Range, boxes: np.ndarray, ranges: list, upper: float,
               unseen: np.ndarray | None = None) -> tuple[float, int | None]:
        """(min(upper, least pairwise level of ``candidate`` against every other robot's range in
        ``ranges``), the j that gave a negative one or None). ``boxes`` (N, 2, d) are the ranges'
        boxes: the pairs are visited nearest box first and the visit stops where a box's gap is
        already at least the least level found (the exact level cannot be lower). ``unseen``
        (N,) marks robots beyond robot i's communication radius (the decentralised form: not checked)."""
        skip = self._skip[i] if unseen is None else (unseen | self._skip[i])
        reach = box_reaches(candidate.box[0], candidate.box[1], boxes,
                            self._separations[i], skip)
        best, culprit = upper, None
        for j in np.argsort(reach).tolist():
            if reach[j] >= best:
                break
            level = pair_level(candidate, ranges[j], float(self._separations[i][j]))
            if math.isnan(level):
                self.warn("pair", "a pairwise distance could not be certified; the proposal is refused")
                return -math.inf, j
            if level < best:
                best = level
                if level < 0.0:
                    return level, j
        return best, culprit

    def round(self, states: list, positions: list, references: list, levels: list, streaks: list,
              k: int, accepted: list | None = None) -> tuple[list, list, list, list]:
        """One round (the module docstring): the new (y_i, s_i), held streaks and accepted ranges of
        every robot from their states X_i (state_size_i,), positions y_i (d,), references r_i (d,),
        levels s_i, streaks (rounds held in a row) and accepted ranges (None: none yet), in the
        priority order rotated by k (the period's index)."""
        count = len(self.names)
        accepted = [None] * count if accepted is None else list(accepted)
        final = [self._range(i, states[i], positions[i]) if self._nests[i] or accepted[i] is None else accepted[i]
                 for i in range(count)]  # the held ranges first
        boxes = np.array([r.box for r in final])
        unseen = [None] * count
        if self.communication_radius is not None:  # who each robot hears: its neighbours at t_k
            places = np.array([state[:self.dim] for state in states])
            apart = np.linalg.norm(places[:, None] - places[None], axis=2) > self.communication_radius
            unseen = list(apart)
        statics = [None] * count
        new_positions, new_streaks = list(positions), list(streaks)
        sizing = (lambda level: math.inf) if self.step_rule == "greedy" else (lambda level: level)
        for i in [(k + n) % count for n in range(count)]:
            seen = {}  # what the checks found: the last candidate's range, static clearance and culprit

            def clearance(candidate, i=i, seen=seen):
                # The other robots first: in a crowd they refuse most candidates, and a refused one
                # then costs no static check (the level, min of both, is the same either way).
                seen.update(static=None, culprit=None, range=self._range(i, states[i], candidate))
                if self.leash is not None and _extent(seen["range"], states[i][:self.dim]) > self.leash:
                    seen["culprit"] = LEASH
                    return None  # the decentralised form: a range must stay within the leash
                level, seen["culprit"] = self._apart(i, seen["range"], boxes, final, math.inf, unseen[i])
                if level < 0.0:
                    return level
                static = seen["static"] = self.safeties[i].clearance(states[i], candidate)
                if static is None or static < 0.0:
                    return None
                return min(level, static)

            norm, length, taken = checked_step(positions[i], references[i], sizing(levels[i]), clearance,
                                               self.period, self.gain, self.horizons[i], self.warn,
                                               probe=self.step_rule == "greedy")
            if taken is None and length > 0.0:
                self.counts[i]["held"] += 1
                culprit = seen["culprit"]
                self.blocked_by[i].append(culprit if culprit in (None, LEASH) else self.names[culprit])
                new_streaks[i] = streaks[i] + 1
                if new_streaks[i] >= self.patience:  # held too long: back off, checked like any step
                    taken = self._back_off(i, positions[i], references[i] / norm, clearance, seen)
                    if taken is not None:
                        self.counts[i]["backed_off"] += 1
                        new_streaks[i] = 0
            elif taken is not None:
                self.counts[i]["whole" if taken[2] == 0 else "halved"] += 1
                new_streaks[i] = 0
            if taken is not None:
                new_positions[i], final[i], statics[i] = taken[0], seen["range"], seen["static"]
                boxes[i], accepted[i] = final[i].box, final[i]
        new_levels = []
        for i in range(count):  # each level against the others' final ranges
            static = statics[i] if statics[i] is not None else self.safeties[i].clearance(states[i], new_positions[i])
            static = 0.0 if static is None else max(0.0, static)
            new_levels.append(max(0.0, self._apart(i, final[i], boxes, final, static, unseen[i])[0]))
        return new_positions, new_levels, new_streaks, accepted

    def _back_off(self, i: int, y: np.ndarray, direction: np.ndarray, clearance, seen: dict):
        """The certified back-off of robot i from y with the largest level, or None: BACK_OFF_STEPS
        robot radii back along its reference ``direction`` (unit), to its right (in the plane) or
        to its left. The last candidate checked is re-checked so ``seen`` describes the one taken."""
        sides = [-direction]
        if self.dim >= 2 and abs(direction[0]) + abs(direction[1]) > 0.0:
            right = np.zeros(self.dim)
            right[:2] = direction[1], -direction[0]
            right /= np.linalg.norm(right)
            sides += [right, -right]
        best = None
        for side in sides:
            for size in BACK_OFF_STEPS:
                candidate = y + (size * self.radii[i]) * side
                level = clearance(candidate)
                if level is not None and level >= 0.0 and (best is None or level > best[1]):
                    best = (candidate, level)
        if best is not None:
            clearance(best[0])  # seen: this candidate's range and static clearance
        return None if best is None else (best[0], best[1], 0)

    def _update(self, context, state) -> None:
        started = time.perf_counter()
        discrete = context.get_discrete_state()
        states = [port.Eval(context) for port in self.robot_state_inputs]
        positions = [discrete.value(index).copy() for index in self._positions]
        references = [port.Eval(context) for port in self.reference_inputs]
        levels = [float(discrete.value(index)[0]) for index in self._levels]
        streaks = discrete.value(self._streaks).tolist()
        accepted = context.get_abstract_state(self._accepted).get_value()
        k = int(round(context.get_time() / self.period))
        if any(math.isnan(level) for level in levels):  # the first round: nothing checked yet
            levels = self.round(states, positions, [np.zeros(self.dim)] * len(states),
                                [0.0] * len(states), streaks, 0, accepted)[1]
        new_positions, new_levels, new_streaks, accepted = self.round(states, positions, references, levels,
                                                                     streaks, k, accepted)
        state.get_mutable_abstract_state(self._accepted).set_value(accepted)
        out = state.get_mutable_discrete_state()
        out.get_mutable_vector(self._streaks).SetFromVector(new_streaks)
        for index, value in zip(self._positions, new_positions, strict=True):
            out.get_mutable_vector(index).SetFromVector(value)
        for index, value in zip(self._levels, new_levels, strict=True):
            out.get_mutable_vector(index).SetAtIndex(0, value)
        self._rounds += 1
        self._round_time += time.perf_counter() - started
