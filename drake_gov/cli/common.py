"""What every ``drake-gov`` command shares: name tables, argument types, errors,
exit codes, output checks and the progress bar. Imports no Drake, so that
--help and argument errors answer at once."""

from __future__ import annotations

import argparse
import os
import sys
import time

from drake_gov._log import counted

# These modules import no Drake: --help and argument errors answer before it loads.
from drake_gov.names import FIGURES
from drake_gov.robots import registry
from drake_gov.scenarios import SCENARIOS as SCENARIO_DESCRIPTIONS

SCENARIO_NAMES = tuple(SCENARIO_DESCRIPTIONS)
FIGURE_NAMES = FIGURES


def robot_names() -> tuple:
    """The registered robot kinds' names (``--robot`` choices)."""
    return tuple(kind.name for kind in registry.robot_kinds())


def prediction_names() -> tuple:
    """Every registered kind's prediction names (``--prediction`` choices)."""
    return registry.prediction_names()


class CliError(Exception):
    """A user-facing error: printed without a traceback."""


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def order_argument(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def scenario_argument(text: str) -> str:
    """A built-in name (a scenario or a team), a path to a scenario file or a world source's NAME:ARG
    (checked when loaded)."""
    from drake_gov.names import TEAMS  # no Drake
    from drake_gov.scenarios.sources import parse_source  # no Drake: the registry of world sources

    if text in SCENARIO_NAMES or text in TEAMS or text.lower().endswith((".yaml", ".yml")) or os.path.exists(text):
        return text
    try:
        if parse_source(text) is not None:
            return text
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    raise argparse.ArgumentTypeError(
        f"expected a built-in scenario ({', '.join(SCENARIO_NAMES)}), a .yaml scenario file or NAME:ARG of a "
        f"world source (random:7, barn_like:3), got {text!r}")


def check_writable(path: str | None, option: str, suffixes: tuple[str, ...] | None = None,
                   also: tuple[str, ...] = ()) -> None:
    """Fails before any simulation when an output file (or one of ``also`` beside it, a
    journal) cannot be written: by trying to."""
    if path is None:
        return
    if suffixes is not None and not path.lower().endswith(suffixes):
        raise CliError(f"{option} {path}: expected a file name ending in {' or '.join(suffixes)}")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise CliError(f"{option} {path}: folder {folder} does not exist")
    if os.path.isdir(path):
        raise CliError(f"{option} {path}: is a folder, expected a file")
    for probe in (path, *also):
        _probe_write(probe, option, path)


def _probe_write(probe: str, option: str, path: str) -> None:
    """Opens ``probe`` for writing (appending, so an existing file is unchanged; a new one is
    created and removed): os.access says yes to root for /proc and /sys, where writes fail."""
    existed = os.path.exists(probe)
    try:
        with open(probe, "ab"):
            pass
        if not existed:
            os.remove(probe)
    except OSError as error:
        raise CliError(f"{option} {path}: not writable ({error.strerror})") from None


def check_writable_folder(path: str | None, option: str) -> None:
    """Fails before any work when a folder of outputs cannot be made or written into."""
    if path is None:
        return
    if os.path.exists(path) and not os.path.isdir(path):
        raise CliError(f"{option} {path}: is a file; expected a folder")
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise CliError(f"{option} {path}: folder {parent} does not exist")
    made = not os.path.exists(path)
    try:
        if made:
            os.mkdir(path)
        _probe_write(os.path.join(path, ".drake-gov-write-check"), option, path)
    except OSError as error:
        raise CliError(f"{option} {path}: not writable ({error.strerror})") from None
    finally:
        if made and os.path.isdir(path):
            os.rmdir(path)


#: Exit codes of ``drake-gov run`` and ``table``: reached, not reached, user
#: error (argparse's too), collision (a safety failure, never hidden behind "not reached"),
#: the simulation could not go on, and struck at rest (a moving obstacle drove into the robot
#: after it had stopped: what the sliced safety level allows, reported apart from a collision).
EXIT_NOT_REACHED, EXIT_USER_ERROR, EXIT_COLLISION, EXIT_SIMULATION_FAILED, EXIT_STRUCK_AT_REST = 1, 2, 3, 4, 5


def exit_code(results) -> int:
    if any(r.collision for r in results):
        return EXIT_COLLISION
    if any(r.moving is not None and r.moving["struck_at_rest"] for r in results):
        return EXIT_STRUCK_AT_REST
    if any(r.sensing is not None and r.sensing.get("planner_failed") for r in results):
        return EXIT_SIMULATION_FAILED  # the run could not go on: its planner failed
    return 0 if all(r.reached for r in results) else EXIT_NOT_REACHED


def format_summary(result, label: str) -> str:
    s = result.summary()
    travel = f"travel time {s['travel_time']:.2f} s" if s["reached"] else \
        f"did NOT reach the goal within {s['sim_time']:.1f} s"
    if result.collision and s["collision_time"] is None and result.moving is not None:
        first = next(c for c in result.moving["contacts"] if not c["at_rest"])
        travel = (f"COLLISION with {first['obstacle']} at t = {first['time_s']:.2f} s, the robot at "
                  f"{first['speed_m_s']:.2f} m/s; " + travel)
    elif result.collision:
        where = ", ".join(f"{v:.3f}" for v in s["collision_position"]) if s["collision_position"] else "?"
        when = f"{s['collision_time']:.2f}" if s["collision_time"] is not None else "?"
        travel = f"COLLISION at t = {when} s at [{where}]; " + travel
    return (f"{label}: {travel}, min clearance {s['min_clearance']:.3f} m, "
            f"max speed {s['max_speed']:.3f} m/s, wall time {s['wall_time_s']:.2f} s, "
            f"real-time factor {s['realtime_factor']:.0f}x")


def print_warnings(frame, stream=None) -> None:
    """Each distinct warning of a campaign's rows once, with how many runs gave it (stderr)."""
    counts: dict = {}
    for text in frame["warnings"]:
        for warning in filter(None, str(text).split("; ")):
            counts[warning] = counts.get(warning, 0) + 1
    for warning, count in counts.items():
        print(f"warning ({counted(count, 'run')}): {warning}", file=stream if stream is not None else sys.stderr)


class Progress:
    """A one-line progress bar on a terminal (stderr); silent otherwise."""

    def __init__(self, total: int, stream=None):
        self.total, self.done, self.failed, self.start = total, 0, 0, time.perf_counter()
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = hasattr(self.stream, "isatty") and self.stream.isatty()

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        remaining = elapsed / self.done * (self.total - self.done) if self.done else float("nan")
        failed = f", {self.failed} failed" if self.failed else ""
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        eta = f"{remaining:.0f}s" if remaining == remaining else "?"
        return (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} runs{failed}, "
                f"{elapsed:.0f}s elapsed, ~{eta} remaining")

    def step(self) -> None:
        self.done += 1
        if self.enabled:
            end = "\n" if self.done == self.total else ""
            self.stream.write("\r" + self.line() + end)
            self.stream.flush()


