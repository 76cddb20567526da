"""Campaigns: engine-independent rows, errors as rows, killed workers, resume, bad input."""

import os
import signal
import subprocess
import sys

import pytest
from cli_run import cli  # noqa: E402

pytest.importorskip("distributed")
pd = pytest.importorskip("pandas")

from drake_gov.campaign import CampaignError, CampaignSpec, expand, load_campaign  # noqa: E402
from drake_gov.campaign import run as campaign_run  # noqa: E402
from drake_gov.campaign.spec import RandomWorlds, RobotEntry  # noqa: E402
from drake_gov.config import UnicycleConfig  # noqa: E402

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples", "campaigns")


def _small(seeds=(0, 1), orders=(1, 2)):
    return CampaignSpec(name="small", scenarios=["cluttered", RandomWorlds(seeds=list(seeds), obstacles=[6, 9])],
                        robots=[RobotEntry(orders=list(orders), predictions=["vandermonde"])])


def _same(a, b):
    a, b = a.drop(columns="wall_time_s").reset_index(drop=True), b.drop(columns="wall_time_s").reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b)


@pytest.fixture(scope="module")
def cluster2():
    client, cluster = campaign_run.local_client(2)
    yield client
    client.close()
    cluster.close()


def test_rows_do_not_depend_on_the_engine(cluster2):
    spec = _small()
    serial = campaign_run.run_campaign(spec, serial=True)
    assert len(serial) == 6 and serial["reached"].all() and (serial["error"] == "").all()
    one_client, one_cluster = campaign_run.local_client(1)
    try:
        one = campaign_run.run_campaign(spec, one_client)
    finally:
        one_client.close()
        one_cluster.close()
    two = campaign_run.run_campaign(spec, cluster2)
    _same(serial, one)
    _same(serial, two)
    assert list(serial.columns) == list(campaign_run.COLUMNS)


def test_a_bad_scenario_file_is_refused_before_the_first_run(tmp_path):
    good = tmp_path / "room.yaml"
    good.write_text("robot_radius: 0.2\nworkspace: {lower: [0, 0], upper: [5, 5]}\npath: [[1, 1], [4, 4]]\n")
    bad = tmp_path / "broken.yaml"
    bad.write_text("robot_radius: 0.2\npath: [[1, 1], [4, 4]]\nobstacels: []\n")
    spec = CampaignSpec(scenarios=[str(good), str(bad)], robots=[RobotEntry(orders=[2], predictions=["vandermonde"])])
    out = tmp_path / "rows.parquet"
    with pytest.raises(ValueError, match="broken.yaml.*obstacels"):
        campaign_run.run_campaign(spec, serial=True, out=str(out))
    assert not out.exists()


def test_a_run_that_raises_is_a_row(tmp_path, monkeypatch):
    import drake_gov

    room = tmp_path / "room.yaml"
    room.write_text("robot_radius: 0.2\nworkspace: {lower: [0, 0], upper: [5, 5]}\npath: [[1, 1], [4, 4]]\n")
    real = campaign_run.simulate

    def flaky(scenario, robot, **options):
        if robot.order == 3:
            raise drake_gov.SimulationError("the robot state became non-finite")
        return real(scenario, robot, **options)

    monkeypatch.setattr(campaign_run, "simulate", flaky)
    spec = CampaignSpec(scenarios=[str(room)], robots=[RobotEntry(orders=[2, 3], predictions=["vandermonde"])])
    rows = campaign_run.run_campaign(spec, serial=True)
    assert len(rows) == 2
    assert rows.iloc[0]["reached"] and rows.iloc[0]["error"] == ""
    assert "non-finite" in rows.iloc[1]["error"] and not rows.iloc[1]["reached"]


def test_killed_worker_loses_and_duplicates_nothing(cluster2, tmp_path):
    spec = _small(seeds=(0, 1, 2, 3, 4), orders=(1, 2))
    pids = list(cluster2.run(os.getpid).values())
    killed = []

    def kill_one(row):
        if not killed:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

    out = tmp_path / "runs.parquet"
    rows = campaign_run.run_campaign(spec, cluster2, out=str(out), on_result=kill_one)
    assert killed
    expected = {r["run_id"] for r in expand(spec)}
    assert len(rows) == len(expected) == 12 and set(rows["run_id"]) == expected
    assert rows["run_id"].is_unique and (rows["error"] == "").all()
    on_disk = pd.read_parquet(out)
    assert len(on_disk) == 12 and on_disk["run_id"].is_unique
    assert not os.path.exists(f"{out}.journal.jsonl")  # complete: the journal is gone


def test_resume_after_an_interruption(tmp_path):
    spec = _small()
    out = str(tmp_path / "runs.parquet")
    seen = []

    def interrupt(row):
        seen.append(row["run_id"])
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        campaign_run.run_campaign(spec, serial=True, out=out, on_result=interrupt)
    assert len(campaign_run.read_rows(out)) == 3  # what finished was kept
    ran = []
    rows = campaign_run.run_campaign(spec, serial=True, out=out, resume=True, on_result=lambda r: ran.append(r))
    assert len(ran) == 3 and len(rows) == 6 and rows["run_id"].is_unique
    _same(rows, campaign_run.run_campaign(spec, serial=True))


