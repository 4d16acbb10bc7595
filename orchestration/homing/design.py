"""Offline design of the Fourier homing law (paper 1, sections 4.1-4.2): min over theta of the
max over Monte-Carlo initial conditions of J_Tot (eqs. 19, 22), by an elitist genetic algorithm.

The GA is pymoo's (tournament selection, SBX crossover, polynomial mutation, and a survival of
the best of parents and offspring, which makes the best J_max non-increasing over
generations); we drive it through its ask/tell interface so that each generation's population
times initial conditions is one call of the batch engine (or one map over an executor), and so
that the algorithm's state is checkpointed after each generation and a run resumes from it.

A checkpoint is data, never code (an .npz read with allow_pickle=False): the population and its
fitness, the best-so-far history, the settings, the seed theta and its J_max, and the state of the
GA's random generator. A resumed run rebuilds pymoo's GA from the settings and hands it that
population and generator state, so it goes on exactly as the uninterrupted run would have.
"""

import hashlib
import io
import json
import os
import tempfile
import time
import zipfile
from pathlib import Path
from typing import NamedTuple

import numpy as np
from threadpoolctl import threadpool_limits

from seacosim.controllers.fourier_homing.model import N_COEFFICIENTS
from seacosim.input_files import MiB, read_bounded
from seacosim.orchestration.workdirs import UNREADABLE
from seacosim.orchestration.homing.batch import simulate_batch
from seacosim.orchestration.homing.closed_loop import HomingSetup
from seacosim.orchestration.homing.metrics import total_cost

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


def j_max(thetas, lam, ics, *, setup=HomingSetup(), map_fn=map, chunk=64):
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
    out = simulate_batch("fourier", np.tile(ics, (len(thetas), 1)), np.repeat(thetas, n_ics, axis=0), setup=setup)
    return total_cost(out[:, 0], out[:, 1], lam).reshape(len(thetas), n_ics).max(axis=1)


class Result(NamedTuple):
    theta: np.ndarray
    J_max: float
    history: list  # best J_max after each generation
    generations: int
    seed_J_max: float  # J_max of the seed theta (nan without one)


class _Run(NamedTuple):
    algorithm: object  # pymoo's GA, set up and past its first generation once history is not empty
    history: list
    seed_J_max: float


def optimise(settings, *, seed_theta=None, checkpoint=None, map_fn=map, progress=print, setup=HomingSetup()):
    """Run (or resume from `checkpoint`) the GA; returns a Result.

    settings.generations counts all generations, those of the checkpoint included: a checkpoint
    that has reached it (or has converged) gives its result without evaluating anything.
    ValueError, naming the file, for a checkpoint that is not one of this run.
    """
    # pymoo's numpy work wakes OpenBLAS's threads, which then spin on the cores the batch engine's
    # threads need: one BLAS thread during the run (a generation took 2.52 s against 1.78 s)
    with threadpool_limits(limits=1, user_api="blas"):
        return _optimise(settings, seed_theta, checkpoint, map_fn, progress, setup)


def _optimise(settings, seed_theta, checkpoint, map_fn, progress, setup):
    ics = sample_initial_conditions(settings.n_ics, settings.ic_seed)
    run = _load(checkpoint, settings, seed_theta) or _start(settings, seed_theta, ics, setup, map_fn)
    algorithm, history = run.algorithm, run.history
    while len(history) < settings.generations and not _converged(history, settings):
        population = algorithm.ask()
        if population is None:  # mating found only duplicates of the population: pymoo ends the run
            break
        population.set("F", j_max(population.get("X"), settings.lam, ics, setup=setup, map_fn=map_fn)[:, None])
        algorithm.tell(infills=population)
        history.append(float(algorithm.opt.get("F")[0, 0]))
        if checkpoint:
            _save(checkpoint, _to_arrays(run, settings, seed_theta))
        progress(f"generation {len(history)}: best J_max {history[-1]:.6g}")
    best = algorithm.opt
    return Result(best.get("X")[0], float(best.get("F")[0, 0]), list(history), len(history), run.seed_J_max)


def _start(settings, seed_theta, ics, setup, map_fn):
    rng = np.random.default_rng(settings.seed)
    initial = LOWER + (UPPER - LOWER) * rng.random((settings.population, N_COEFFICIENTS))
    seed_J = np.nan
    if seed_theta is not None:
        initial[0] = np.clip(seed_theta, LOWER, UPPER)
        seed_J = float(j_max(initial[:1], settings.lam, ics, setup=setup, map_fn=map_fn)[0])
    return _Run(_ga(settings, initial), [], seed_J)


