"""Running a sweep: a local process pool by default, or a Dask distributed cluster.

The coordinator (this process) plans the runs, skips those already recorded, hands the others
to an executor, and records each finished batch in ``results.duckdb`` in one transaction.
Workers never touch the DuckDB file; they return small tables.

Local executor: :class:`concurrent.futures.ProcessPoolExecutor` (``forkserver`` start method
with the pipeline preloaded, so a worker starts in milliseconds, not after seconds of imports;
``spawn`` where there is no fork server), not a Dask ``LocalCluster``. On one machine it
gives the same futures semantics with no scheduler process, no nannies, no TCP ports or
dashboard and no multi-second start-up. Its one weakness, a crashed worker breaking the whole
pool, is handled here: the pool is rebuilt, the lost runs retried one at a time, and a run
that kills its worker on its own is recorded as failed. Dask is used where it adds
something: several machines (``--scheduler``). Losing the Dask scheduler stops the sweep
(:class:`~uamsim.errors.ExecutorLost`) with the runs in flight left unrecorded, so that
running the same command again finishes them.

The sweep directory is owned and locked (uamsim.rundir): a second ``uamsim sweep`` into it
stops with a line naming the first (or waits, ``--wait``); ``uamsim query`` is never blocked.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import socket
import threading
import time
import uuid
from collections import deque
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor
from concurrent.futures import wait as cf_wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import get_all_start_methods, get_context
from multiprocessing.context import BaseContext
from pathlib import Path
from typing import Any

import pyarrow as pa
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from uamsim import rundir
from uamsim.errors import ExecutorLost, InputError
from uamsim.io import register, write_text
from uamsim.sweep.spec import RunSpec, Sweep
from uamsim.sweep.store import DB_NAME, ResultsStore, StoreBusy, arrow_type
from uamsim.sweep.worker import make_task, run_one

LOST = "lost"  # a run whose worker process died under it
SCHEDULER_LOST = "scheduler lost"  # a run whose Dask scheduler went away (not the run's fault)
#: what uamsim writes in a sweep directory (the store's write-ahead log is DuckDB's, and
#: uamsim's with the store: not checked as a file uamsim writes itself)
WRITES = (DB_NAME, "sweep.toml", "runs", "figures")
LAYOUT = (*WRITES, f"{DB_NAME}.wal")
#: seconds to wait at the start for results.duckdb held by another program
STORE_WAIT = 10.0
#: seconds the last commit waits for readers before giving up
FINAL_COMMIT_WAIT = 300.0


@dataclass
class SweepReport:
    """What a call of :func:`run_sweep` did."""

    total: int             # runs in the sweep
    skipped: int           # already recorded before this call
    done: int              # recorded as done by this call
    failed: int            # recorded as failed by this call
    wall_time: float       # s, from the first submission to the last commit
    coordinator_time: float  # s spent by the coordinator on submitting, collecting, recording
    executor: str

    @property
    def executed(self) -> int:
        return self.done + self.failed

    @property
    def runs_per_minute(self) -> float:
        return 60.0 * self.executed / self.wall_time if self.wall_time > 0 else float("nan")

    @property
    def overhead_per_run(self) -> float:
        """Coordinator seconds per executed run."""
        return self.coordinator_time / self.executed if self.executed else float("nan")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _worker_init(coordinator: int) -> None:
    """Local workers die with the coordinator and leave Ctrl-C to it.

    A watchdog thread ends the worker within half a second of the coordinator's death (a
    SIGKILLed coordinator cannot shut its pool down, and an idle worker would wait forever).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while _alive(coordinator):
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="uamsim-coordinator-watchdog", daemon=True).start()


def _local_run(task: dict[str, Any], coordinator: int) -> dict[str, Any]:
    if not _alive(coordinator):  # orphaned: nobody will read the result
        os._exit(1)
    return run_one(task)


def _mp_context() -> BaseContext:
    if "forkserver" in get_all_start_methods():
        ctx = get_context("forkserver")
        ctx.set_forkserver_preload(["uamsim.sweep._preload"])
        return ctx
    return get_context("spawn")


