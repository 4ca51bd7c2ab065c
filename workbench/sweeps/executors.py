"""Where cases run: in this process, in a recycled process pool, or on a Dask cluster.

Every executor yields raw case records (`results.run_case` dicts) in completion order; the
engine puts them back in declared order. Workers are recycled after `max_tasks_per_child`
cases because Drake's Python systems are never freed when a Diagram is rebuilt (drake issue
22515), so a long-lived worker's memory grows with every case.

Why a hand-rolled pool rather than `concurrent.futures.ProcessPoolExecutor`: on Python 3.11
its `max_tasks_per_child` deadlocks once a worker retires with work still queued (cpython
gh-115634, fixed only in later versions), and a worker that segfaults breaks the whole pool.
Here each worker holds one case at a time over a pipe; a retired worker is replaced, and a
dead one costs only its own case, recorded as "error". Dask workers recycle the same way
through a child process per worker (see `_child.py`).

Processes start with "spawn" (or "forkserver"), never "fork": forking a process that has
imported pydrake and started threads can deadlock the child.
"""

from __future__ import annotations

import asyncio
import logging
import multiprocessing as mp
import os
import signal
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable, Iterator
from multiprocessing.connection import wait

from workbench.errors import WorkbenchInputError, bad_value
from workbench.sweeps._child import close_children, run_in_child
from workbench.sweeps.allocator import for_workers
from workbench.sweeps.results import died_record, run_case
from workbench.sweeps.space import Case

START_METHODS = ("spawn", "forkserver")

# Seconds a scheduler address gets to answer before the sweep fails (Dask's own default is
# 30 s, spent retrying a refused port; a user who mistyped the port should hear sooner).
DASK_CONNECT_TIMEOUT_S = 5.0

# Seconds a Dask sweep waits with no worker in the cluster before it records the pending
# cases as failed; `workbench ... --dask-timeout S` sets it for a run.
DASK_WORKER_TIMEOUT_S = 60.0


class SerialExecutor:
    """Runs every case in this process, one after another (debugging, tiny sweeps)."""

    name = "serial"

    def run(self, fn: Callable, cases: list[Case]) -> Iterator[dict]:
        for case in cases:
            yield run_case(fn, case.index, case.params)


class ProcessExecutor:
    """A pool of `workers` processes, each retired after `max_tasks_per_child` cases.

    Args:
        workers: number of processes (default os.cpu_count()).
        max_tasks_per_child: cases a process runs before it is replaced; None = never.
        start_method: "spawn" (default, portable) or "forkserver".
    """

    name = "process"

    def __init__(
        self,
        workers: int | None = None,
        max_tasks_per_child: int | None = 20,
        start_method: str = "spawn",
    ):
        self.workers = workers or os.cpu_count() or 1
        self.max_tasks_per_child = max_tasks_per_child
        self.start_method = start_method

    def run(self, fn: Callable, cases: list[Case]) -> Iterator[dict]:
        ctx = mp.get_context(self.start_method)
        pending = deque(cases)
        slots: list[_Slot] = []
        try:
            while pending or slots:
                while pending and len(slots) < self.workers:
                    slot = _Slot.start(ctx, fn, self.max_tasks_per_child)
                    slot.give(pending.popleft())
                    slots.append(slot)
                ready = set(wait([s.conn for s in slots] + [s.process.sentinel for s in slots]))
                for slot in list(slots):
                    if slot.conn in ready or slot.process.sentinel in ready:
                        raw = slot.receive()
                        yield raw
                        if slot.retired or not pending:
                            slot.stop()
                            slots.remove(slot)
                        else:
                            slot.give(pending.popleft())
        finally:
            for slot in slots:
                slot.kill()


