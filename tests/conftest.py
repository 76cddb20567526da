import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

import pytest


def pytest_addoption(parser):
    parser.addoption("--timing", action="store_true",
                     help="run the tests that assert a timing ratio (they need an idle machine)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--timing"):
        return
    skip = pytest.mark.skip(reason="asserts a timing ratio: run with --timing on an idle machine "
                                   "(benchmarks/bench_build.py measures the same)")
    for item in items:
        if "timing" in item.keywords:
            item.add_marker(skip)