def test_ci_campaign_on_two_workers(cluster2):
    rows = campaign_run.run_campaign(load_campaign(os.path.join(EXAMPLES, "ci.yaml")), cluster2)
    assert len(rows) == 21
    assert (rows["error"] == "").all() and rows["reached"].all()
    assert (rows["min_clearance"] > 0.0).all()  # 0 collisions


@pytest.mark.parametrize("text, message", [
    ("name: x\nscenarios: [cluttered]\nrobots: [{orders: [2]}]\nt_finale: 3\n", "t_finale"),
    ("name: x\nscenarios: []\nrobots: [{orders: [2]}]\n", "expands to no runs"),
    ("name: x\nscenarios: [!RandomWorlds {seeds: [0], obstacles: [-1, 5]}]\nrobots: [{}]\n",
     r"scenarios\[0\]: obstacles must be \[min, max\]"),
    ("name: x\nscenarios: [!RandomWorlds {seeds: [0], robot_radius: [0.4, 0.1]}]\nrobots: [{}]\n",
     r"scenarios\[0\]: robot_radius"),
    ("name: x\nscenarios: [maze]\nrobots: [{}]\n", r"scenarios\[0\]: 'maze' is neither"),
    ("name: x\nscenarios: [cluttered]\nrobots: [{robot: !Unicycle {}, predictions: [cone]}]\n",
     r"robots\[0\]: prediction 'cone' is not one of the unicycle"),
    ("name: x\nscenarios: [cluttered]\nrobots: [{robot: !Unicycle {}, orders: [2]}]\n",
     r"robots\[0\]: the unicycle robot takes no orders"),
    ("name: x\nscenarios: [cluttered]\nrobots: [{}]\ngovernor_periods: [0.0]\n", "governor_periods must be"),
    ("name: x\nscenarios: [cluttered]\nrobots: [{}]\nrobust: [{state_error: 0.02}]\n",
     "robust: robust bounds need the sampled-data governor; add governor_periods"),
    ("name: x\nscenarios: [cluttered]\nrobots: [{}]\ngovernor_periods: [0.1]\nrobust: [{state_error: -1}]\n",
     r"robust\[0\]: robust state_error must be a finite number >= 0"),
])
def test_bad_campaign_files(text, message, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(CampaignError, match=message):
        load_campaign(path)
    out = tmp_path / "out.parquet"
    result = cli("campaign", path, "--out", out)  # in this process (tests/cli_run.py)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert not out.exists() and not os.path.exists(f"{out}.journal.jsonl")


def test_unreachable_scheduler_fails_before_any_run(tmp_path, monkeypatch):
    from drake_gov.campaign import cluster

    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 2)
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        campaign_run.connect("tcp://127.0.0.1:9")
    out = tmp_path / "out.parquet"
    result = subprocess.run([sys.executable, "-m", "drake_gov.cli", "campaign", os.path.join(EXAMPLES, "ci.yaml"),
                             "--scheduler", "tcp://127.0.0.1:9", "--out", str(out)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "cannot reach the Dask scheduler" in result.stderr
    assert not out.exists()


def test_report(tmp_path):
    spec = CampaignSpec(scenarios=["cluttered"],
                        robots=[RobotEntry(orders=[2], predictions=["lyapunov", "vandermonde"]),
                                RobotEntry(UnicycleConfig(), predictions=["ball"])])
    out = tmp_path / "runs.parquet"
    campaign_run.run_campaign(spec, serial=True, out=str(out))
    result = subprocess.run([sys.executable, "-m", "drake_gov.cli", "report", str(out), "--out", str(tmp_path / "r")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    text = (tmp_path / "r" / "report.md").read_text()
    assert text.startswith("3 runs: 3 reached, 0 collisions, 0 errors")
    assert "| integrator_chain | 2 | lyapunov | 1 | 1 | 0 | 0 |" in text
    for name in ("travel_times.png", "speedup_clearance.png"):
        assert (tmp_path / "r" / name).stat().st_size > 10_000


def test_governor_periods_are_an_axis_and_a_column():
    """governor_periods multiplies the runs (ids of the continuous runs unchanged) and its rows
    equal simulate with that period."""
    from drake_gov import scenarios, simulate

    plain = expand(_small(seeds=(0,), orders=(2,)))
    spec = _small(seeds=(0,), orders=(2,))
    spec.governor_periods = [0.05, 0.1]
    runs = expand(spec)
    assert len(runs) == 2 * len(plain) and {r["governor_period"] for r in runs} == {0.05, 0.1}
    assert not {r["run_id"] for r in plain} & {r["run_id"] for r in runs}
    rows = campaign_run.run_campaign(spec, serial=True)
    cluttered = rows[(rows["scenario"] == "cluttered") & (rows["governor_period"] == 0.1)].iloc[0]
    direct = simulate(scenarios.get_scenario("cluttered"), 2, "vandermonde", governor_period=0.1)
    assert cluttered["travel_time"] == direct.travel_time and cluttered["steps"] == 0
    assert rows["governor_period"].notna().all()


def test_without_gains_each_scenario_runs_at_its_own():
    """No governor_gains: a BARN-like world runs at BARN's gain (barn.GOVERNOR_GAIN), a built-in at
    its file's, and the rows say so; a given gain applies to both. The BARN row equals simulate
    on that world as the scenario says."""
    from drake_gov import simulate
    from drake_gov.campaign.spec import BarnLike
    from drake_gov.scenarios import barn
    from drake_gov.scenarios.builtin import load_builtin

    own = CampaignSpec(scenarios=["corridor", BarnLike(seeds=[3])], robots=[RobotEntry(orders=[1])], t_final=60.0)
    rows = campaign_run.run_campaign(own, serial=True).set_index("scenario")
    corridor_gain = load_builtin("corridor").config.governor_gain
    assert rows.loc["barn_like-3", "governor_gain"] == barn.GOVERNOR_GAIN != corridor_gain
    assert rows.loc["corridor", "governor_gain"] == corridor_gain
    direct = simulate(barn.barn_like(3), 1, "lyapunov" if rows.loc["barn_like-3", "prediction"] == "lyapunov"
                      else "vandermonde", t_final=60.0)
    assert rows.loc["barn_like-3", "travel_time"] == direct.travel_time
    own.governor_gains = [6.0]
    assert {r["governor_gain"] for r in expand(own)} == {6.0}


def test_moving_worlds_entries_and_rows():
    """!MovingWorlds expands to random_moving scenarios (each seed its own counts), its rows carry
    the moving figures, and a moving robot never touched a person (the property the campaign
    examples/campaigns/moving.yaml measures at scale)."""
    from drake_gov.campaign.entries import MovingWorlds

    spec = CampaignSpec(name="m", scenarios=[MovingWorlds(seeds=[1, 2], movers=[2, 3])],
                        robots=[RobotEntry(orders=[1])], governor_gains=[8.0], governor_periods=[0.1], t_final=60.0)
    runs = expand(spec)
    assert [r["scenario"]["kind"] for r in runs] == ["random_moving"] * 2
    assert all(2 <= r["scenario"]["movers"] <= 3 for r in runs)
    rows = campaign_run.run_campaign(spec, serial=True)
    assert (rows["error"] == "").all() and not rows["collision"].any()
    assert rows["struck_at_rest"].notna().all() and rows["min_clearance_moving"].notna().all()
    from drake_gov.campaign.report import markdown

    assert "runs struck at rest" in markdown(rows) and "runs struck at rest" not in markdown(
        campaign_run.run_campaign(_small(seeds=(0,), orders=(1,)), serial=True))
    with pytest.raises(ValueError, match=r"scenarios\[0\]: speed must be \[min, max\]"):
        expand(CampaignSpec(name="m", scenarios=[MovingWorlds(count=1, speed=[2.0, 1.0])],
                            robots=[RobotEntry(orders=[1])], governor_periods=[0.1]))


def test_moving_worlds_take_unicycles_and_drones_in_3d():
    """!MovingWorlds {dim: 3} (flying cubes) with Drake's quadrotor, and 2-D ones with the unicycle
    (both certified by their futures): rows without an error or a collision of a moving robot; the
    source reads random_moving:SEED,3; a bad dim is one line."""
    from drake_gov.campaign.entries import MovingWorlds
    from drake_gov.config import QuadrotorConfig
    from drake_gov.scenarios.sources import parse_source

    spec = CampaignSpec(name="m3", scenarios=[MovingWorlds(seeds=[1], movers=[2, 2], dim=3)],
                        robots=[RobotEntry(QuadrotorConfig(roots=[-2.0] * 4))], governor_gains=[8.0],
                        governor_periods=[0.1], t_final=20.0)
    flat = CampaignSpec(name="m2", scenarios=[MovingWorlds(seeds=[3], movers=[2, 2])],
                        robots=[RobotEntry(UnicycleConfig())], governor_gains=[8.0], governor_periods=[0.1],
                        t_final=20.0)
    for campaign, robot in ((spec, "quadrotor"), (flat, "unicycle")):
        rows = campaign_run.run_campaign(campaign, serial=True)
        assert (rows["error"] == "").all() and not rows["collision"].any() and (rows["robot"] == robot).all()
    assert expand(spec)[0]["scenario"]["dim"] == 3 and parse_source("random_moving:4,3")["dim"] == 3
    with pytest.raises(ValueError, match=r"scenarios\[0\]: dim must be 2 or 3, got 4"):
        expand(CampaignSpec(name="m", scenarios=[MovingWorlds(count=1, dim=4)], robots=[RobotEntry(orders=[1])],
                            governor_periods=[0.1]))
