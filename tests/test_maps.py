"""Occupancy-grid maps (ROS map_server): cell-exact loading, thresholds, yaw, round trips, runs."""

import numpy as np
import pytest
from PIL import Image

from drake_gov import Scenario, plan_path, scenarios, simulate
from drake_gov.geometry.maps import MapFileError, load_map, map_obstacles, map_world, rasterize, rectangles


def _write(tmp_path, pixels, name="map", **entries):
    Image.fromarray(np.asarray(pixels, np.uint8), mode="L").save(tmp_path / f"{name}.pgm")
    meta = {"image": f"{name}.pgm", "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "occupied_thresh": 0.65,
            "free_thresh": 0.196, "negate": 0, "mode": "trinary", **entries}
    text = "\n".join(f"{k}: {v}" for k, v in meta.items()) + "\n"
    (tmp_path / f"{name}.yaml").write_text(text)
    return tmp_path / f"{name}.yaml"


def _random_pixels(rng, shape=(30, 40)):
    """Walls (0), free (254) and unknown (205) cells, as map_saver writes them."""
    return rng.choice([0, 254, 205], size=shape, p=[0.25, 0.65, 0.1])


def _inside(world, points, boundary=False):
    """Which points lie in an obstacle (not inflated): clearance + rho < 0 (<= 0 with
    ``boundary``: the closed obstacle, as rasterize counts a centre on an edge)."""
    depth = np.array([world.point_clearance(p) + world.robot_radius for p in points])
    return depth <= 1e-9 if boundary else depth < 0.0


@pytest.mark.parametrize("yaw", [0.0, 0.6])
@pytest.mark.parametrize("unknown", ["occupied", "free"])
def test_loading_is_cell_exact(tmp_path, yaw, unknown):
    rng = np.random.default_rng(1)
    pixels = _random_pixels(rng)
    path = _write(tmp_path, pixels, origin=[-2.0, 1.5, yaw])
    grid = load_map(path, unknown=unknown)
    occupied = pixels == 0
    if unknown == "occupied":
        occupied |= pixels == 205
    np.testing.assert_array_equal(grid.occupied, occupied)
    world = map_world(grid, 0.05)
    centres = grid.cell_centres().reshape(-1, 2)
    np.testing.assert_array_equal(_inside(world, centres), occupied.reshape(-1))
    # The lower-left cell's outer corner is the origin: row -1 (the image's bottom), col 0.
    corner = grid.cell_centres()[-1, 0] - grid.to_world(np.array([0.05, 0.05])) + grid.to_world(np.zeros(2))
    np.testing.assert_allclose(corner, [-2.0, 1.5], atol=1e-12)


def test_rectangles_cover_exactly_and_are_few():
    rng = np.random.default_rng(2)
    cells = rng.uniform(size=(60, 80)) < 0.3
    cells[10:40, 20:50] = True  # a block: one rectangle, not thirty runs
    boxes = rectangles(cells)
    cover = np.zeros(cells.shape, int)
    for r0, r1, c0, c1 in boxes:
        cover[r0:r1, c0:c1] += 1
    np.testing.assert_array_equal(cover, cells.astype(int))  # every cell once, nothing else
    runs = sum(int(np.sum(np.diff(np.r_[0, row.astype(int), 0]) == 1)) for row in cells)
    assert len(boxes) < runs


def test_negate_thresholds_and_modes(tmp_path):
    pixels = np.array([[0, 60, 120, 180, 230, 255]])
    # p = (255 - v) / 255: 1.0, 0.76, 0.53, 0.29, 0.10, 0.0
    grid = load_map(_write(tmp_path, pixels), unknown="free")
    assert grid.occupied.tolist() == [[True, True, False, False, False, False]]
    assert grid.unknown.tolist() == [[False, False, True, True, False, False]]
    negated = load_map(_write(tmp_path, pixels, name="neg", negate=1), unknown="free")
    assert negated.occupied.tolist() == [[False, False, False, True, True, True]]
    strict = load_map(_write(tmp_path, pixels, name="strict", occupied_thresh=0.5, free_thresh=0.5), unknown="free")
    assert strict.occupied.tolist() == [[True, True, True, False, False, False]]
    raw = load_map(_write(tmp_path, np.array([[0, 40, 70, 100, 255]]), name="raw", mode="raw"), unknown="free")
    assert raw.occupied.tolist() == [[False, False, True, True, False]]
    assert raw.unknown.tolist() == [[False, True, False, False, True]]


