"""The Dask side of a campaign: local workers (one thread each, quiet event loops, forked by a
fork server that ignores Ctrl-C), a scheduler given by address, and Dask's logs muted on Ctrl-C."""

from __future__ import annotations

import logging
import os
import signal
import socket
import threading
from multiprocessing import forkserver
from urllib.parse import urlsplit

from drake_gov._validation import InputError

#: Worker processes restart after this long (staggered): Drake 1.51 leaks about
#: 0.5 MB per simulate() (Python LeafSystems are never freed), so a worker that
#: ran thousands of them holds gigabytes. Dask moves their tasks first.
WORKER_LIFETIME = "20 minutes"
#: Dask settings for the local workers: a Python task holds the GIL, and every
#: wake-up of the worker's event loop (the 20 ms tick, the 0.5 s system monitor,
#: the 100 ms memory monitor, the 10 ms statistical profiler) takes it from the
#: run. Relaxed, 200 runs on 2 workers went from 1.73-1.79x to 1.80-1.82x of a
#: serial loop (multiprocessing.Pool without Dask: 1.97x; benchmarks/bench_campaign.py).
QUIET_WORKERS = {"distributed.admin.tick.interval": "1s",
                 "distributed.admin.system-monitor.interval": "10s",
                 "distributed.worker.memory.monitor-interval": "1s",
                 "distributed.worker.profile.enabled": False}
#: Seconds to wait for a scheduler that was given by address.
CONNECT_TIMEOUT = 10


def connect(scheduler: str):
    """A dask.distributed Client of a running scheduler, or a clear error."""
    from distributed import Client  # the campaign extra: loaded where used

    _probe(scheduler)
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as error:
        raise InputError(f"cannot reach the Dask scheduler at {scheduler!r}: {error}") from None


def _probe(scheduler: str) -> None:
    """Fails at once for a tcp:// address that refuses connections: Dask's Client would retry
    it for CONNECT_TIMEOUT seconds. Any other address (or one that accepts) is left to Dask."""
    try:
        parts = urlsplit(scheduler)
        host, port = parts.hostname, parts.port
    except ValueError:
        return
    if parts.scheme != "tcp" or host is None or port is None:
        return
    try:
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT).close()
    except ConnectionRefusedError as error:
        raise InputError(f"cannot reach the Dask scheduler at {scheduler!r}: {error}") from None
    except OSError:
        return  # unreachable or slow: Dask's own timeout and message


def local_client(workers: int | None = None):
    """A LocalCluster of worker processes, one thread each (Python systems hold the GIL)."""
    import dask  # the campaign extra: loaded where used
    from distributed import Client, LocalCluster  # the campaign extra: loaded where used

    count = workers or os.cpu_count() or 1
    # No dashboard, and its HTTP server on a free port: no collision with another cluster.
    # QUIET_WORKERS: fewer wake-ups of each worker's event loop, which competes
    # with the run for the GIL (the workers inherit this configuration).
    # Ctrl-C reaches the whole process group: a worker still importing would print its
    # traceback. The workers are forked by multiprocessing's fork server, started here with
    # SIGINT ignored (a few tens of ms): it restores that disposition in every worker it forks
    # (now and when one restarts), so Ctrl-C stops only this process, which closes them.
    # A Ctrl-C while the cluster starts is held until it has (a cluster interrupted half-built
    # cannot be closed, and Dask's exit hook then prints its traceback), then closes it.
    _start_fork_server()
    pressed = []
    previous = signal.signal(signal.SIGINT, lambda *_: pressed.append(True)) if _main_thread() else None
    try:
        with dask.config.set({**QUIET_WORKERS, "distributed.worker.multiprocessing-method": "forkserver"}):
            cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=True, dashboard_address=":0",
                                   scheduler_kwargs={"dashboard": False},
                                   lifetime=WORKER_LIFETIME, lifetime_stagger="2 minutes", lifetime_restart=True,
                                   host="127.0.0.1")
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    if pressed:
        _mute_dask_logs()
        cluster.close()
        raise KeyboardInterrupt
    client = Client(cluster)
    client.register_plugin(_quiet_worker_logs())
    return client, cluster


def _quiet_worker_logs():
    """A worker plugin (made here: distributed is the optional extra)."""
    from distributed import WorkerPlugin  # the campaign extra: loaded where used

    class QuietWorkerLogs(WorkerPlugin):
        """Ctrl-C reaches the local workers too (one process group): their warnings about
        cancelled tasks would bury the one line that says what is saved. Errors still show."""

        name = "drake-gov-quiet-logs"

        def setup(self, worker):
            import logging  # (this class is pickled by value and runs in the worker)

            # A run's warnings are in its row: the command prints each distinct one once, after
            # its progress bar (a worker printing them would break the bar, once per run).
            logging.getLogger("drake_gov").setLevel(logging.ERROR)

            logging.getLogger("distributed").setLevel(logging.ERROR)
            # A heartbeat that finds the scheduler gone: the cluster is closing (Ctrl-C), and the
            # client says so itself; the worker's traceback would bury that one line.
            logging.getLogger("distributed.worker").addFilter(
                lambda record: not record.getMessage().startswith("Failed to communicate with scheduler"))

    return QuietWorkerLogs()


def _mute_dask_logs() -> None:
    """Closing a cluster mid-task makes Dask log warnings (and, from its event loop, errors of
    its own cancellation): the user pressed Ctrl-C and is told what was saved instead."""
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _start_fork_server() -> None:
    """Starts multiprocessing's fork server with SIGINT ignored (see local_client)."""
    if not _main_thread():
        forkserver.ensure_running()
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        forkserver.ensure_running()
    finally:
        signal.signal(signal.SIGINT, previous)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


#: Set by _mute_dask_on_interrupt's handler: Ctrl-C was pressed (check_interrupt).
_INTERRUPTED = threading.Event()


def _mute_dask_on_interrupt():
    """Mutes Dask's logs in the SIGINT handler itself, before the KeyboardInterrupt reaches Dask's
    waiting code, whose cancellation logs from the event loop's thread at once (after the
    ``except`` would be too late). Returns the previous handler, or None (not the main thread,
    or a handler of the caller's own). The handler also records the interrupt: where Python
    swallows the KeyboardInterrupt (raised inside a weakref callback or a ``__del__`` while the
    cluster starts, "Exception ignored in ..."), ``check_interrupt`` raises it again."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        return None
    _INTERRUPTED.clear()

    def interrupted(signum, frame):
        _INTERRUPTED.set()
        _mute_dask_logs()
        raise KeyboardInterrupt

    return signal.signal(signal.SIGINT, interrupted)



def check_interrupt() -> None:
    """Raises KeyboardInterrupt if Ctrl-C was pressed since the handler was installed, even if the
    exception it raised was swallowed where it landed."""
    if _INTERRUPTED.is_set():
        raise KeyboardInterrupt
