"""Running independent units of work: in this process, in a local process pool, or as Ray tasks.

One protocol for every analysis that fans out over episodes (``eval``, ``replay``, ``diagnose``,
``branch``), so each gets ``--workers N`` and ``--ray ADDRESS`` from the same code:

* a unit of work is any picklable object with ``run_in(worker) -> outcome`` (``Work``);
* a ``Worker`` is a process's long-lived state: named resources made on first use and kept across
  units (a simulator, agents, recorders), closed when the process ends;
* ``Backend.run(units)`` yields the outcomes as the units finish: ``InProcess()``, ``LocalPool(n)``
  (``spawn`` processes: pybullet and forked state do not mix; ``LocalPool(n, fork=True)`` forks them where
  that is safe, for work that runs no simulator), ``RayPool(address)`` (``pip install 'ogamus[ray]'``;
  ``"local"`` starts a private instance, every node needs ogamus installed).

A unit should return its own failure as an outcome rather than raise: a raise reaches the caller
as the failure of the whole run.
"""

from __future__ import annotations

import argparse
import importlib
import os
import socket
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from ogamus.core.errors import ConfigError, OgamusError

if TYPE_CHECKING:
    import multiprocessing.sharedctypes


class WorkerError(OgamusError):
    """A backend could not run the units (a worker process died, a Ray task failed outside the unit)."""


class Work(Protocol):
    def run_in(self, worker: Worker) -> Any:
        """Do the work with ``worker``'s long-lived resources; return a picklable outcome."""
        ...


class Worker:
    """One process's long-lived resources, by name."""

    def __init__(self, label: str) -> None:
        self.label = label
        self._resources: dict[str, Any] = {}

    def resource(self, name: str, make: Callable[[str], Any]) -> Any:
        """The resource ``name``, made with ``make(label)`` on first use."""
        if name not in self._resources:
            self._resources[name] = make(self.label)
        return self._resources[name]

    def close(self) -> None:
        """Close every resource that can be closed (newest first); the first failure is raised after all."""
        failure: BaseException | None = None
        for resource in reversed(list(self._resources.values())):
            close = getattr(resource, "close", None)
            if close is None:
                continue
            try:
                close()
            except Exception as exc:  # the others still close; the first problem is reported
                failure = failure or exc
        self._resources.clear()
        if failure is not None:
            raise WorkerError(f"closing worker {self.label}'s resources failed: {failure}") from failure


# one per worker process of a pool (never used in the parent)
_PROCESS_WORKER: Worker | None = None


def exit_with_parent(poll_seconds: float = 1.0) -> None:
    """From now on, end this process soon after its parent is gone. A pool worker whose run was killed
    (SIGTERM, SIGKILL: no ``finally`` runs there) would otherwise run on, taking the cores, unseen."""
    import threading

    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_seconds)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _init_pool_worker(started: multiprocessing.sharedctypes.Synchronized[int]) -> None:
    import atexit
    from multiprocessing import util

    exit_with_parent()
    with started.get_lock():  # the workers' labels: 0, 1, ... in the order they start
        label = started.value
        started.value += 1
    global _PROCESS_WORKER
    _PROCESS_WORKER = worker = Worker(str(label))
    atexit.register(worker.close)  # a spawned process ends through atexit ...
    util.Finalize(worker, worker.close, exitpriority=0)  # ... a forked one through os._exit (close twice: a no-op)


def run_in_process_worker(work: Work) -> Any:
    """The task function of pool and Ray workers: runs ``work`` with (and first makes) the process's worker."""
    global _PROCESS_WORKER
    if _PROCESS_WORKER is None:  # a Ray worker: no initializer runs there
        import atexit

        _PROCESS_WORKER = Worker(f"{socket.gethostname()}-{os.getpid()}")
        atexit.register(_PROCESS_WORKER.close)
    return work.run_in(_PROCESS_WORKER)


class Backend(Protocol):
    name: str
    workers: int

    def run(self, jobs: Sequence[Work]) -> Iterator[Any]:
        """Outcomes in the order the units finish."""
        ...


class InProcess:
    name = "in-process"
    workers = 1

    def run(self, jobs: Sequence[Work]) -> Iterator[Any]:
        worker = Worker("0")
        try:
            for job in jobs:
                yield job.run_in(worker)
        finally:
            worker.close()


class LocalPool:
    """``workers`` local processes; each keeps its resources across units.

    Spawned by default: a fresh interpreter that imports what the units need (about half a second of CPU per
    worker for a replay's modules). ``fork=True`` forks them from this process instead, with its modules
    already imported, where ``start_method`` finds that safe; only for units that never start a simulator
    (pybullet's state does not survive a fork)."""

    name = "local-pool"

    def __init__(self, workers: int, *, fork: bool = False) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ConfigError(f"workers must be a positive integer, got {workers!r}")
        self.workers = workers
        self.fork = fork

    def start_method(self) -> str:
        """``fork`` when asked for, offered by the platform, this process runs no other Python thread (a
        thread's locks would stay held in the child: a progress bar's monitor, a viewer's logger) and has not
        imported torch (an OpenMP thread team made before a fork hangs the child's first parallel region:
        a replay with learned plug-ins loads them here to check them); else ``spawn``."""
        import multiprocessing
        import threading

        if (self.fork and "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
                and "torch" not in sys.modules):
            return "fork"
        return "spawn"

    def run(self, jobs: Sequence[Work]) -> Iterator[Any]:
        import multiprocessing

        if not jobs:
            return
        context = multiprocessing.get_context(self.start_method())
        started = context.Value("i", 0)  # shared memory and a semaphore: no feeder thread in this process
        count = min(self.workers, len(jobs))
        executor = ProcessPoolExecutor(max_workers=count, mp_context=context, initializer=_init_pool_worker,
                                       initargs=(started,))
        try:
            pending: set[Future[Any]] = {executor.submit(run_in_process_worker, job) for job in jobs}
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    try:
                        outcome = future.result()
                    except BrokenProcessPool as exc:
                        raise WorkerError(
                            f"a worker process died ({exc}); the work finished so far is kept, run the same "
                            f"command again to resume"
                        ) from exc
                    yield outcome
        finally:
            executor.shutdown(wait=True, cancel_futures=True)


