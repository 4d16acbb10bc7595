"""The MPC prediction compiled by numba, as a module file that is never imported under this name.

`model._compiled` copies this file into the numba cache folder and imports the copy with
the prediction's functions (model.py, marked @jitable, so inlined here) bound as globals
(`jit.cached_kernel_module`): numba caches module-level functions of a file, and the copy's path
does not change with where an FMU was extracted, so every later process and FMU instance
reads the compiled code back from disk.

Globals bound by `model._compiled`: numba, np, window_cost, window_samples, window_objective.
"""
# ruff: noqa: F821  (the globals above are bound before this file runs)


@numba.njit(cache=True, error_model="numpy")
def cost(state, commands, settings, plant, power):
    return window_cost(state, commands, settings, plant, power)


@numba.njit(cache=True, error_model="numpy")
def _nominal(state, commands, settings, plant, power):
    """The nominal run's state (n, 6) and sums ISE, E (n, 2) at each sample k = 0 .. n - 1."""
    n = commands.shape[0]
    states = np.empty((n, 6))
    sums = np.empty((n, 2))
    s = (state[0], state[1], state[2], state[3], state[4], state[5])
    ise = 0.0
    energy = 0.0
    for k in range(n):
        for j in range(6):
            states[k, j] = s[j]
        sums[k, 0] = ise
        sums[k, 1] = energy
        s, ise, energy = window_samples(s, ise, energy, commands, k, k + 1, settings, plant, power)
    return states, sums


@numba.njit(cache=True, error_model="numpy")
def _cost_from(k, states, sums, commands, settings, plant, power):
    """The cost of `commands` run from the nominal run's sample k (whose commands before k they share)."""
    at_k = (states[k, 0], states[k, 1], states[k, 2], states[k, 3], states[k, 4], states[k, 5])
    _, ise, energy = window_samples(at_k, sums[k, 0], sums[k, 1], commands, k, commands.shape[0], settings, plant,
                                    power)
    return window_objective(ise, energy, settings.lam)


@numba.njit(cache=True, error_model="numpy")
def _difference(k, states, sums, commands, settings, plant, power, h):
    """The central difference of the cost in command k."""
    up = commands.copy()
    down = commands.copy()
    up[k] += h
    down[k] -= h
    return (_cost_from(k, states, sums, up, settings, plant, power)
            - _cost_from(k, states, sums, down, settings, plant, power)) / (2 * h)


@numba.njit(cache=True, error_model="numpy")
def gradient(state, commands, settings, plant, power, h):
    """Central differences. A change of command k leaves samples 0 .. k - 1 as the nominal run
    has them, so each pair starts from the nominal run's state and sums at sample k: the same
    operations on the same numbers as a run from sample 0, for half the steps on average.

    One thread: a gradient is about 1 ms of work between L-BFGS-B's iterations, and waking
    numba's thread pool for it cost more than it saved (timed inside plans from chi0w on a
    2-core machine: 4.0 ms median per gradient on two threads, 1.8 ms on one)."""
    states, sums = _nominal(state, commands, settings, plant, power)
    grad = np.empty(commands.shape[0])
    for k in range(commands.shape[0]):
        grad[k] = _difference(k, states, sums, commands, settings, plant, power, h)
    return grad
