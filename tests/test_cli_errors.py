"""Bad command lines give one line and the documented exit code; a bug shows its traceback."""


import pytest
from cli_run import cli


def _cli(*args, timeout=120):
    return cli(*args)  # in this process (tests/cli_run.py: what a shell would see)


CLI_CASES = [
    ("a continuous gain that needs too many steps", ["run", "cluttered", "--governor-gain", "1e9"],
     2, ["--governor-gain 1e+09", "sampled-data governor"]),
    ("a chain prediction with --robot unicycle", ["run", "office", "--robot", "unicycle", "--prediction",
                                                   "lyapunov"], 2,
     ["--robot: prediction 'lyapunov' is not one of the unicycle robot's"]),
    ("an order for the unicycle", ["run", "office", "--robot", "unicycle", "--order", "2"], 2,
     ["order does not apply to the unicycle robot"]),
    ("an order above the bound", ["run", "cluttered", "--order", "50"], 2, ["order must be at most 12"]),
    ("a report on a file that is not a campaign's", ["report", "README.md"], 2, ["not a Parquet file"]),
]


@pytest.mark.timeout(120)
@pytest.mark.parametrize("args, code, parts", [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES])
def test_cli_errors_are_one_line(args, code, parts):
    result = _cli(*args)
    assert result.returncode == code, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    for part in parts:
        assert part in lines[0], (part, lines[0])


@pytest.mark.timeout(120)
def test_report_out_an_existing_file(tmp_path):
    pytest.importorskip("pandas")
    import pandas as pd

    from drake_gov.campaign.run import COLUMNS, write_parquet

    results = tmp_path / "r.parquet"
    write_parquet(pd.DataFrame(columns=list(COLUMNS)), results, "x")
    existing = tmp_path / "report.txt"
    existing.write_text("")
    result = _cli("report", str(results), "--out", str(existing))
    assert result.returncode == 2 and "is a file; expected a folder" in result.stderr
    other = tmp_path / "other.parquet"
    pd.DataFrame({"a": [1]}).to_parquet(other)
    result = _cli("report", str(other))
    assert result.returncode == 2 and "not a campaign's results file" in result.stderr


def test_a_bug_shows_its_traceback_and_a_user_error_one_line(monkeypatch, capsys):
    """The CLI prints InputError (bad input) as one line and lets any other exception,
    an internal bug, propagate with its traceback."""
    from drake_gov import cli
    from drake_gov._validation import EntryError
    from drake_gov.cli import commands

    def broken(args):
        raise ValueError("a bug deep inside")

    monkeypatch.setattr(commands, "cmd_list", broken)
    with pytest.raises(ValueError, match="a bug deep inside"):
        cli.main(["list"])

    def refused(args):
        raise EntryError("governor_gain", "must be a finite number > 0, got -1")

    monkeypatch.setattr(commands, "cmd_list", refused)
    assert cli.main(["list"]) == cli.EXIT_USER_ERROR
    assert capsys.readouterr().err.strip() == "drake-gov: error: governor_gain must be a finite number > 0, got -1"


@pytest.mark.timeout(300)
def test_html_alone_prints_no_server_address(tmp_path):
    out = tmp_path / "run.html"
    result = _cli("run", "cluttered", "--order", "1", "--t-final", "2", "--html", str(out))
    assert result.returncode == 1, result.stderr  # not reached in 2 s
    assert "http" not in result.stdout + result.stderr and out.stat().st_size > 10_000
