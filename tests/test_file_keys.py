"""Unknown keys, duplicate keys, misplaced tags and non-integers at every level of scenario and
campaign files: one line naming the file, the entry, its line, what is accepted and, for a
close match, what was meant."""

import pytest
from helpers import file_error_message

from drake_gov.campaign.spec import CampaignError, load_campaign
from drake_gov.config import ScenarioFileError, load_scenario

ROOM = "robot_radius: 0.2\nworkspace: {lower: [-1, -1], upper: [10, 10]}\npath: [[0, 0], [5, 5]]\n"

SCENARIO_CASES = [
    ("a top-level key", ROOM.replace("path:", "pth:"),
     ["pth (line 3): unknown key", "did you mean 'path'?", "expected one of name, robot_radius"]),
    ("obstacle for obstacles", ROOM + "obstacle:\n  - !Box {lower: [1, 1], upper: [2, 2]}\n",
     ["obstacle (line 4): unknown key", "did you mean 'obstacles'?"]),
    ("a workspace key", ROOM.replace("lower:", "low:"), ["workspace (line 2)", "'low'", "did you mean 'lower'?"]),
    ("an obstacle's key", ROOM + "obstacles:\n  - !Box {lower: [1, 1], uper: [2, 2]}\n",
     ["obstacles[0] (line 5)", "unknown key 'uper' for !Box", "did you mean 'upper'?", "expected one of lower, upper"]),
    ("the first obstacle kind's key", ROOM + "obstacles:\n  - {vertex: [[1, 1], [2, 1], [2, 2]]}\n",
     ["obstacles[0] (line 5)", "'vertex' for !Polygon", "did you mean 'vertices'?"]),
    ("a chain's key", ROOM + "robot: {oder: 2}\n", ["robot (line 4)", "'oder' for !IntegratorChain",
                                                   "did you mean 'order'?"]),
    ("a chain's key on a unicycle", ROOM + "robot: !Unicycle {order: 3}\n",
     ["robot (line 4)", "unknown key 'order' for !Unicycle", "expected one of controller, prediction"]),
    ("a governor key", ROOM + "governor: {periode: 0.05}\n", ["governor (line 4)", "did you mean 'period'?"]),
    ("a sensor key", ROOM + "sensor: {rang: 4}\n", ["sensor (line 4)", "did you mean 'range'?"]),
    ("a robust key", ROOM + "robust: {disturbence: 0.1}\n", ["robust (line 4)", "did you mean 'disturbance'?"]),
    ("a planner key", "robot_radius: 0.2\nworkspace: {lower: [-1, -1], upper: [10, 10]}\nstart: [0, 0]\n"
     "goal: [5, 5]\nplanner: {methd: gcs}\n", ["planner (line 5)", "did you mean 'method'?"]),
    ("a map key", ROOM + "map: {fil: floor.yaml}\n", ["map (line 4)", "did you mean 'file'?"]),
    ("a simulator key", ROOM + "simulator: {integration_schem: runge_kutta3}\n",
     ["simulator (line 4)", "did you mean 'integration_scheme'?"]),
    ("a duplicate key", ROOM + "robot_radius: 0.3\n", ["robot_radius (line 4)", "given twice"]),
    ("a duplicate nested key", ROOM + "robot: {order: 2, order: 3}\n", ["robot.order (line 4)", "given twice"]),
    ("a fractional order", ROOM + "robot: {order: 2.5}\n", ["robot.order (line 4)", "expected an integer, got 2.5"]),
    ("a tag on the workspace", ROOM.replace("workspace: {", "workspace: !Box {"),
     ["workspace (line 2)", "takes no tag here, got !Box"]),
    ("mixed dimensions", ROOM + "obstacles:\n  - !Polygon {vertices: [[1, 2], [3, 1.5], [3.5, 3]]}\n"
     "  - !Box {lower: [5, 5, 0], upper: [6, 6, 1]}\n", ["obstacles[1] (line 6)", "is 3-D but path[0] is 2-D"]),
    ("a radius larger than the workspace", ROOM.replace("robot_radius: 0.2", "robot_radius: 1e6"),
     ["robot_radius (line 1)", "diameter must be less than the workspace"]),
]


@pytest.mark.parametrize("text, parts", [c[1:] for c in SCENARIO_CASES], ids=[c[0] for c in SCENARIO_CASES])
def test_scenario_file_keys(tmp_path, text, parts):
    message = file_error_message(tmp_path, text, load_scenario, ScenarioFileError)
    for part in parts:
        assert part in message, (part, message)
    reason = message[len(str(tmp_path / "bad.yaml")):]
    assert "_tag" not in reason and "schema" not in reason and "<class" not in reason, message


CAMPAIGN_CASES = [
    ("a top-level key", "scenarios: [cluttered]\nrobot: [{orders: [2]}]\n",
     ["robot (line 2): unknown key", "did you mean 'robots'?"]),
    ("a robot entry's key", "scenarios: [cluttered]\nrobots: [{order: 2, prediction: lyapunov}]\n",
     ["robots[0] (line 2)", "unknown key 'order'", "did you mean 'orders'?", "expected one of robot, orders"]),
    ("the earlier robot form", "scenarios: [cluttered]\n"
     "robots: [ !IntegratorChain {orders: [1, 2], predictions: [lyapunov]} ]\n",
     ["robots[0] (line 2)", "takes no tag", "{robot: !IntegratorChain {...}, orders: [...]"]),
    ("a robot kind's key", "scenarios: [cluttered]\nrobots: [{robot: !Unicycle {k_w: 1}}]\n",
     ["robots[0].robot (line 2)", "'k_w' for !Unicycle", "did you mean 'k_v'?"]),
    ("a random world's key", "scenarios: [!RandomWorlds {seed: [1]}]\nrobots: [{orders: [2]}]\n",
     ["scenarios[0] (line 1)", "'seed' for !RandomWorlds", "did you mean 'seeds'?"]),
    ("a sensor's key", "scenarios: [cluttered]\nrobots: [{orders: [2]}]\nsensors: [{fov: 90, rnge: 3}]\n",
     ["sensors[0] (line 3)", "did you mean 'range'?"]),
    ("a duplicate key", "scenarios: [cluttered]\nrobots: [{orders: [2]}]\nscenarios: [office]\n",
     ["scenarios (line 3)", "given twice"]),
]


@pytest.mark.parametrize("text, parts", [c[1:] for c in CAMPAIGN_CASES], ids=[c[0] for c in CAMPAIGN_CASES])
def test_campaign_file_keys(tmp_path, text, parts):
    message = file_error_message(tmp_path, text, load_campaign, CampaignError)
    for part in parts:
        assert part in message, (part, message)
    reason = message[len(str(tmp_path / "bad.yaml")):]
    assert "_tag" not in reason and "schema" not in reason, message