def _ga(settings, initial):
    """pymoo's GA for the settings, set up to sample `initial` as its first generation."""
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.problem import Problem

    algorithm = GA(pop_size=settings.population, sampling=initial, eliminate_duplicates=True)
    algorithm.setup(Problem(n_var=N_COEFFICIENTS, n_obj=1, xl=LOWER, xu=UPPER),
                    termination=("n_gen", settings.generations), seed=settings.seed, verbose=False)
    return algorithm


def _converged(history, settings):
    if len(history) <= settings.patience:
        return False
    old, new = history[-settings.patience - 1], history[-1]
    return (old - new) <= settings.tolerance * abs(old)


# --- checkpoints -----------------------------------------------------------------------------

CHECKPOINT_FORMAT = "seacosim optimise checkpoint 2"  # 2: with its digest
# name -> dtype kind of every array a checkpoint holds: nothing more, nothing less
_ARRAYS = {"format": "U", "settings": "U", "seed_theta": "f", "seed_J_max": "f", "generation": "i",
           "history": "f", "X": "f", "F": "f", "rng_state": "U", "digest": "U"}
# a population of 10 000 over 100 000 generations is some 10 MiB: more is no checkpoint of ours,
# for the file and for what its arrays declare they hold (checked before any is loaded)
MAX_BYTES = 64 * MiB


def _to_arrays(run, settings, seed_theta):
    population = run.algorithm.pop
    return {
        "format": np.array(CHECKPOINT_FORMAT),
        "settings": np.array(json.dumps(settings._asdict())),
        "seed_theta": np.empty(0) if seed_theta is None else np.asarray(seed_theta, dtype=float),
        "seed_J_max": np.array(run.seed_J_max),
        "generation": np.array(len(run.history)),
        "history": np.array(run.history, dtype=float),
        "X": population.get("X"),
        "F": population.get("F")[:, 0],
        # PCG64's state is a dict of ints and a name: JSON, not a pickled Generator
        "rng_state": np.array(json.dumps(run.algorithm.random_state.bit_generator.state)),
    }


def _digest(arrays):
    """SHA-256 of every array but the digest (name, dtype, shape, bytes): a value changed after
    the run wrote it (an edit, a bit flipped on the disk) is refused, not resumed from."""
    digest = hashlib.sha256()
    for name in sorted(set(_ARRAYS) - {"digest"}):
        value = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}:{value.dtype.str}:{value.shape}:".encode())
        digest.update(value.tobytes())
    return digest.hexdigest()


def _save(path, arrays):
    """Write the checkpoint atomically: under a unique temporary name in the same folder (no two
    runs share it), then renamed over the old one, so that a kill mid-write leaves the previous
    checkpoint whole."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **arrays, digest=np.array(_digest(arrays)))  # a file object: savez appends no .npz
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def _load(path, settings, seed_theta):
    """The run saved in `path`, or None where there is none yet."""
    if not path or not os.path.lexists(path):  # anything there but a checkpoint is refused, not replaced
        return None
    arrays = _read(path)
    saved = _saved_settings(path, arrays["settings"])
    if saved._replace(generations=settings.generations) != settings or not _same_seed(arrays["seed_theta"], seed_theta):
        seeded = "with" if arrays["seed_theta"].size else "without"
        raise ValueError(f"checkpoint {path} belongs to another run ({saved}, {seeded} a seed theta); remove it or "
                         "run with the same settings")
    _check_shapes(path, arrays, settings)
    algorithm = _ga(settings, arrays["X"])
    _restore(path, algorithm, arrays)
    return _Run(algorithm, arrays["history"].tolist(), float(arrays["seed_J_max"]))


def _read(path):
    """The checkpoint's arrays, each present with its dtype kind; ValueError for anything else."""
    data = read_bounded(path, MAX_BYTES, "checkpoint")
    # only a zip goes on to np.load: anything else (a pickle, say) is refused unread, and not with
    # numpy's hint that it could be unpickled
    if data[:4] != b"PK\x03\x04":
        raise _not_a_checkpoint(path, f"no .npz file: it begins with {data[:4]!r}; a pickle, say, is never loaded")
    try:
        oversized = _oversized_member(data)
        if not oversized:
            with np.load(io.BytesIO(data), allow_pickle=False) as npz:  # nor is an object array inside the zip
                arrays = {name: npz[name] for name in npz.files}
    except UNREADABLE as error:
        raise _not_a_checkpoint(path, f"unreadable: {type(error).__name__}: {error}") from None
    if oversized:
        raise _not_a_checkpoint(path, oversized)
    if set(arrays) != set(_ARRAYS):
        raise _not_a_checkpoint(path, f"it holds the arrays {sorted(arrays)}, not {sorted(_ARRAYS)}")
    wrong = [name for name, kind in _ARRAYS.items() if arrays[name].dtype.kind != kind]
    if wrong:
        raise _not_a_checkpoint(path, f"wrong dtype of {', '.join(wrong)}")
    if arrays["format"].ndim != 0 or str(arrays["format"]) != CHECKPOINT_FORMAT:
        raise _not_a_checkpoint(path, f"format {arrays['format']!s:.80}, expected {CHECKPOINT_FORMAT!r}")
    if str(arrays["digest"]) != _digest(arrays):
        raise _not_a_checkpoint(path, "its arrays do not match their digest: changed after the run wrote them")
    return arrays


