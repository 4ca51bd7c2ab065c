"""Run cases in a recyclable child process of a Dask worker.

A Dask worker process lives for the whole sweep, and Drake never frees the Python systems
of a rebuilt Diagram (drake issue 22515). Restarting Dask workers from inside (graceful
close with restart) proved unreliable: tasks queued on a closing worker count as "died
there" and end as KilledWorker. So a Dask task instead hands its case to a plain child
process that the worker keeps (`ChildProcess`); the child exits after `max_tasks` cases and
the next task starts a fresh one. The child is a `subprocess.Popen` of this Python, talking
over two inherited pipes, because Dask worker processes are daemonic and multiprocessing
forbids daemonic processes to have children; a new interpreter also never inherits
pydrake's threads (no fork).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import threading
from collections.abc import Callable
from multiprocessing.connection import Connection

from workbench.sweeps.allocator import worker_environment
from workbench.sweeps.results import died_record, run_case

# Bootstrap run by `python -c`: read sys.path first (plain list), then import the loop.
_BOOTSTRAP = (
    "import sys, pickle\n"
    "from multiprocessing.connection import Connection\n"
    "r = Connection(int(sys.argv[1]), writable=False)\n"
    "w = Connection(int(sys.argv[2]), readable=False)\n"
    "sys.path[:] = pickle.loads(r.recv_bytes())\n"
    "from workbench.sweeps._child import child_main\n"
    "child_main(r, w)\n"
)


def child_main(r: Connection, w: Connection) -> None:
    """Child loop: receive (fn, max_tasks), then (index, params) → record, until done."""
    fn, max_tasks = r.recv()
    done = 0
    while max_tasks is None or done < max_tasks:
        try:
            msg = r.recv()
        except EOFError:
            return
        if msg is None:
            return
        index, params = msg
        w.send(run_case(fn, index, params))
        done += 1


class ChildProcess:
    """A Python subprocess that runs up to `max_tasks` cases of `fn`, one at a time."""

    def __init__(self, fn: Callable, max_tasks: int | None):
        down_r, down_w = os.pipe()
        up_r, up_w = os.pipe()
        self.process = subprocess.Popen(
            [sys.executable, "-c", _BOOTSTRAP, str(down_r), str(up_w)],
            pass_fds=(down_r, up_w),
            stdin=subprocess.DEVNULL,
            env={**os.environ, **worker_environment()},
        )
        os.close(down_r)
        os.close(up_w)
        self._send = Connection(down_w, readable=False)
        self._recv = Connection(up_r, writable=False)
        self._send.send_bytes(pickle.dumps(list(sys.path)))
        self._send.send((fn, max_tasks))
        self.max_tasks, self.done = max_tasks, 0

    @property
    def retired(self) -> bool:
        return self.max_tasks is not None and self.done >= self.max_tasks

    def run(self, index: int, params: dict) -> dict:
        try:
            self._send.send((index, params))
            raw = self._recv.recv()
        except (EOFError, OSError):
            self.done = self.max_tasks or 1  # never reuse a dead child
            code = self.process.wait(timeout=10)
            return died_record(index, f"case process died (exit code {code})")
        self.done += 1
        return raw

    def close(self) -> None:
        if self.process.poll() is None and not self.retired:
            try:
                self._send.send(None)
            except OSError:
                pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self._send.close()
        self._recv.close()


# Idle children of this (Dask worker) process, by case function and recycling bound.
_IDLE: dict[tuple, list[ChildProcess]] = {}
_LOCK = threading.Lock()


def run_in_child(fn: Callable, index: int, params: dict, max_tasks: int | None) -> dict:
    """The Dask task: run one case in a child process, reusing an idle one when possible."""
    key = (fn.__module__, fn.__qualname__, max_tasks)
    with _LOCK:
        idle = _IDLE.setdefault(key, [])
        child = idle.pop() if idle else None
    if child is None:
        child = ChildProcess(fn, max_tasks)
    raw = child.run(index, params)
    if child.retired:
        child.close()
    else:
        with _LOCK:
            _IDLE[key].append(child)
    return raw


def close_children() -> int:
    """Ends this process's idle children (run on every worker when a sweep ends)."""
    with _LOCK:
        children = [c for cs in _IDLE.values() for c in cs]
        _IDLE.clear()
    for child in children:
        child.close()
    return len(children)
