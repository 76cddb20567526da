"""A campaign that is interrupted or resumed wrongly says what is saved and what to do."""

import subprocess
import sys

import pytest


@pytest.mark.timeout(300)
def test_resume_refuses_another_campaigns_file(tmp_path):
    pytest.importorskip("pandas")
    from drake_gov.campaign import CampaignSpec
    from drake_gov.campaign.run import run_campaign
    from drake_gov.campaign.spec import RobotEntry

    out = tmp_path / "rows.parquet"
    first = CampaignSpec(name="a", scenarios=["cluttered"], robots=[RobotEntry(orders=[1])], t_final=60.0)
    run_campaign(first, serial=True, out=str(out))
    again = run_campaign(first, serial=True, out=str(out), resume=True)  # the same campaign: nothing to do
    assert len(again) == 1
    other = CampaignSpec(name="b", scenarios=["cluttered"], robots=[RobotEntry(orders=[2])], t_final=60.0)
    with pytest.raises(ValueError, match="holds the results of another campaign"):
        run_campaign(other, serial=True, out=str(out), resume=True)


@pytest.mark.timeout(300)
def test_ctrl_c_says_what_is_saved_and_how_to_resume(tmp_path):
    """Ctrl-C during a campaign on Dask: one line with the saved count and the exact resume
    command, exit 130, and none of Dask's warnings about closing workers."""
    import signal
    import time

    pytest.importorskip("distributed")
    spec = tmp_path / "long.yaml"
    spec.write_text("name: long\nscenarios: [!RandomWorlds {count: 40, obstacles: [5, 8]}]\n"
                    "robots: [{orders: [1, 2]}]\nt_final: 60\n")
    out = tmp_path / "rows.parquet"
    # SIGINT's default action restored in the child: a test run started in the background of a
    # non-interactive shell inherits SIGINT ignored, and Ctrl-C would then never arrive.
    process = subprocess.Popen([sys.executable, "-m", "drake_gov.cli", "campaign", str(spec), "--workers", "1",
                                "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    journal = tmp_path / "rows.parquet.journal.jsonl"
    deadline = time.time() + 200
    while time.time() < deadline and not (journal.exists() and journal.read_text().count("\n") >= 2):
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    assert "runs are saved in" in lines[0] and f"drake-gov campaign {spec} --out {out} --resume" in lines[0]


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the swallowing is the case
def test_a_ctrl_c_swallowed_where_it_landed_is_raised_again():
    """A SIGINT whose KeyboardInterrupt lands in a __del__ (Python prints "Exception ignored" and
    goes on, as it did once in a weakref callback while Dask's workers started) is raised again by
    the campaign's next check_interrupt; without a Ctrl-C the check passes; the handler is restored."""
    import os
    import signal

    from drake_gov.campaign.cluster import _mute_dask_on_interrupt, check_interrupt

    class Swallows:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)  # the handler runs here; its exception is ignored

    previous = _mute_dask_on_interrupt()
    assert previous is signal.default_int_handler
    try:
        check_interrupt()  # nothing pressed yet
        Swallows()  # collected at once: __del__ runs and swallows the KeyboardInterrupt
        with pytest.raises(KeyboardInterrupt):
            check_interrupt()
    finally:
        signal.signal(signal.SIGINT, previous)