class _Slot:
    """One worker process and the case it is running."""

    def __init__(self, process, conn, max_tasks: int | None):
        self.process, self.conn, self.max_tasks = process, conn, max_tasks
        self.case: Case | None = None
        self.done = 0
        self.retired = False

    @classmethod
    def start(cls, ctx, fn: Callable, max_tasks: int | None) -> _Slot:
        parent, child = ctx.Pipe()
        process = ctx.Process(target=_worker_main, args=(fn, child, max_tasks), daemon=True)
        with for_workers():  # the allocator a Drake step wants (see `allocator`)
            process.start()
        child.close()
        return cls(process, parent, max_tasks)

    def give(self, case: Case) -> None:
        self.case = case
        self.conn.send((case.index, case.params))

    def receive(self) -> dict:
        try:
            raw = self.conn.recv()
        except (EOFError, OSError):
            self.process.join(timeout=5)
            code = self.process.exitcode
            self.retired = True
            return died_record(self.case.index, f"worker process died (exit code {code})")
        self.done += 1
        self.retired = self.max_tasks is not None and self.done >= self.max_tasks
        return raw

    def stop(self) -> None:
        if not self.retired:
            try:
                self.conn.send(None)
            except OSError:
                pass
        self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.kill()
        self.conn.close()

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=5)
        self.conn.close()


