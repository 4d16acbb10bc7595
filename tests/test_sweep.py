"""The lambda sweep (Table 3, Figs. 5-6) and the executor: local processes and a Dask cluster
that loses a worker midway."""

import os
import time

import pytest

from seacosim.orchestration.executor import executor, sweep
from seacosim.orchestration.homing.sweep import lambda_sweep, write_sweep

from test_paper1_tables import TABLE3


@pytest.mark.slow
def test_sweep_of_table_b8_reproduces_table_3(tmp_path):
    with executor(workers=2) as pool:
        rows = lambda_sweep(map_points=lambda fn, points: sweep(fn, points, pool))
    assert [r["lambda"] for r in rows] == pytest.approx([round(0.05 * k, 2) for k in range(1, 20)])
    by_lambda = {r["lambda"]: r for r in rows}
    for lam, (ise, energy, tot) in TABLE3.items():
        assert by_lambda[lam]["J_ISE_std"] == pytest.approx(ise, abs=0.01)
        assert by_lambda[lam]["J_E_std"] == pytest.approx(energy, abs=0.01)
        assert by_lambda[lam]["J_Tot_std"] == pytest.approx(tot, abs=0.01)
    folder = write_sweep(rows, tmp_path)
    for name in ("lambda_sweep.csv", "pareto_front.png", "improvement_factors.png", "control_action.png"):
        assert (folder / name).stat().st_size > 1000


def slow_square(x):
    time.sleep(0.3)
    return x * x


@pytest.mark.slow
def test_dask_sweep_survives_a_killed_worker():
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with executor(cluster.scheduler_address) as pool:
            points = list(range(24))
            futures = {pool.submit(slow_square, p): p for p in points}
            time.sleep(1.0)  # some points done, some running
            from dask.distributed import get_client

            client = get_client(cluster.scheduler_address)
            pids = client.run(os.getpid)
            os.kill(next(iter(pids.values())), 9)  # one worker dies mid-sweep
            results = {}
            from concurrent.futures import as_completed

            for future in as_completed(futures):
                point = futures[future]
                assert point not in results
                results[point] = future.result()
    assert results == {p: p * p for p in points}