class LocalPool:
    """A pool of local worker processes."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._ex = self._new()

    def _new(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.workers, mp_context=_mp_context(),
                                   initializer=_worker_init, initargs=(os.getpid(),))

    def describe(self) -> str:
        return f"{self.workers} local worker process{'es' if self.workers > 1 else ''}"

    def slots(self) -> int:
        return self.workers

    def capacity(self) -> int:
        """Runs kept submitted: one queued behind the busy workers."""
        return self.workers + 1

    def submit(self, task: dict[str, Any]) -> Future:
        return self._ex.submit(_local_run, task, os.getpid())

    def wait(self, futures: list[Any], timeout: float) -> list[Any]:
        done, _ = cf_wait(futures, timeout=timeout, return_when=FIRST_COMPLETED)
        return list(done)

    def outcome(self, fut: Future) -> dict[str, Any] | str:
        exc = fut.exception()
        if isinstance(exc, BrokenProcessPool):
            return LOST
        if exc is not None:
            return {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
        return fut.result()

    def restart(self) -> None:
        """A new pool after the old one broke. The old pool's surviving workers are stopped
        and waited for first: one still running a lost run holds that run directory's lock,
        and the run's retry would be refused by it (the runs in flight are lost anyway)."""
        procs = self._workers()
        for proc in procs:
            proc.terminate()
        self._ex.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.join(timeout=30)
        self._ex = self._new()

    def _workers(self) -> list[Any]:
        """The pool's worker processes (the executor's own table: no public accessor)."""
        return list((getattr(self._ex, "_processes", None) or {}).values())

    def close(self, wait: bool = True) -> None:
        """Shut the pool down; without ``wait`` the runs in progress are abandoned."""
        if not wait:
            for proc in self._workers():
                proc.terminate()
        self._ex.shutdown(wait=wait, cancel_futures=True)