def _oversized_member(data):
    """What is wrong where the members' .npy headers declare more than MAX_BYTES in all, or more
    than a member holds, read before numpy allocates what they declare (1.5 GB for a 1.5 MB
    file, say); None where nothing is."""
    declared = 0
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        for info in archive.infolist():
            with archive.open(info) as member:
                version = np.lib.format.read_magic(member)
                header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                          else np.lib.format.read_array_header_2_0)
                shape, _, dtype = header(member, max_header_size=10_000)
                size = int(np.prod(shape, dtype=object)) * dtype.itemsize
                declared += size
                if declared > MAX_BYTES or size > info.file_size:
                    return f"{info.filename} declares {size} bytes ({shape}, {dtype}) in a member of {info.file_size}"
    return None


def _not_a_checkpoint(path, what):
    return ValueError(f"checkpoint {path} is not a seacosim optimise checkpoint ({what}); remove it or "
                      "choose another checkpoint file")


def _saved_settings(path, text):
    try:
        return GASettings(**json.loads(str(text)))
    except (ValueError, TypeError) as error:  # not JSON, or not GASettings' fields
        raise _not_a_checkpoint(path, f"bad settings: {error}") from None


def _same_seed(saved, seed_theta):
    if seed_theta is None:
        return saved.size == 0
    return np.array_equal(saved, np.asarray(seed_theta, dtype=float))


def _check_shapes(path, arrays, settings):
    """The arrays agree with one another and with the settings: a damaged file stops here, not
    somewhere inside pymoo."""
    if arrays["generation"].shape != () or arrays["generation"] < 1:
        raise _not_a_checkpoint(path, f"generation {arrays['generation']!s:.80}, expected one number >= 1")
    expected = {"seed_J_max": (), "history": (int(arrays["generation"]),),
                "X": (settings.population, N_COEFFICIENTS), "F": (settings.population,)}
    for name, shape in expected.items():
        if arrays[name].shape != shape:
            raise _not_a_checkpoint(path, f"{name} has shape {arrays[name].shape}, expected {shape}")
    _check_values(path, arrays)


def _check_values(path, arrays):
    """What a run writes: a population inside the search box, costs finite and >= 0, the best
    cost after each generation non-increasing (the GA is elitist) and that of the population."""
    X, F, history = arrays["X"], arrays["F"], arrays["history"]
    if not (np.isfinite(X).all() and (X >= LOWER).all() and (X <= UPPER).all()):
        raise _not_a_checkpoint(path, f"a population member is not finite or lies outside the search box (b0 in "
                                      f"[{LOWER[0]:g}, {UPPER[0]:g}], the others in [{LOWER[1]:g}, {UPPER[1]:g}])")
    for name, values in (("F", F), ("history", history)):
        if not (np.isfinite(values).all() and (values >= 0).all()):
            raise _not_a_checkpoint(path, f"{name} holds costs that are not finite and >= 0")
    if (np.diff(history) > 0).any() or history[-1] != F.min():
        raise _not_a_checkpoint(path, "its history is not the non-increasing best cost of its population")
    seed, seeded = arrays["seed_J_max"], arrays["seed_theta"].size > 0
    if not (np.isfinite(seed) and seed >= 0 if seeded else np.isnan(seed)):
        raise _not_a_checkpoint(path, f"seed J_max {seed} is not a cost" if seeded else
                                f"seed J_max {seed} without a seed theta (a run without one writes nan)")


def _restore(path, algorithm, arrays):
    """Put the GA where it stood after the checkpoint's generation, as its _initialize and tell
    would have left it: its population (X and F are all that mating and survival read), its
    optimum, its generation counter and its random generator."""
    from pymoo.core.population import Population
    from pymoo.util.optimum import filter_optimum

    try:
        algorithm.random_state.bit_generator.state = json.loads(str(arrays["rng_state"]))
    except (ValueError, TypeError, KeyError) as error:
        raise _not_a_checkpoint(path, f"bad random generator state: {type(error).__name__}: {error}") from None
    algorithm.pop = Population.new(X=arrays["X"], F=arrays["F"][:, None])
    algorithm.opt = filter_optimum(algorithm.pop, least_infeasible=True)
    algorithm.n_iter = int(arrays["generation"]) + 1  # as tell() leaves it
    algorithm.start_time = time.time()  # pymoo's own run time, that it reports when it terminates
    algorithm.is_initialized = True
