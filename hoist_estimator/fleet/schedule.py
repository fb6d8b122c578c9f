"""A batch's tasks on dask.distributed: a LocalCluster of worker processes, or a running
cluster's scheduler."""
from __future__ import annotations

import contextlib
import logging
import sys
from collections.abc import Callable, Iterator
from typing import TextIO

from hoist_estimator.errors import InputError
from hoist_estimator.fleet.tasks import BagOutcome, BagTask, run_bag

__all__ = ["cluster_client", "run_tasks"]


@contextlib.contextmanager
def cluster_client(workers: int | None = None, scheduler: str | None = None,
                   connect_timeout_s: float = 20.0) -> Iterator[object]:
    """A dask.distributed Client: on the cluster whose scheduler is at ``scheduler``
    (``tcp://host:8786``), else on a LocalCluster of ``workers`` worker processes with one
    thread each (default: one per core), closed afterwards.

    Raises
    ------
    InputError
        The scheduler cannot be reached within ``connect_timeout_s``.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError("batch needs dask.distributed: pip install dask distributed (pinned "
                         "in requirements.txt)") from None
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=f"{connect_timeout_s}s")
        except (OSError, TimeoutError, ValueError) as err:
            raise InputError(f"--scheduler {scheduler}: cannot connect "
                             f"({' '.join(str(err).split()) or type(err).__name__})") from None
        try:
            yield client
        finally:
            client.close()
        return
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close()


def _lost(task: BagTask, err: BaseException) -> BagOutcome:
    reason = " ".join(str(err).split()) or type(err).__name__
    return BagOutcome(task.name, task.bag, task.command, "failed",
                      reason=f"the worker failed ({type(err).__name__}: {reason})")


def run_tasks(client, tasks: list[BagTask], *, bar: bool = False, stream: TextIO = sys.stderr,
              on_done: Callable[[int, BagOutcome], None] | None = None) -> list[BagOutcome]:
    """Run every task on the client's cluster; the outcomes in the order of ``tasks``.

    Parameters
    ----------
    client : distributed.Client
    tasks : the bags' tasks
    bar : show dask's progress bar (``distributed.progress``) on ``stream`` while they run
    on_done : ``on_done(index, outcome)`` as each task ends (in the order they end), after the
        bar when there is one

    A task never raises (:func:`~hoist_estimator.fleet.tasks.run_bag`); a worker that dies
    under a task makes that bag's outcome ``failed`` with the reason, and the others go on.
    """
    from distributed import as_completed, progress

    futures = [client.submit(run_bag, t, key=f"{t.command}-{i:05d}-{t.name}", pure=False)
               for i, t in enumerate(tasks)]
    index = {f.key: i for i, f in enumerate(futures)}
    if bar and futures:
        with contextlib.redirect_stdout(stream):
            progress(futures)
        print(file=stream, flush=True)
    outcomes: list[BagOutcome | None] = [None] * len(tasks)
    for fut in as_completed(futures):
        i = index[fut.key]
        try:
            outcomes[i] = fut.result()
        except Exception as err:  # noqa: BLE001 - KilledWorker, a lost connection
            outcomes[i] = _lost(tasks[i], err)
        if on_done is not None:
            on_done(i, outcomes[i])
    return [o for o in outcomes if o is not None]