@pytest.mark.parametrize("entries, message", [
    ({"image": "missing.pgm"}, "image: missing.pgm does not exist"),
    ({"resolution": 0}, "resolution: expected a number > 0"),
    ({"resolution": "fine"}, "resolution: expected a number"),
    ({"origin": [0, 0]}, r"origin: expected \[x, y, yaw\]"),
    ({"mode": "fancy"}, "mode: expected one of trinary, scale, raw"),
    ({"free_thresh": 0.9}, "expected 0 <= free_thresh <= occupied_thresh <= 1"),
])
def test_bad_map_files_are_one_line(tmp_path, entries, message):
    path = _write(tmp_path, np.zeros((3, 3)), **entries)
    with pytest.raises(MapFileError, match=message) as caught:
        load_map(path)
    assert "\n" not in str(caught.value) and str(path) in str(caught.value)


def test_a_file_that_is_not_a_map(tmp_path):
    (tmp_path / "notes.yaml").write_text("hello: world\n")
    with pytest.raises(MapFileError, match="not a map file"):
        load_map(tmp_path / "notes.yaml")
    (tmp_path / "text.pgm").write_text("not an image")
    path = _write(tmp_path, np.zeros((2, 2)), name="bad", image="text.pgm")
    with pytest.raises(MapFileError, match="is not an image"):
        load_map(path)


def test_round_trip_scenario_rasterize_load(tmp_path):
    world = scenarios.cluttered().world
    written = rasterize(world, 0.05, tmp_path / "cluttered.yaml")
    loaded = load_map(tmp_path / "cluttered.yaml")
    np.testing.assert_array_equal(loaded.occupied, written.occupied)
    centres = written.cell_centres().reshape(-1, 2)
    np.testing.assert_array_equal(written.occupied.reshape(-1), _inside(World_of(world), centres, boundary=True))
    assert 0.05 < written.occupied.mean() < 0.5


def World_of(world):  # noqa: N802 (the same obstacles, radius 0: inside means in an obstacle)
    from drake_gov import World

    return World(world.obstacles, 1e-9, world.workspace)


def test_a_governed_run_on_a_loaded_map(tmp_path):
    pixels = np.full((60, 100), 254)
    pixels[0:40, 30:36] = 0   # a wall from the top
    pixels[20:60, 64:70] = 0  # a wall from the bottom
    grid = load_map(_write(tmp_path, pixels))
    world = map_world(grid, 0.2)
    path = plan_path(world, [1.0, 1.0], [9.0, 5.0])
    result = simulate(Scenario(world, path, "map"), 2, "vandermonde")
    assert result.reached and not result.collision and result.min_clearance > 0.0
    assert len(map_obstacles(grid)) == 2


def test_map_in_a_scenario_file_and_the_cli_round_trip(tmp_path):
    """`drake-gov scenario rasterize` writes a map; a scenario file with `map:` and a start
    and a goal runs on it, safe and reaching the goal."""
    from drake_gov import cli, load_scenario

    assert cli.main(["scenario", "rasterize", "cluttered", "--resolution", "0.05",
                     "--out", str(tmp_path / "floor.yaml")]) == 0
    assert (tmp_path / "floor.pgm").exists()
    (tmp_path / "room.yaml").write_text("name: on_a_map\nrobot_radius: 0.2\nmap: {file: floor.yaml}\n"
                                         "start: [0.7, 0.7]\ngoal: [9.2, 9.2]\n")
    scenario = load_scenario(tmp_path / "room.yaml")
    np.testing.assert_allclose(scenario.world.workspace[0], [0, 0])
    result = simulate(scenario, 2, "vandermonde")
    assert result.reached and not result.collision
    truth = scenarios.cluttered().world  # clear of the true obstacles too (cells hold them)
    assert min(truth.point_clearance(p) for p in result.positions) > 0.0
    (tmp_path / "bad.yaml").write_text("robot_radius: 0.2\nmap: {file: nowhere.yaml}\npath: [[1, 1], [2, 2]]\n")
    with pytest.raises(ValueError, match=r"map \(line 2\): .*nowhere.yaml: cannot read the map file"):
        load_scenario(tmp_path / "bad.yaml")


def test_run_a_bare_map_file_from_the_cli(tmp_path):
    from drake_gov import cli

    pixels = np.full((60, 100), 254)
    pixels[0:40, 30:36] = 0
    path = _write(tmp_path, pixels, name="floor")
    assert cli.main(["run", str(path), "--start", "1", "1", "--goal", "9", "5", "--json",
                     str(tmp_path / "run.json")]) == 0
    assert cli.main(["run", str(path)]) == cli.EXIT_USER_ERROR  # a map needs --start and --goal
    assert cli.main(["run", "cluttered", "--start", "1", "1", "--goal", "2", "2"]) == cli.EXIT_USER_ERROR
