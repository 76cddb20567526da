"""The scan manoeuvre: a unicycle whose sensor sees less than 360 degrees turns in place to
look around, at the start and whenever its governor has been held for lack of view.

With a field of view below 360 degrees the robot's position lies on the edge of what it sees:
it knows nothing beside or behind it, and its governor stops wherever the motion range
reaches there (sigma_K = 0). Turning in place helps, and is safe by construction:

- At the start the governor is at the robot (y = x, the robot at rest), so the motion range
  is the point x whatever the heading: the robot turns by the unseen part of the circle.
- Mid-run, once sigma_K has stayed below STALL_LEVEL for STALL_TIME, the robot turns one full
  circle in place. The governor is held throughout (``looking`` makes sigma_K 0), the
  position does not move, so the robot's disk stays where it was (in the free space), and the
  unicycle's state (x, y, theta) ends where it began, theta + 2 pi: the motion range M(X, y)
  afterwards is the one before, now measured against a K that has only grown (memory is
  required), so sigma_K afterwards is at least sigma_K before. The turn lasts a whole number of
  scan periods and ends on an update, so the switch back falls on a step boundary and the
  heading turns by exactly 2 pi (up to rounding).

The robot looks again only after it has moved MOVE_TO_LOOK_AGAIN from where it last looked:
where one full view did not free it, another would not either.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

#: The turn rate [rad/s] of a look around (at most the robot's own turn-rate limit).
LOOK_AROUND_RATE = 1.0
#: The governor counts as held for lack of view while sigma_K is below this [m] ...
STALL_LEVEL = 1e-3
#: ... for this long [s] (a governor slowed by a narrow passage is not held: its level is above).
STALL_TIME = 2.0
#: How far [m] the robot must have moved from where it last looked before it looks again.
MOVE_TO_LOOK_AGAIN = 0.1
#: Discrete state: turning (0/1), turn rate [rad/s], turn end [s], held since [s] (NaN: not
#: held), where it last looked (x, y) [m], how many looks.
TURNING, RATE, TURN_END, HELD_SINCE, LAST_X, LAST_Y, LOOKS = range(7)


def full_turn(rate: float, period: float) -> tuple[float, float]:
    """(rate [rad/s], duration [s]) of one full circle in a whole number of periods, at most ``rate``."""
    periods = math.ceil(2.0 * math.pi / (rate * period))
    return 2.0 * math.pi / (periods * period), periods * period


class LookAround(LeafSystem):
    """When to turn in place, and how fast (see the module docstring).

    Input ports:
        safety_level: (1,) sigma_K [m].
        robot_position: (2,) x [m].
    Output ports:
        turn_rate: (1,) omega [rad/s] of the turn in place, 0 when not looking (from the state only).
        looking: (1,) 1 while looking (the sensed safety level is then 0), else 0.

    Args:
        start: (2,) the robot's start [m].
        initial_turn: the angle [rad] to turn at the start (the unseen part of the circle).
        period: the scan period [s] (the manoeuvre's clock).
        rate: the turn rate [rad/s].
    """

    def __init__(self, start, initial_turn: float, period: float, rate: float = LOOK_AROUND_RATE):
        super().__init__()
        self.period, self.rate = float(period), float(rate)
        # The first turn: the unseen part at ``rate``, in whole periods, and one scan more.
        first = (math.ceil(initial_turn / (self.rate * self.period)) + 1) * self.period
        initial = np.array([1.0, self.rate, first, math.nan, start[0], start[1], 0.0])
        self._index = self.DeclareDiscreteState(BasicVector(initial))
        self.safety_level_input = self.DeclareVectorInputPort("safety_level", 1)
        self.robot_position_input = self.DeclareVectorInputPort("robot_position", 2)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._index)}
        self.turn_rate_output = self.DeclareVectorOutputPort(
            "turn_rate", 1, lambda context, output: output.SetAtIndex(0, self._value(context, RATE)),
            prerequisites_of_calc=ticket)
        self.looking_output = self.DeclareVectorOutputPort(
            "looking", 1, lambda context, output: output.SetAtIndex(0, self._value(context, None)),
            prerequisites_of_calc=ticket)

    def _value(self, context, entry) -> float:
        state = context.get_discrete_state(self._index).get_value()
        if state[TURNING] == 0.0:
            return 0.0
        return 1.0 if entry is None else float(state[entry])

    def looks(self, context) -> int:
        """How many times the robot looked around mid-run (the first turn not counted)."""
        return int(context.get_discrete_state(self._index).get_value()[LOOKS])

    def _update(self, context, discrete_state) -> None:
        state = context.get_discrete_state(self._index).get_value().copy()
        t = context.get_time()
        if state[TURNING] == 1.0:
            if t >= state[TURN_END] - 1e-9 * max(1.0, t):  # ends on this update (a step boundary)
                state[TURNING], state[HELD_SINCE] = 0.0, math.nan
            discrete_state.set_value(self._index, state)
            return
        level = float(self.safety_level_input.Eval(context)[0])
        x = self.robot_position_input.Eval(context)
        if level > STALL_LEVEL:
            state[HELD_SINCE] = math.nan
        elif math.isnan(state[HELD_SINCE]):
            state[HELD_SINCE] = t
        elif (t - state[HELD_SINCE] >= STALL_TIME
              and math.hypot(x[0] - state[LAST_X], x[1] - state[LAST_Y]) >= MOVE_TO_LOOK_AGAIN):
            rate, duration = full_turn(self.rate, self.period)
            state[TURNING], state[RATE], state[TURN_END] = 1.0, rate, t + duration
            state[LAST_X], state[LAST_Y], state[LOOKS] = x[0], x[1], state[LOOKS] + 1.0
        discrete_state.set_value(self._index, state)
