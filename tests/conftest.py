import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

import pytest


def pytest_addoption(parser):
    parser.addoption("--timing", action="store_true",
                     help="run the tests that assert a timing ratio (they need an idle machine)")
    parser.addoption("--slow", action="store_true",
                     help="also run the slow remainders of the large property sweeps (each sweep's first "
                          "part always runs)")


def pytest_collection_modifyitems(config, items):
    # The browser group runs on one worker, one page at a time (tests/test_playback.py): it starts
    # first, so that the other worker takes the rest meanwhile and neither waits for it at the end.
    items.sort(key=lambda item: 0 if item.get_closest_marker("xdist_group") is not None else 1)
    skips = {}
    if not config.getoption("--timing"):
        skips["timing"] = pytest.mark.skip(reason="asserts a timing ratio: run with --timing on an idle machine "
                                                  "(benchmarks/bench_build.py measures the same)")
    if not config.getoption("--slow"):
        skips["slow"] = pytest.mark.skip(reason="the slow remainder of a property sweep: run with --slow")
    for item in items:
        for marker, skip in skips.items():
            if marker in item.keywords:
                item.add_marker(skip)