def dask_client_class() -> type:
    """``distributed.Client``; Dask is optional (the ``cluster`` extra): only this pool needs it."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler", None, "needs Dask, which is not installed: "
                         "pip install 'uamsim[cluster]'") from None
    return Client


def check_scheduler(address: str, timeout: float = 5.0) -> None:
    """Fail fast, with one line, on a Dask address that cannot be a running scheduler.

    A Dask ``Client`` retries an unknown host or a refused connection until its timeout;
    resolving the host and opening one TCP connection first answers in milliseconds.
    """
    dask_client_class()  # Dask missing: one line naming the extra
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port

    try:
        scheme, location = parse_address(address)
        host, port = parse_host_port(location, 8786)
    except (ValueError, TypeError) as exc:
        raise InputError("--scheduler", None, f"{address!r} is not a Dask address ({exc}); "
                         "write e.g. tcp://host:8786") from None
    if scheme not in ("tcp", "tls"):
        return  # inproc://, ucx://, ...: left to Dask
    try:
        socket.getaddrinfo(host, port)
    except socket.gaierror as exc:
        raise InputError("--scheduler", None, f"cannot resolve the host {host!r} of "
                         f"{address!r}: {exc.strerror}") from None
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise InputError("--scheduler", None, f"no Dask scheduler answers at {address}: "
                         f"{exc.strerror or exc}") from None


class _QuietWhenDisconnected(logging.Filter):
    """Drops Dask's log records once the client has lost its scheduler: its reconnection
    attempts log tracebacks, and the sweep says what happened in one line."""

    def __init__(self, pool: DaskPool) -> None:
        super().__init__()
        self.pool = pool

    def filter(self, record: logging.LogRecord) -> bool:
        client = getattr(self.pool, "client", None)
        return client is None or (client.status == "running" and not self.pool.is_lost)


class DaskPool:
    """The workers of a Dask distributed cluster, through a ``Client(address)``."""

    def __init__(self, address: str) -> None:
        Client = dask_client_class()
        check_scheduler(address)
        self.address = address
        self.is_lost = False
        self._quiet = _QuietWhenDisconnected(self)
        self._handlers = list(logging.getLogger("distributed").handlers)
        for handler in self._handlers:
            handler.addFilter(self._quiet)
        try:
            self.client = Client(address, timeout="15s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            self._unquiet()
            raise InputError("--scheduler", None, f"cannot reach the Dask scheduler at "
                             f"{address}: {exc}") from None
        self._slots = 0
        self._slots_at = 0.0

    def _unquiet(self) -> None:
        for handler in self._handlers:
            handler.removeFilter(self._quiet)

    def lost(self, cause: object = None) -> ExecutorLost:
        """The error for a lost scheduler (one line; Dask's own messages are dropped)."""
        self.is_lost = True
        why = f" ({type(cause).__name__})" if isinstance(cause, BaseException) else ""
        return ExecutorLost(f"lost the Dask scheduler at {self.address}{why}")

    def describe(self) -> str:
        try:
            n = len(self.client.scheduler_info().get("workers", {}))
        except (OSError, TimeoutError) as exc:  # CommClosedError is an OSError
            raise self.lost(exc) from None
        return f"Dask cluster {self.address} ({n} workers, {self.slots()} threads)"

    def slots(self) -> int:
        now = time.monotonic()
        if now - self._slots_at > 2.0 or self._slots == 0:
            if self.client.status != "running":
                raise self.lost()
            try:
                self._slots = sum(self.client.nthreads().values())
            except (OSError, TimeoutError) as exc:
                raise self.lost(exc) from None
            self._slots_at = now
        return self._slots

    def capacity(self) -> int:
        """Runs kept submitted: twice the threads, to hide the network round trip."""
        return 2 * self.slots()

    def wait_for_workers(self, console: Console) -> None:
        if self.slots() == 0:
            console.print(f"waiting for workers to join {self.address} ...")
            self.client.wait_for_workers(1)
            self._slots_at = 0.0

    def submit(self, task: dict[str, Any]) -> Any:
        if self.client.status != "running":
            raise self.lost()
        key = f"uamsim-run-{task['run_hash']}-{uuid.uuid4().hex[:8]}"
        return self.client.submit(run_one, task, key=key, pure=False)

    def wait(self, futures: list[Any], timeout: float) -> list[Any]:
        done = [f for f in futures if f.done()]
        if not done:
            time.sleep(min(timeout, 0.05))
            done = [f for f in futures if f.done()]
        return done

    def outcome(self, fut: Any) -> dict[str, Any] | str:
        if fut.status == "finished":
            return fut.result()
        if fut.status == "cancelled":  # uamsim cancels nothing: the scheduler went away
            return SCHEDULER_LOST
        try:
            exc = fut.exception()
        except BaseException as err:
            exc = err
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}

    def restart(self) -> None:  # a lost Dask worker is Dask's to handle (KilledWorker)
        pass

    def close(self, wait: bool = True) -> None:
        with contextlib.suppress(OSError, TimeoutError):  # already disconnected
            self.client.close(timeout=5 if wait else 2)
        self._unquiet()


def eta(elapsed: float, finished: int, remaining: int) -> str:
    """Time left at the mean rate so far (h:mm:ss); ``-:--:--`` before the first result."""
    if remaining <= 0:
        return "0:00:00"
    if finished <= 0 or elapsed <= 0:
        return "-:--:--"
    left = int(round(elapsed / finished * remaining))
    return f"{left // 3600}:{left % 3600 // 60:02d}:{left % 60:02d}"


def _progress(console: Console) -> Progress:
    # the ETA is the sweep's own (results collected so far, not only committed ones):
    # rich's TimeRemainingColumn needs progress within its last 30 s and shows -:--:--
    # between commits of long runs
    return Progress(
        TextColumn("[bold]sweep"), BarColumn(), MofNCompleteColumn(),
        TextColumn("[green]done {task.fields[done]}[/] · [red]failed {task.fields[failed]}[/]"
                   " · running {task.fields[running]}"),
        TimeElapsedColumn(), TextColumn("ETA {task.fields[eta]}"),
        console=console, transient=False)


def _legacy_sweep(folder: Path) -> bool:
    """A sweep directory written before ownership markers."""
    return (folder / DB_NAME).is_file() and (folder / "sweep.toml").is_file()


