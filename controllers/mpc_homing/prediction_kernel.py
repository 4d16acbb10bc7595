"""The MPC prediction compiled by numba, as a module file that is never imported under this name.

`model._compiled` copies this file into the numba cache folder and imports the copy with
`window_cost` (model.py, marked @jitable, so inlined here) bound as a global
(`jit.cached_kernel_module`): numba caches module-level functions of a file, and the copy's path
does not change with where an FMU was extracted, so every later process and FMU instance
reads the compiled code back from disk.

Globals bound by `model._compiled`: numba, np, window_cost.
"""
# ruff: noqa: F821  (the globals above are bound before this file runs)


@numba.njit(cache=True, error_model="numpy")
def cost(state, commands, settings, plant, power):
    return window_cost(state, commands, settings, plant, power)


@numba.njit(parallel=True, cache=True, error_model="numpy")
def gradient(state, commands, settings, plant, power, h):
    """Central differences, one perturbed sequence pair per thread."""
    grad = np.empty(commands.shape[0])
    for k in numba.prange(commands.shape[0]):
        up = commands.copy()
        down = commands.copy()
        up[k] += h
        down[k] -= h
        grad[k] = (cost(state, up, settings, plant, power) - cost(state, down, settings, plant, power)) / (2 * h)
    return grad