def _worker_main(fn: Callable, conn, max_tasks: int | None) -> None:
    """Worker loop: (index, params) in, record out; exits after `max_tasks` cases.

    Ctrl+C reaches the whole process group; the parent decides (it kills its workers), so a
    worker ignores it rather than print a traceback. A parent that is gone ends the loop
    quietly.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    done = 0
    while max_tasks is None or done < max_tasks:
        try:
            msg = conn.recv()
            if msg is None:
                return
            index, params = msg
            conn.send(run_case(fn, index, params))
        except (EOFError, OSError):  # the parent went away (BrokenPipeError is an OSError)
            return
        done += 1
    conn.close()


class DaskExecutor:
    """Runs cases on Dask distributed: a LocalCluster ("local:N") or a scheduler address.

    "local:N" starts a LocalCluster of N single-thread workers in this process and closes it
    afterwards: the cases run in child processes anyway (below), so worker *processes* would
    only add Dask's own housekeeping (nanny, heartbeats, profiler) competing for the cores —
    measured on 2 cores, 6 hydroelastic cases: 1.32× the process pool's wall time with worker
    processes, 1.06× with worker threads.
    "tcp://HOST:PORT" joins a running scheduler; its workers must be able to import the
    case function's module (install the workbench on them). An address where no scheduler
    answers within `connect_timeout` seconds raises WorkbenchInputError.

    Recycling: each Dask task hands its case to a child process the worker keeps
    (`_child.run_in_child`); a child exits after `max_tasks_per_child` cases and the next
    task starts a fresh one, so the long-lived Dask worker never accumulates Drake systems.
    Record `pid`s are the children's.
    """

    name = "dask"

    def __init__(
        self,
        address: str,
        max_tasks_per_child: int | None = 20,
        connect_timeout: float = DASK_CONNECT_TIMEOUT_S,
        worker_timeout: float | None = None,
    ):
        self.address = address
        self.max_tasks_per_child = max_tasks_per_child
        self.connect_timeout = connect_timeout
        self.worker_timeout = DASK_WORKER_TIMEOUT_S if worker_timeout is None else worker_timeout

    def run(self, fn: Callable, cases: list[Case]) -> Iterator[dict]:
        from distributed import Client, LocalCluster

        cluster = None
        if self.address.startswith("local:"):
            cluster = LocalCluster(
                n_workers=int(self.address.split(":", 1)[1]),
                threads_per_worker=1,
                processes=False,
                dashboard_address=None,
                silence_logs=logging.CRITICAL,
            )
            client = Client(cluster)
        else:
            check_scheduler(self.address, self.connect_timeout)
            try:
                client = Client(self.address, timeout=self.connect_timeout)
            except (TimeoutError, OSError) as exc:  # it went away since the probe
                raise _unreachable(self.address, self.connect_timeout) from exc
        prefix = f"workbench-sweep-{uuid.uuid4().hex[:12]}"
        try:
            by_key = {}
            futures = []
            for case in cases:
                fut = client.submit(
                    run_in_child,
                    fn,
                    case.index,
                    case.params,
                    self.max_tasks_per_child,
                    key=f"{prefix}-{case.index}",
                    pure=False,
                )
                by_key[fut.key] = case
                futures.append(fut)
            yield from self._gather(client, futures, by_key)
        finally:
            try:
                client.run(close_children)
            except Exception:  # noqa: BLE001 — cleanup must not hide the real error
                pass
            client.close()
            if cluster is not None:
                cluster.close()

    def _gather(self, client, futures: list, by_key: dict) -> Iterator[dict]:
        """Records as the futures finish; when the cluster has had no worker for
        `worker_timeout` seconds, the cases still pending are recorded as failed (Dask itself
        would wait for ever for a worker to join)."""
        from distributed import TimeoutError as DaskTimeoutError
        from distributed import wait as dask_wait

        pending, lost_since = set(futures), None
        while pending:
            try:
                done, pending = dask_wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
            except DaskTimeoutError:
                done = set()
            for fut in done:
                case = by_key[fut.key]
                try:
                    raw = fut.result()
                except Exception as exc:  # noqa: BLE001 — e.g. KilledWorker: lose one case only
                    raw = died_record(case.index, f"{type(exc).__name__}: {exc}".splitlines()[0])
                fut.release()
                yield raw
            if done or not pending:
                continue
            if client.scheduler_info().get("workers"):
                lost_since = None
                continue
            lost_since = lost_since or time.monotonic()
            if time.monotonic() - lost_since >= self.worker_timeout:
                message = (
                    f"no Dask worker for {self.worker_timeout:g} s (the cluster lost them all; "
                    "--dask-timeout sets the wait)"
                )
                for fut in sorted(pending, key=lambda f: by_key[f.key].index):
                    fut.cancel()
                    yield died_record(by_key[fut.key].index, message)
                return


def check_scheduler(address: str, timeout: float = DASK_CONNECT_TIMEOUT_S) -> dict:
    """The identity of the Dask scheduler at `address`; WorkbenchInputError if none answers.

    `Client(address, timeout=...)` alone is not enough: its timeout bounds only the TCP
    connect, and a port where something listens but never speaks Dask's handshake (another
    service, a half-started scheduler) makes it wait forever (distributed 2026.11,
    `comm.core.connect` reads the handshake with no deadline). So ask the scheduler for its
    identity under our own deadline, on a private event loop in a helper thread (the
    caller may already run an event loop, e.g. in Jupyter).
    """
    from distributed.core import rpc
    from distributed.security import Security

    connection_args = Security().get_connection_args("client")  # tls:// from dask config

    async def identity() -> dict:
        async with rpc(address, timeout=timeout, connection_args=connection_args) as r:
            return await r.identity()

    outcome: dict = {}

    def probe() -> None:
        try:
            outcome["identity"] = asyncio.run(asyncio.wait_for(identity(), timeout))
        except BaseException as exc:  # noqa: BLE001 — reported below, in the caller's thread
            outcome["error"] = exc

    thread = threading.Thread(target=probe, name="dask-scheduler-probe", daemon=True)
    thread.start()
    thread.join(timeout + 2.0)  # wait_for ends the probe at `timeout`; margin for teardown
    info = outcome.get("identity")
    if not isinstance(info, dict):
        raise _unreachable(address, timeout) from outcome.get("error")
    if info.get("type") in ("Worker", "Nanny"):  # a worker's own port, not its scheduler's
        raise bad_value(
            "dask", address, f"a Dask scheduler's address; a Dask {info['type']} answered there"
        )
    return info


def _unreachable(address: str, timeout: float) -> WorkbenchInputError:
    return bad_value(
        "dask",
        address,
        f"no Dask scheduler answered at this address (waited up to {timeout:g} s) — start one "
        "(`dask scheduler`, then `dask worker ADDRESS` on each machine), check the host and "
        "port, or use 'local:N'",
    )