def run_sweep(sweep: Sweep, out_dir: Path, *, workers: int | None = None,
              scheduler: str | None = None, console: Console | None = None,
              retry_failed: bool = False, commit_interval: float | None = None,
              force: bool = False, wait: bool = False) -> SweepReport:
    """Run every run of ``sweep`` not yet recorded in ``out_dir``; returns what it did.

    Finished runs are committed in batches every ``commit_interval`` seconds; by default the
    interval adapts to 40 x the last commit's duration (0.25 s .. 5 s), which keeps the
    coordinator's share of the time small whatever the size of the store. ``force``: use a
    non-empty folder uamsim did not make; ``wait``: wait for another sweep writing it.
    """
    console = console or Console(quiet=True)
    out_dir = Path(out_dir)
    if workers is not None and workers < 1:
        raise InputError("--workers", None, "must be >= 1")
    if scheduler:
        check_scheduler(scheduler)
    with rundir.writing(out_dir, "sweep", layout=LAYOUT, legacy=_legacy_sweep, force=force,
                        wait=wait, console=console, info={"sweep": sweep.name},
                        writes=WRITES):
        if sweep.file is not None:
            write_text(sweep.file.read_text(encoding="utf-8"), out_dir / "sweep.toml")
        report = record_runs(sweep, out_dir, workers=workers, scheduler=scheduler,
                             console=console, retry_failed=retry_failed,
                             commit_interval=commit_interval)
        if (out_dir / "figures").is_dir():
            register(out_dir, "figures")
    return report


def record_runs(sweep: Sweep, out_dir: Path, *, workers: int | None = None,
                scheduler: str | None = None, console: Console | None = None,
                retry_failed: bool = False, commit_interval: float | None = None
                ) -> SweepReport:
    """Run the runs of ``sweep`` not yet recorded in ``out_dir``'s store, into
    ``out_dir/runs/``, recording them there: the engine under :func:`run_sweep` and
    ``uamsim compare``, for a caller that owns and holds the folder (uamsim.rundir)."""
    console = console or Console(quiet=True)
    if workers is not None and workers < 1:
        raise InputError("--workers", None, "must be >= 1")
    (out_dir / "runs").mkdir(exist_ok=True)
    register(out_dir, "runs")
    store, statuses = _open_store(out_dir / DB_NAME, sweep)
    return _execute(sweep, out_dir, store, statuses, workers=workers, scheduler=scheduler,
                    console=console, retry_failed=retry_failed, commit_interval=commit_interval)


def _open_store(path: Path, sweep: Sweep) -> tuple[ResultsStore, dict[str, str]]:
    """The sweep's store, with the statuses of the runs recorded so far."""
    store = ResultsStore(path)
    try:
        statuses = store.statuses(wait=STORE_WAIT, stages=sweep.stages)
        store.init(sweep.name, sweep.columns, wait=STORE_WAIT)
    except StoreBusy as exc:
        raise InputError(path, None, f"held by another program ({exc.detail}): close it and "
                         "run the same command again") from None
    register(path.parent, DB_NAME, f"{DB_NAME}.wal")
    return store, statuses


def _execute(sweep: Sweep, out_dir: Path, store: ResultsStore, statuses: dict[str, str], *,
             workers: int | None, scheduler: str | None, console: Console, retry_failed: bool,
             commit_interval: float | None) -> SweepReport:
    def recorded(r: RunSpec) -> bool:
        s = statuses.get(r.run_hash)
        return s == "done" or (s == "failed" and not retry_failed)

    todo = [r for r in sweep.runs if not recorded(r)]
    skipped = len(sweep.runs) - len(todo)
    axis_types = {sweep.columns[p]: arrow_type([r.params[p] for r in sweep.runs])
                  for p in sweep.axes}
    console.print(f"sweep {sweep.name}: {len(sweep.runs)} runs ({', '.join(sweep.stages)}), "
                  f"{skipped} already recorded, {len(todo)} to run -> {out_dir}")
    if not todo:
        return SweepReport(len(sweep.runs), skipped, 0, 0, 0.0, 0.0, "none")

    if scheduler:
        pool: LocalPool | DaskPool = DaskPool(scheduler)
    else:
        pool = LocalPool(min(workers or os.cpu_count() or 1, len(todo)))
    try:
        if isinstance(pool, DaskPool):
            pool.wait_for_workers(console)
        executor = pool.describe()
        console.print(f"executor: {executor}")
        loop = _Loop(sweep, out_dir, todo, pool, store, axis_types, console, commit_interval)
        report = loop.run(skipped)
    except BaseException:
        store.release()
        pool.close(wait=False)
        raise
    store.release()
    pool.close()
    report.executor = executor
    return report


