"""Offline design of the Fourier homing law (paper 1, sections 4.1-4.2): min over theta of the
max over Monte-Carlo initial conditions of J_Tot (eqs. 19, 22), by an elitist genetic algorithm.

The GA is pymoo's (tournament selection, SBX crossover, polynomial mutation, and a survival of
the best of parents and offspring, which makes the best J_max non-increasing over
generations); we drive it through its ask/tell interface so that each generation's population
times initial conditions is one call of the batch engine (or one map over an executor), and so
that the whole algorithm state is checkpointed after each generation and a run resumes from it.
"""

import os
import dill  # pymoo's algorithm objects hold closures that pickle cannot store
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ...controllers.fourier_homing.model import N_COEFFICIENTS
from .batch import simulate_batch
from .closed_loop import HomingSetup
from .metrics import total_cost

# search box of theta = [b0, b1, c1, ..., b5, c5]: Table B.8's rows lie well inside it
LOWER = np.array([0.0] + [-60.0] * (N_COEFFICIENTS - 1))
UPPER = np.array([200.0] + [60.0] * (N_COEFFICIENTS - 1))


class GASettings(NamedTuple):
    lam: float
    population: int = 200  # paper 1, Table 2
    generations: int = 1000
    tolerance: float = 1e-4  # relative improvement of the best J_max over `patience` generations
    patience: int = 10
    n_ics: int = 100  # Monte-Carlo initial conditions (section 4.1)
    ic_seed: int = 2024
    seed: int = 1


def sample_initial_conditions(n, seed):
    """chi0 = [100 rand1, 0, 2 pi rand2, 0, 0, 0] (section 4.1): rotation invariance of the law
    lets the sampling keep y = 0."""
    rng = np.random.default_rng(seed)
    ics = np.zeros((n, 6))
    ics[:, 0] = 100.0 * rng.random(n)
    ics[:, 2] = 2.0 * np.pi * rng.random(n)
    return ics


def j_max(thetas, lam, ics, setup=HomingSetup(), map_fn=map, chunk=64):
    """J_max(theta) = max over the initial conditions of J_Tot (eq. 22), for each row of thetas.

    The population times initial conditions runs as batch-engine calls of `chunk` thetas each,
    through `map_fn` (the builtin map, or an executor's map for processes or a Dask cluster).
    """
    thetas = np.atleast_2d(thetas)
    jobs = [(thetas[k:k + chunk], lam, ics, setup) for k in range(0, len(thetas), chunk)]
    return np.concatenate(list(map_fn(_j_max_chunk, jobs)))


def _j_max_chunk(job):
    thetas, lam, ics, setup = job
    n_ics = len(ics)
    out = simulate_batch("fourier", np.tile(ics, (len(thetas), 1)), np.repeat(thetas, n_ics, axis=0), setup)
    return total_cost(out[:, 0], out[:, 1], lam).reshape(len(thetas), n_ics).max(axis=1)


class Result(NamedTuple):
    theta: np.ndarray
    J_max: float
    history: list  # best J_max after each generation
    generations: int
    seed_J_max: float  # J_max of the seed theta (nan without one)


def optimise(settings, seed_theta=None, checkpoint=None, map_fn=map, progress=print, setup=HomingSetup()):
    """Run (or resume from `checkpoint`) the GA; returns a Result."""
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.problem import Problem

    ics = sample_initial_conditions(settings.n_ics, settings.ic_seed)
    state = _load(checkpoint, settings, seed_theta)
    if state is None:
        rng = np.random.default_rng(settings.seed)
        initial = LOWER + (UPPER - LOWER) * rng.random((settings.population, N_COEFFICIENTS))
        seed_J = np.nan
        if seed_theta is not None:
            initial[0] = np.clip(seed_theta, LOWER, UPPER)
            seed_J = float(j_max(initial[:1], settings.lam, ics, setup, map_fn)[0])
        algorithm = GA(pop_size=settings.population, sampling=initial, eliminate_duplicates=True)
        algorithm.setup(Problem(n_var=N_COEFFICIENTS, n_obj=1, xl=LOWER, xu=UPPER),
                        termination=("n_gen", settings.generations), seed=settings.seed, verbose=False)
        state = {"settings": settings, "seed_theta": seed_theta, "algorithm": algorithm, "history": [],
                 "seed_J_max": seed_J}
    algorithm, history = state["algorithm"], state["history"]
    while algorithm.has_next() and not _converged(history, settings):
        population = algorithm.ask()
        population.set("F", j_max(population.get("X"), settings.lam, ics, setup, map_fn)[:, None])
        algorithm.tell(infills=population)
        history.append(float(algorithm.opt.get("F")[0, 0]))
        if checkpoint:
            _save(checkpoint, state)
        progress(f"generation {len(history)}: best J_max {history[-1]:.6g}")
    best = algorithm.opt
    return Result(best.get("X")[0], float(best.get("F")[0, 0]), list(history), len(history), state["seed_J_max"])


def _converged(history, settings):
    if len(history) <= settings.patience:
        return False
    old, new = history[-settings.patience - 1], history[-1]
    return (old - new) <= settings.tolerance * abs(old)


def _save(path, state):
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "wb") as f:
        dill.dump(state, f)
    os.replace(tmp, path)  # a kill mid-write leaves the previous checkpoint whole


def _load(path, settings, seed_theta):
    if not path or not Path(path).is_file():
        return None
    with open(path, "rb") as f:
        state = dill.load(f)
    same_seed = (state["seed_theta"] is None) == (seed_theta is None) and (
        seed_theta is None or np.array_equal(state["seed_theta"], seed_theta))
    if state["settings"]._replace(generations=settings.generations) != settings or not same_seed:
        raise ValueError(f"checkpoint {path} belongs to another run ({state['settings']}); remove it or "
                         "run with the same settings")
    state["algorithm"].termination = type(state["algorithm"].termination)(settings.generations)
    return state
