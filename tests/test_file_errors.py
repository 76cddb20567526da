"""Every bad scenario file a new user wrote gives one line naming the file, the entry and its
line (table-driven: a file's text and the parts the message must contain; no input may hang)."""

import pytest
from helpers import file_error_message

from drake_gov.config import ScenarioFileError, load_scenario

ROOM = "robot_radius: 0.2\nworkspace: {lower: [-1, -1], upper: [10, 10]}\npath: [[0, 0], [5, 5]]\n"

FILE_CASES = [
    ("empty", "", ["the file is empty"]),
    ("only a comment", "# nothing here\n", ["the file is empty"]),
    ("a list at the top", "- 1\n- 2\n", ["expected entries (key: value)"]),
    ("mixed dimensions", "robot_radius: 0.2\nworkspace: {lower: [0, 0], upper: [10, 10]}\n"
     "path: [[1, 1], [5, 5, 1]]\n", ["path (line 3)", "path[1] is 3-D but path[0] is 2-D"]),
    ("an obstacle not in a list", "robot_radius: 0.2\nobstacles: !Box {lower: [1, 1], upper: [2, 2]}\n"
     "path: [[0, 0], [5, 5]]\n", ["obstacles (line 2)", "expected a list"]),
    ("an unknown tag", "robot_radius: 0.2\nobstacles:\n  - !Circle {center: [1, 1], radius: 2}\n"
     "path: [[0, 0], [5, 5]]\n", ["obstacles[0] (line 3)", "unknown tag !Circle",
                                  "!Polygon, !Polytope, !Box"]),
    ("an unknown robot tag", ROOM + "robot: !Drone {}\n", ["robot (line 4)", "unknown tag !Drone",
                                                           "!IntegratorChain, !Unicycle"]),
    ("a NaN radius", "robot_radius: .nan\npath: [[0, 0], [5, 5]]\n", ["robot_radius (line 1)", "got nan"]),
    ("a missing radius", "path: [[0, 0], [5, 5]]\n", ["robot_radius", "missing"]),
    ("a syntax error", "robot_radius: 0.2\npath: [[0, 0], [5, 5]\n", ["(line 3, column", "YAML syntax error"]),
    ("a tab", "robot_radius: 0.2\npath:\n\t- [0, 0]\n", ["(line 3, column 1)", "not tabs"]),
    ("order 0", ROOM + "robot: {order: 0}\n", ["robot (line 4)", "order must be an integer >= 1"]),
    ("order 50", ROOM + "robot: {order: 50}\n", ["robot (line 4)", "order must be at most 12"]),
    ("a unicycle prediction for a chain", ROOM + "robot: {order: 2, prediction: icecream}\n",
     ["robot (line 4)", "prediction must be one of"]),
    ("positive roots", ROOM + "robot: {order: 2, roots: [1, -2]}\n", ["robot (line 4)", "strictly negative"]),
    ("roots of another order", ROOM + "robot: {order: 3, roots: [-1, -2]}\n", ["robot (line 4)", "roots must have"]),
    ("a unicycle in 3-D", "robot_radius: 0.2\nworkspace: {lower: [-1, -1, -1], upper: [10, 10, 10]}\n"
     "path: [[0, 0, 0], [5, 5, 5]]\nrobot: !Unicycle {}\n", ["robot (line 4)", "2-D world"]),
    ("k_omega below k_v", ROOM + "robot: !Unicycle {k_v: 2, k_omega: 1, prediction: icecream}\n",
     ["robot (line 4)", "k_omega >= k_v"]),
    ("an unknown integration scheme", ROOM + "simulator: {integration_scheme: rk9}\n",
     ["simulator (line 4)", "integration_scheme: expected one of", "runge_kutta3", "got 'rk9'"]),
    ("accuracy 0", ROOM + "simulator: {accuracy: 0}\n", ["simulator (line 4)", "accuracy: expected"]),
    ("a negative step", ROOM + "simulator: {max_step_size: -1}\n", ["simulator (line 4)", "max_step_size"]),
    ("a governor period of 0", ROOM + "governor: {period: 0}\n", ["governor (line 4)", "period"]),
    ("a path through an obstacle", "robot_radius: 0.2\nworkspace: {lower: [0, 0], upper: [10, 10]}\n"
     "obstacles:\n  - !Box {lower: [4, 0], upper: [6, 10]}\npath: [[1, 1], [9, 9]]\n",
     ["path[0] (line 5)", "crosses an inflated obstacle"]),
]


@pytest.mark.timeout(60)
@pytest.mark.parametrize("text, parts", [c[1:] for c in FILE_CASES], ids=[c[0] for c in FILE_CASES])
def test_scenario_file_errors_are_one_line(tmp_path, text, parts):
    message = file_error_message(tmp_path, text, load_scenario, ScenarioFileError)
    for part in parts:
        assert part in message, (part, message)
    assert "drake_gov.config" not in message and "<class" not in message
