"""Where the tasks of ``gaitstudio certify`` run: this process, local worker
processes, or a Dask cluster.

- ``jobs <= 1``: one by one in this process.
- ``jobs > 1``: a :class:`~concurrent.futures.ProcessPoolExecutor` of
  ``jobs`` processes (spawn, not fork: the parent runs rich's progress
  thread), as ``gaitstudio tables``; the default.
- ``cluster``: ``"local"`` starts a ``dask.distributed.LocalCluster`` of
  ``jobs`` single-threaded worker processes on this machine; an address
  (``tcp://host:port``) connects to a running scheduler, whose workers need
  gaitstudio installed (the same version: a row must equal ``run --json``
  of the same code). Dask rather than Ray: it is a pure-pip install of a
  few MB (``pip install 'gaitstudio[cluster]'``), its ``LocalCluster``
  starts in a second inside a test, and the sweep is a plain map of
  independent tasks, which ``Client.map`` does; Ray's runtime is much
  heavier to install and start for that.

Each worker process loads the robot once (:func:`_robot`); every task is
:func:`gaitstudio.paper.certify.run_task`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context

from gaitstudio.defaults import DEFAULT_JOBS
from gaitstudio.errors import GaitstudioError
from gaitstudio.paper.certify import Task, TaskResult, run_task
from gaitstudio.robot.model import Robot, load_robot_spec

_ROBOTS: dict[str, Robot] = {}


def _robot(name: str) -> Robot:
    """The robot of this process (loaded once)."""
    if name not in _ROBOTS:
        _ROBOTS[name] = Robot(load_robot_spec(name))
    return _ROBOTS[name]


def execute(task: Task) -> TaskResult:
    """Run one task in this process (the function workers call)."""
    return run_task(task, _robot(task.robot))


def run_tasks(
    tasks: Sequence[Task],
    jobs: int = DEFAULT_JOBS,
    cluster: str | None = None,
    done: Callable[[TaskResult], None] = lambda r: None,
) -> list[TaskResult]:
    """Every task's result, in the order of ``tasks``; ``done`` is called
    as each one finishes (in any order)."""
    results: dict[int, TaskResult] = {}
    if cluster is not None:
        source: Iterator[tuple[int, TaskResult]] = _dask(tasks, jobs, cluster)
    elif jobs <= 1:
        source = ((i, execute(t)) for i, t in enumerate(tasks))
    else:
        source = _processes(tasks, jobs)
    for i, result in source:
        results[i] = result
        done(result)
    return [results[i] for i in range(len(tasks))]


def _processes(tasks: Sequence[Task], jobs: int) -> Iterator[tuple[int, TaskResult]]:
    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(execute, t): i for i, t in enumerate(tasks)}
        for f in as_completed(futures):
            yield futures[f], f.result()


def _dask(tasks: Sequence[Task], jobs: int, cluster: str) -> Iterator[tuple[int, TaskResult]]:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:
        raise GaitstudioError(
            "--cluster needs dask.distributed: pip install 'gaitstudio[cluster]'"
        ) from exc
    local = None
    try:
        if cluster == "local":
            local = LocalCluster(
                n_workers=max(1, jobs), threads_per_worker=1, processes=True,
                dashboard_address=None,
            )  # fmt: skip
            client = Client(local)
        else:
            client = Client(cluster, timeout=10)
    except (OSError, ValueError, TypeError) as exc:  # (TimeoutError is an OSError)
        raise GaitstudioError(f"--cluster {cluster}: cannot connect ({exc})") from exc
    try:
        yield from map_on(client, tasks)
    finally:
        client.close()
        if local is not None:
            local.close()


def map_on(client: object, tasks: Sequence[Task]) -> Iterator[tuple[int, TaskResult]]:
    """The tasks on a ``dask.distributed.Client`` (the caller owns it), as
    they finish: (index, result)."""
    from dask.distributed import as_completed as dask_completed

    futures = client.map(execute, list(tasks), pure=False)  # type: ignore[attr-defined]
    index = {f.key: i for i, f in enumerate(futures)}
    for f in dask_completed(futures):
        yield index[f.key], f.result()


__all__ = ["execute", "map_on", "run_tasks"]
