"""The whole design of Table B.8 as one job: each lambda's GA (`design.optimise`) is an
independent, checkpointed task on an executor (local processes, or a Dask cluster).

A task writes its checkpoint after every generation under a name of its lambda in one folder,
which every worker must see (a shared file system on a cluster). Dask reschedules the task of a
worker that dies, and the task on its new worker resumes from that checkpoint, so a killed
worker costs at most one generation of its lambda. `executor.sweep` checks that every lambda
comes back exactly once.
"""

from pathlib import Path

import numpy as np

from seacosim.controllers.fourier_homing.coefficients import theta_for_lambda, write_table
from seacosim.orchestration.executor import sweep
from seacosim.orchestration.homing.design import optimise


MAX_LAMBDAS = 1000  # lambdas are kept to 6 decimals: a finer grid would repeat them anyway


def parse_lambdas(text):
    """'0.05:0.95:0.05' (first:last:step, last included) or '0.05,0.5,0.95' -> sorted lambdas, each
    in (0, 1); ValueError naming the option otherwise."""
    try:
        if ":" in text:
            first, last, step = (float(v) for v in text.split(":"))
            if not (np.isfinite([first, last, step]).all() and step > 0 and last >= first):
                raise ValueError("finite numbers, a step > 0 and last >= first")
            count = int(np.floor(min((last - first) / step, MAX_LAMBDAS) + 1e-9)) + 1
            values = [round(first + k * step, 6) for k in range(count)]
        else:
            values = [float(v) for v in text.split(",")]
    except ValueError as error:
        raise ValueError(f"--lambdas {text!r}: expected first:last:step or a comma-separated list ({error})") from None
    if len(values) > MAX_LAMBDAS:
        raise ValueError(f"--lambdas {text!r}: more than {MAX_LAMBDAS} lambdas (each is a GA run of its own; "
                         "Table B.8 has 19)")
    if not values or not all(0.0 < v < 1.0 for v in values):
        raise ValueError(f"--lambdas {text!r}: every lambda must lie in (0, 1)")
    if len(set(values)) != len(values):
        raise ValueError(f"--lambdas {text!r}: a lambda appears twice")
    return sorted(values)


def checkpoint_path(folder, lam):
    return Path(folder) / f"optimise_lambda_{lam!r}.npz"


def design_task(job):
    """One lambda's GA, resumed from its checkpoint if there is one: (lambda, theta, J_max, generations)."""
    lam, settings, seed_b8, folder = job
    result = optimise(settings._replace(lam=lam), seed_theta=theta_for_lambda(lam) if seed_b8 else None,
                      checkpoint=checkpoint_path(folder, lam),
                      progress=lambda line: print(f"lambda {lam!r}: {line}", flush=True))
    return lam, result.theta, result.J_max, result.generations


def design_all(lambdas, *, settings, folder, pool, seed_b8=False, output="coefficients.csv"):
    """Run every lambda's GA on `pool`; write one coefficient table with a row per lambda.
    Returns {lambda: (theta, J_max, generations)}."""
    Path(folder).mkdir(parents=True, exist_ok=True)
    done = sweep(design_task, [(lam, settings, seed_b8, str(folder)) for lam in lambdas], pool)
    results = {lam: (theta, J, generations) for lam, theta, J, generations in done.values()}
    write_table(output, {round(lam, 6): theta for lam, (theta, _, _) in results.items()},
                comment=f"Fourier homing coefficients optimised by `seacosim optimise --lambdas` (GA, population "
                        f"{settings.population}, at most {settings.generations} generations, {settings.n_ics} initial "
                        "conditions, one task per lambda)")
    return results