class RayPool:
    """The units as Ray tasks on the cluster at ``address`` (``"local"``: start a private local instance)."""

    name = "ray"

    def __init__(self, address: str, num_cpus: int | None = None) -> None:
        if not address:
            raise ConfigError("--ray needs a cluster address such as 'ray://head:10001', 'auto' or 'local'")
        self.address = address
        self.num_cpus = num_cpus
        self.workers = num_cpus or 0  # known once connected

    def run(self, jobs: Sequence[Work]) -> Iterator[Any]:
        ray = _import_ray()
        if not jobs:
            return
        started = False
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if self.address == "local":
                kwargs["num_cpus"] = self.num_cpus
            else:
                kwargs["address"] = self.address
            ray.init(**kwargs)
            started = True
        try:
            self.workers = int(ray.cluster_resources().get("CPU", 0))
            remote = ray.remote(num_cpus=1, max_retries=0)(run_in_process_worker)
            pending = [remote.remote(job) for job in jobs]
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    try:
                        outcome = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        raise WorkerError(
                            f"a Ray task failed outside its work ({type(exc).__name__}: {exc}); the work finished "
                            f"so far is kept, run the same command again to resume"
                        ) from exc
                    yield outcome
        finally:
            if started:
                ray.shutdown()


def _import_ray() -> Any:
    try:
        return importlib.import_module("ray")
    except ImportError as exc:
        raise ConfigError(f"--ray needs the optional dependency ray: pip install 'ogamus[ray]' ({exc})") from exc


def make_backend(workers: int | None = None, ray_address: str | None = None, *, fork: bool = False) -> Backend:
    """``--workers N`` / ``--ray ADDRESS`` to a backend: one worker runs here, more in a local pool (spawned, or
    forked where safe with ``fork``: see ``LocalPool``)."""
    if ray_address is not None:
        if workers is not None:
            raise ConfigError("give either --workers N (local processes) or --ray ADDRESS, not both")
        return RayPool(ray_address)
    count = workers if workers is not None else max(1, os.cpu_count() or 1)
    if count == 1:
        return InProcess()
    return LocalPool(count, fork=fork)


LOCK_NAME = ".ogamus.lock"


class FolderInUseError(ConfigError):
    """Another run writes into the same output folder."""


class FolderLock:
    """Holds ``directory`` for one run: a second run into the same folder is refused at once, with the holder's
    pid and command. The lock is the operating system's (``flock``), so it goes with its process, however that
    ends: a killed run never leaves a stale lock behind."""

    def __init__(self, directory: Path | str, what: str) -> None:
        self.path = Path(directory) / LOCK_NAME
        self.what = what
        self._fd: int | None = None

    def __enter__(self) -> FolderLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            _lock(fd)
        except OSError:
            holder = self.path.read_text(encoding="utf-8", errors="replace").strip() or "another process"
            os.close(fd)
            raise FolderInUseError(f"{self.path.parent} is in use by {holder}; wait for it to finish, or choose "
                                   f"another output folder for this {self.what}") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} ({' '.join(sys.argv[:3])})\n".encode())
        self._fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fd is not None:
            os.ftruncate(self._fd, 0)
            os.close(self._fd)  # closing releases the lock
            self._fd = None


def _lock(fd: int) -> None:
    if sys.platform == "win32":  # pragma: no cover - POSIX here
        import msvcrt

        msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
    else:
        import fcntl

        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)


def run_in_order(backend: Backend, jobs: Sequence[Work], job_key: Callable[[Any], Any],
                 outcome_key: Callable[[Any], Any], on_done: Callable[[Any], object] | None = None) -> list[Any]:
    """Every job's outcome, in the jobs' order (a backend yields them as they finish); ``on_done`` sees each
    outcome as it arrives (a progress bar's update)."""
    by_key: dict[Any, Any] = {}
    for outcome in backend.run(list(jobs)):
        by_key[outcome_key(outcome)] = outcome
        if on_done is not None:
            on_done(outcome)
    return [by_key[job_key(job)] for job in jobs]


def add_backend_arguments(parser: argparse.ArgumentParser, what: str, default_workers: int | None = 1) -> None:
    """``--workers N | --ray ADDRESS``: where a command over many episodes runs ``what`` (one wording everywhere)."""
    where = parser.add_mutually_exclusive_group()
    here = "one per CPU" if default_workers is None else f"{default_workers}"
    where.add_argument("--workers", type=int, default=default_workers,
                       help=f"local worker processes for the {what} (default {here}; 1 runs in this process)")
    where.add_argument("--ray", metavar="ADDRESS", default=None,
                       help=f"run the {what} as Ray tasks on this cluster ('auto', 'ray://host:10001', or 'local' for "
                            f"a private local instance); needs pip install 'ogamus[ray]'")
