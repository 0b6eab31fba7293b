"""Where batches run: in this process (default), or as Dask tasks on a local or remote cluster.

A backend has one job: `map(fn, tasks)` yields `fn(task)` for every task, in the order they
finish. The runner writes each result to disk as it arrives, so a backend never touches files.

Dask is imported only here, and only when asked for. `DaskBackend()` starts a
`dask.distributed.LocalCluster` on loopback (one thread per worker process: a Taichi runtime
is not shared by threads); `DaskBackend(scheduler="tcp://host:8786")` connects to a running
cluster (start its workers with `dask worker tcp://host:8786 --nthreads 1`). Every worker
initialises Taichi once, through a worker plugin that also runs on workers that join or restart
later; a task whose worker dies is re-run by the scheduler, and the runner keys results by batch,
so no row is lost or written twice.
"""

from __future__ import annotations

import logging
import os
import re
from typing import Any, Callable, Iterable, Iterator

log = logging.getLogger(__name__)

DASK_HINT = "pip install miclic[dask]"
#: Task retries on an exception inside the task (a worker that dies is handled by the scheduler).
TASK_RETRIES = 3
#: Seconds to wait for a --scheduler to answer before giving up with a one-line error.
CONNECT_TIMEOUT_S = 3
_ADDRESS = re.compile(r"^(tcp|tls)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


def check_scheduler_address(address: str) -> str:
    """A Dask scheduler address as `tcp://HOST:PORT` (or tls://), else a one-line ScenarioError."""
    from miclic import ScenarioError
    m = _ADDRESS.match(str(address))
    if not m or not 0 < int(m.group(3)) < 65536:
        raise ScenarioError(f"--scheduler = {address!r} is invalid: must be tcp://HOST:PORT (or tls://HOST:PORT), "
                            "e.g. tcp://127.0.0.1:8786, the address `dask scheduler` prints")
    return address


class LocalBackend:
    """Run every task here, one after the other (on the calling thread)."""

    name = "local"
    solver_thread = False

    def map(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        for task in tasks:
            yield fn(task)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def import_distributed():
    """dask.distributed, or a clear error saying how to install it."""
    try:
        import distributed  # noqa: F401
        from dask import distributed as dd
    except ImportError as exc:
        raise ImportError(f"the dask backend needs dask.distributed ({exc}); install it with: {DASK_HINT}") from None
    return dd


_SOLVER_THREAD: list = []


def solver_thread():
    """This process's one thread for Taichi work (a single-thread executor, made on first use).

    Taichi's LLVM runtime may only be used from the thread that initialised it, while a Dask
    worker runs tasks on its executor threads (several, with --nthreads > 1) and plugins on its
    event-loop thread; so on a worker the init and every kernel launch go through this thread.
    """
    if not _SOLVER_THREAD:
        from concurrent.futures import ThreadPoolExecutor
        _SOLVER_THREAD.append(ThreadPoolExecutor(max_workers=1, thread_name_prefix="miclic-taichi"))
    return _SOLVER_THREAD[0]


def _taichi_setup(arch: str, cpu_threads: int | None = None) -> None:
    import tmm_taichi
    solver_thread().submit(tmm_taichi.init, arch=arch, cpu_threads=cpu_threads).result()


class DaskBackend:
    """Batches as Dask tasks (`client.map`), results as they complete."""

    name = "dask"
    solver_thread = True  # run the solver on each worker's Taichi thread (see solver_thread())

    def __init__(self, scheduler: str | None = None, n_workers: int | None = None, arch: str = "cpu",
                 init_taichi: bool = True, **cluster_kwargs):
        dd = import_distributed()
        self._cluster = None
        if scheduler:
            check_scheduler_address(scheduler)
            log.info("connecting to the Dask scheduler at %s", scheduler)
            try:
                self.client = dd.Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
            except (OSError, TimeoutError) as exc:
                from miclic.errors import UnavailableError
                raise UnavailableError(f"--scheduler = {scheduler!r} is unavailable: no Dask scheduler answered within "
                                       f"{CONNECT_TIMEOUT_S} s ({type(exc).__name__}); start one with `dask scheduler` "
                                       "and its workers with `dask worker ADDRESS --nthreads 1`") from None
        else:
            kwargs = dict(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None)
            kwargs.update(cluster_kwargs)
            self._cluster = dd.LocalCluster(**kwargs)
            self.client = dd.Client(self._cluster)
            log.info("started a Dask LocalCluster with %d workers at %s", len(self._cluster.workers),
                     self._cluster.scheduler_address)
        if init_taichi:
            # on a LocalCluster, share the cores among the workers instead of each taking all of them
            threads = None
            if self._cluster is not None:
                threads = max(1, (os.cpu_count() or 1) // max(1, len(self._cluster.workers)))
            self.client.register_plugin(_make_plugin(dd, arch, threads), name="miclic-taichi-init")

    @property
    def scheduler_address(self) -> str:
        return self.client.scheduler.address

    def map(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        dd = import_distributed()
        tasks = list(tasks)
        if not tasks:
            return
        futures = self.client.map(fn, tasks, retries=TASK_RETRIES, pure=False)
        try:
            for future in dd.as_completed(futures):
                result = future.result()
                future.release()
                yield result
        finally:
            for f in futures:
                if not f.done():
                    f.cancel()

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _make_plugin(dd, arch: str, cpu_threads: int | None):
    class TaichiInit(dd.WorkerPlugin):
        """Initialise Taichi once per worker process, when the worker starts (or restarts)."""

        def __init__(self, arch: str, cpu_threads: int | None):
            self.arch = arch
            self.cpu_threads = cpu_threads

        def setup(self, worker):
            _taichi_setup(self.arch, self.cpu_threads)

    return TaichiInit(arch, cpu_threads)


def make_backend(name: str = "local", *, scheduler: str | None = None, n_workers: int | None = None,
                 arch: str = "cpu", **kwargs):
    """'local' (in-process), or 'dask' (a LocalCluster, or `scheduler` when given)."""
    if scheduler and name == "local":
        name = "dask"
    if name in ("local", "inprocess", "in-process"):
        return LocalBackend()
    if name == "dask":
        return DaskBackend(scheduler=scheduler, n_workers=n_workers, arch=arch, **kwargs)
    from miclic import ScenarioError
    raise ScenarioError(f"--backend = {name!r} is invalid: must be 'local' or 'dask'")
