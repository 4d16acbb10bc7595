"""The online steering problem compiled by numba, as a module file never imported under this
name: `online._compiled` copies it into the numba cache folder and imports the copy with the
model's functions bound as globals (`jit.cached_kernel_module`), so that numba's disk cache
hits in every later process and FMU instance, wherever the FMU was extracted.

Globals bound by `online._compiled`: numba, np, problem (`online.problem`, @jitable) and
attenuations_of (the allocation model's, @jitable).
"""
# ruff: noqa: F821  (the globals above are bound before this file runs)


@numba.njit(cache=True, error_model="numpy")
def evaluate(alpha, beta, rho_min, p, x, y, theta, phi):
    """(V_g, c) of problem (11) at alpha (4,)."""
    return problem(alpha, attenuations_of(alpha, theta, phi, p), beta, rho_min, p, x, y)


@numba.njit(cache=True, error_model="numpy")
def gradients(alpha, beta, rho_min, p, x, y, theta, phi, h):
    """Central differences of -V_g (4,) and of each constraint c_k (5, 4), one step h per angle."""
    d_objective = np.empty(alpha.size)
    d_constraints = np.empty((5, alpha.size))
    for k in range(alpha.size):
        up = alpha.copy()
        down = alpha.copy()
        up[k] += h
        down[k] -= h
        v_up, c_up = evaluate(up, beta, rho_min, p, x, y, theta, phi)
        v_down, c_down = evaluate(down, beta, rho_min, p, x, y, theta, phi)
        d_objective[k] = -(v_up - v_down) / (2.0 * h)
        d_constraints[:, k] = (c_up - c_down) / (2.0 * h)
    return d_objective, d_constraints
