"""Where independent jobs run (the evaluation's episodes, the sweep's training runs): a backend.

A job is a call ``fn(item)`` of a module-level function on a picklable item (an
:class:`~baselines.harness.evaluation.EpisodeTask`, a sweep's training run) that rebuilds everything
it needs from names, seeds and configs, so it gives the same result in any process on any machine.
:meth:`Backend.run` runs a list of them and calls ``finish(i, result)`` in the calling process as each
one ends, in whatever order they end; the caller puts the results in order, keeps its cache, its
progress bar and its files, whatever the backend.

Two kinds (:data:`BACKENDS`):

* ``local``: this machine. ``workers=1`` runs the jobs in this process; more start a ``spawn``
  process pool whose workers end themselves when the process that started them is gone (even
  SIGKILLed), so an interrupted run leaves none behind.
* ``ray``: a Ray cluster (the optional ``ray`` extra, ``pip install 'vision-avoid-env[ray]'``), one
  Ray task per job. ``address`` is ``auto`` (the cluster this machine is part of), ``host:port`` (a
  cluster's head node) or None (a Ray instance started here for the run and stopped after). The
  cluster's worker processes import this package, so each node needs it installed, or the run is
  submitted as a Ray job that brings it (``ray job submit --runtime-env-json '{"pip":
  ["vision-avoid-env[rl]"]}' -- vision-avoid compare --backend ray --address auto ...``; a checkout
  travels with ``--working-dir .``).

Faults. A worker process that dies mid-job (killed, out of memory) has its job run once more: the
pool restarts with the unfinished jobs, Ray retries the task (``max_retries=1``). A second death ends
the run with a one-line :class:`WorkerError`; the jobs finished before it were handed to ``finish``.
An exception a job raises is re-raised here: bad input (:data:`~baselines.errors.BAD_INPUT`) as itself,
in one line; anything else keeps the remote traceback.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

from ..errors import BAD_INPUT, UsageError

#: The kinds of backend.
BACKENDS = ("local", "ray")
#: How ``--backend ray`` is installed (the one-line error without the extra).
RAY_EXTRA_HINT = "--backend ray needs Ray, of the ray extra: pip install 'vision-avoid-env[ray]'"
#: Reruns of a job whose worker died.
RETRIES = 1


class WorkerError(RuntimeError):
    """The workers cannot run the jobs (they cannot start, the cluster is unreachable, or one job's
    worker died twice): one line."""


@dataclass(frozen=True)
class Backend:
    """Where jobs run: ``kind`` (:data:`BACKENDS`), ``workers`` (local processes) and ``address``
    (the Ray cluster, see the module docstring); ``cpus_per_job`` is what each Ray task reserves."""

    kind: str = "local"
    workers: int = 1
    address: str | None = None
    cpus_per_job: float = 1.0

    def __post_init__(self):
        if self.kind not in BACKENDS:
            raise UsageError(f"--backend must be one of {', '.join(BACKENDS)}, got '{self.kind}'")
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1:
            raise ValueError(f"workers must be a positive integer, got {self.workers!r}")
        if self.kind == "local" and self.address is not None:
            raise UsageError("--address is for --backend ray")

    def check(self) -> None:
        """Fail now, in one line, if this backend cannot be used here (Ray not installed)."""
        if self.kind == "ray":
            import_ray()

    def run(self, fn: Callable[[Any], Any], items: Sequence, finish: Callable[[int, Any], None]):
        """Run ``fn(items[i])`` for every ``i`` and call ``finish(i, result)`` as each one ends."""
        if not items:
            return
        if self.kind == "ray":
            _run_on_ray(fn, items, finish, self.address, self.cpus_per_job)
        elif self.workers == 1 or len(items) == 1:
            for i, item in enumerate(items):
                finish(i, fn(item))
        else:
            _run_in_pool_retrying(fn, items, finish, self.workers)


def import_ray():
    """The ``ray`` module; a one-line :class:`~baselines.errors.UsageError` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise UsageError(RAY_EXTRA_HINT) from None
    return ray


# ---------------------------------------------------------------------------------- local
def _watch_parent(parent: int) -> None:
    """Worker initializer: a thread that ends this worker as soon as its parent process is gone
    (``os.getppid()`` changes when the parent dies, even by SIGKILL)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _run_in_pool_retrying(fn, items, finish, workers: int) -> None:
    """The pool, started afresh once for the jobs a dead worker left unfinished."""
    done: set[int] = set()

    def record(i, result):
        done.add(i)
        finish(i, result)

    for attempt in range(RETRIES + 1):
        left = [i for i in range(len(items)) if i not in done]
        try:
            _run_in_pool(fn, items, left, workers, record)
            return
        except BrokenProcessPool:
            left = [i for i in range(len(items)) if i not in done]
            if attempt == RETRIES:
                raise WorkerError(
                    f"a worker process died twice (killed, or out of memory); {len(left)} jobs "
                    "did not finish (the finished ones are kept for --resume)"
                ) from None
            print(
                f"a worker process died; running its {len(left)} unfinished jobs again",
                file=sys.stderr,
            )


def _run_in_pool(fn, items, todo: list[int], workers: int, finish) -> None:
    """Run ``fn(items[i])`` for ``i`` in ``todo`` in a fresh ``spawn`` pool."""
    context = multiprocessing.get_context("spawn")
    try:
        pool = ProcessPoolExecutor(
            min(workers, len(todo)),
            mp_context=context,
            initializer=_watch_parent,
            initargs=(os.getpid(),),
        )
    except OSError as exc:
        raise WorkerError(
            f"cannot start worker processes ({exc.strerror or exc}); run with --workers 1"
        ) from None
    with pool:
        futures = {pool.submit(fn, items[i]): i for i in todo}
        try:
            for future in as_completed(futures):
                finish(futures[future], future.result())
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise


# ---------------------------------------------------------------------------------- ray
def _run_on_ray(fn, items, finish, address: str | None, cpus_per_job: float) -> None:
    """One Ray task per item on the cluster at ``address`` (None: a local instance for this run)."""
    ray = import_ray()
    connected_here = not ray.is_initialized()
    if connected_here:
        try:
            # "local": a new instance even where a `ray start` of this machine left its address.
            ray.init(address=address or "local", log_to_driver=False, configure_logging=False)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            where = f"at '{address}'" if address else "(a local instance)"
            message = " ".join(str(exc).split())[:200]
            raise WorkerError(f"cannot connect to a Ray cluster {where}: {message}") from None
    remote = ray.remote(num_cpus=cpus_per_job, max_retries=RETRIES)(fn)
    pending = {remote.remote(item): i for i, item in enumerate(items)}
    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                i = pending.pop(ref)
                finish(i, _result(ray, ref, len(pending)))
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if connected_here:
            ray.shutdown()


def _result(ray, ref, unfinished: int):
    """``ray.get(ref)``: a job's bad input re-raised as itself, a dead worker as :class:`WorkerError`."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as exc:
        if isinstance(exc.cause, BAD_INPUT):
            raise exc.cause from None
        raise
    except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError) as exc:
        raise WorkerError(
            f"a Ray worker died twice ({type(exc).__name__}); {unfinished + 1} jobs did not "
            "finish (the finished ones are kept for --resume)"
        ) from None
