"""The examples are what users copy from: they must keep running."""

import pathlib
import subprocess
import sys

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script):
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip()


def test_examples_reach_their_goals():
    root = pathlib.Path(__file__).parent.parent / "examples"
    out = subprocess.run([sys.executable, str(root / "custom_world.py")], capture_output=True, text=True,
                         timeout=300)
    lines = [line for line in out.stdout.splitlines() if "reached=" in line]
    assert len(lines) == 2 and all("reached=True" in line for line in lines)