class _Loop:
    """The coordinator's loop over the runs to do: submit what fits, collect what finished,
    commit when due, show progress; a local worker's death and Ctrl-C handled on the way."""

    def __init__(self, sweep: Sweep, out_dir: Path, todo: list[RunSpec],
                 pool: LocalPool | DaskPool, store: ResultsStore,
                 axis_types: dict[str, pa.DataType], console: Console,
                 commit_interval: float | None) -> None:
        self.sweep, self.out_dir, self.pool, self.store = sweep, out_dir, pool, store
        self.axis_types, self.console, self.fixed_interval = axis_types, console, commit_interval
        self.total = len(todo)
        self.queue: deque[RunSpec] = deque(todo)
        self.suspects: deque[RunSpec] = deque()  # lost with a dead worker: retried one at a time
        self.solo: RunSpec | None = None
        self.inflight: dict[Any, RunSpec] = {}
        self.batch: list[dict[str, Any]] = []
        self.counts = {"done": 0, "failed": 0}
        self.busy = 0.0  # s of coordinator work
        self.t_start = time.perf_counter()
        self.last_commit = self.t_start
        self.interval = commit_interval if commit_interval is not None else 0.25
        self.scheduler_lost = False

    # ------------------------------------------------------------ recording
    def row(self, run: RunSpec, result: dict[str, Any]) -> dict[str, Any]:
        """A finished run as the store records it."""
        base: dict[str, Any] = {
            "run_hash": run.run_hash, "worker": None, "started_at": None,
            "finished_at": time.time(), "wall_time": None, "timings": {}, "summary": {},
            "traffic_metrics": None, "run_metrics": None, "tables": {}, "error": ""}
        return {"result": base | result, "sweep": self.sweep.name, "seq": run.seq,
                "seed": run.seed,
                "params": {self.sweep.columns[p]: v for p, v in run.params.items()},
                "stages": self.sweep.stages, "run_dir": str(_rd(self.out_dir, run))}

    def commit(self, final: bool = False) -> None:
        """Record the batch in one transaction (later if a reader wants the file)."""
        if not self.batch:
            return
        t0 = time.perf_counter()
        if not final and self.store.readers_waiting():  # let `uamsim query` in; commit later
            self.store.release()
            self.busy += time.perf_counter() - t0
            return
        try:
            took = self.store.record(self.batch, self.axis_types,
                                     wait=FINAL_COMMIT_WAIT if final else 0.2)
        except StoreBusy as exc:  # a reader holds the file: keep the batch, try again later
            self.busy += time.perf_counter() - t0
            if final:
                raise InputError(self.store.path, None, f"held by another program for "
                                 f"{FINAL_COMMIT_WAIT:.0f} s ({exc.detail}): "
                                 f"{len(self.batch)} finished runs are not recorded (run the "
                                 "same command again to redo them)") from None
            return
        self.busy += took
        if self.fixed_interval is None:
            self.interval = min(5.0, max(0.25, 40.0 * took))
        for r in self.batch:
            self.counts[r["result"]["status"]] += 1
        self.batch = []
        self.last_commit = time.perf_counter()

    # ------------------------------------------------------------ submitting and collecting
    def submit(self, run: RunSpec) -> bool:
        """Hand a run to the pool; False if the pool broke under a run still in flight."""
        try:
            task = make_task(run, self.sweep, _rd(self.out_dir, run))
            self.inflight[self.pool.submit(task)] = run
        except BrokenProcessPool:  # the broken futures arrive with the next wait
            if not self.inflight:
                self.pool.restart()
            return False
        return True

    def submit_ready(self) -> None:
        """A suspect alone when nothing runs; otherwise the queue, up to the pool's capacity."""
        if self.solo is None and self.suspects and not self.inflight:
            self.solo = self.suspects.popleft()
            if not self.submit(self.solo):
                self.suspects.appendleft(self.solo)
                self.solo = None
        while (self.solo is None and not self.suspects and self.queue
               and len(self.inflight) < self.pool.capacity()):
            run = self.queue.popleft()
            if not self.submit(run):
                self.queue.appendleft(run)
                break

    def collect(self, done: list[Any]) -> None:
        """Results of finished futures into the batch; a broken pool makes suspects."""
        lost = False
        for fut in done:
            run = self.inflight.pop(fut)
            out = self.pool.outcome(fut)
            if out == SCHEDULER_LOST:  # not the run's fault: left pending, not recorded
                self.scheduler_lost = True
            elif out == LOST:
                lost = True
                if run is self.solo:
                    self.batch.append(self.row(run, {
                        "status": "failed", "error": "the worker process died while running "
                        "this run (out of memory? a crash in native code?)"}))
                else:
                    self.suspects.append(run)
            elif isinstance(out, dict):
                self.batch.append(self.row(run, out))
            if run is self.solo:
                self.solo = None
        if lost:  # the pool is broken: everything still in flight is lost too
            self.suspects.extend(self.inflight.values())
            self.inflight.clear()
            self.solo = None
            self.pool.restart()

    def step(self) -> None:
        """Submit what fits, collect what finished, commit when due."""
        t0 = time.perf_counter()
        self.submit_ready()
        self.busy += time.perf_counter() - t0
        done = self.pool.wait(list(self.inflight), timeout=0.25)
        t0 = time.perf_counter()
        if self.store.holding and self.store.readers_waiting():  # `uamsim query` wants it
            self.store.release()
        self.collect(done)
        self.busy += time.perf_counter() - t0
        if self.scheduler_lost:
            raise (self.pool.lost() if isinstance(self.pool, DaskPool)
                   else ExecutorLost("the executor went away"))
        if self.batch and (not self.inflight or time.perf_counter() - self.last_commit
                           >= self.interval or len(self.batch) >= 512):
            self.commit(final=not self.pending)

    @property
    def pending(self) -> bool:
        return bool(self.queue or self.suspects or self.inflight)

    @property
    def recorded(self) -> int:
        return self.counts["done"] + self.counts["failed"]

    # ------------------------------------------------------------ the loop
    def run(self, skipped: int) -> SweepReport:
        """Step until every run is recorded; Ctrl-C once finishes the runs in progress."""
        stopping = False
        with _progress(self.console) as bar:
            task_id = bar.add_task("", total=self.total, done=0, failed=0, running=0,
                                   eta="-:--:--")
            while self.pending:
                try:
                    self.step()
                    self._show(bar, task_id)
                except KeyboardInterrupt:
                    if stopping or not self.inflight:
                        self.commit(final=True)
                        self._stopped()
                        raise
                    stopping = True
                    self.queue.clear()
                    self.suspects.clear()
                    self.console.print(f"interrupted: finishing the {len(self.inflight)} runs "
                                       "in progress (Ctrl-C again to stop now)")
                except ExecutorLost as exc:
                    self.commit(final=True)
                    left = self.total - self.recorded
                    raise ExecutorLost(f"{exc}; {self.recorded} runs recorded, {left} left "
                                       "pending (not failed): run the same command again "
                                       "once the cluster is back") from None
            self.commit(final=True)
            self._show(bar, task_id)
        if stopping:
            self._stopped()
            raise KeyboardInterrupt
        wall = time.perf_counter() - self.t_start
        return SweepReport(len(self.sweep.runs), skipped, self.counts["done"],
                           self.counts["failed"], wall, self.busy, executor="")

    def _show(self, bar: Progress, task_id: Any) -> None:
        finished = self.recorded + len(self.batch)
        running = min(len(self.inflight), self.pool.slots()) if self.inflight else 0
        bar.update(task_id, completed=self.recorded, done=self.counts["done"],
                   failed=self.counts["failed"], running=running,
                   eta=eta(time.perf_counter() - self.t_start, finished,
                           self.total - finished))

    def _stopped(self) -> None:
        self.console.print(f"stopped: {self.recorded} runs recorded; run the same command "
                           "again to resume")


def _rd(out_dir: Path, run: RunSpec) -> Path:
    return out_dir / "runs" / run.dir_name
