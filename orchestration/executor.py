"""One executor interface for sweeps and GA evaluations (concurrent.futures style).

Local processes by default; with a scheduler address (tcp://host:port) the work goes to an
existing Dask distributed cluster, through its concurrent.futures executor. FMU objects are not
picklable: every task builds what it needs in its worker. Dask reschedules the tasks of a worker
that dies, so a sweep loses no point when a worker is killed midway.
"""

import multiprocessing
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager

from seacosim.progress import bar


@contextmanager
def executor(scheduler=None, workers=None):
    """A concurrent.futures executor: Dask's for `scheduler`, else a local process pool."""
    if scheduler:
        from dask.distributed import Client

        with Client(scheduler) as client:
            yield client.get_executor()
    else:
        # spawned, not forked: a fork copies the parent's threads (numba's, a Dask client's) and
        # its signal handlers half-way through whatever they were doing
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            yield pool


def sweep(fn, points, pool, desc=None):
    """{point: fn(point)} for every point, each exactly once, whatever order they finish in; with
    `desc`, a progress bar of that name over the points (`progress.bar`)."""
    futures = {pool.submit(fn, point): point for point in points}
    results = {}
    for future in bar(as_completed(futures), show=desc is not None, total=len(futures), desc=desc, unit="point"):
        point = futures[future]
        if point in results:
            raise RuntimeError(f"sweep point {point!r} came back twice")
        results[point] = future.result()
    return results
