"""The online steering problem compiled by numba, as a module file never imported under this
name: `online._compiled` copies it into the numba cache folder and imports the copy with the
model's functions bound as globals (`jit.cached_kernel_module`), so that numba's disk cache
hits in every later process and FMU instance, wherever the FMU was extracted.

Besides `evaluate` and `gradients`, which Python calls, the module holds NLopt callbacks as C
functions (`objective`, `constraints` and their gradient twins): `online` hands their addresses
to NLopt's C library, so a whole solve runs without a call back into Python. They read
everything from one float64 array, `data` (layout below), which also keeps the last point
evaluated, since NLopt asks for the objective and the constraints at the same point.

Globals bound by `online._compiled`: numba, np, problem (`online.problem`, @jitable),
attenuations_of (the allocation model's, @jitable), TortugaParams, N_PARAMS (its number of
fields) and to_fixed_tuple (numba's).
"""
# ruff: noqa: F821  (the globals above are bound before this file runs)

N = 4  # thrusters
N_CONSTRAINTS = 5
# data: beta, rho_min, gradient step, x (4), y (4), theta (4 x 4), phi (4), the TortugaParams
# fields; then what the callbacks keep: evaluations, last alpha (4), its V_g, its c (5)
BETA, RHO_MIN, STEP, X, Y, THETA, PHI, PARAMS = 0, 1, 2, 3, 3 + N, 3 + 2 * N, 3 + 2 * N + N * N, 3 + 3 * N + N * N
COUNT = PARAMS + N_PARAMS
LAST_ALPHA = COUNT + 1
LAST_V = LAST_ALPHA + N
LAST_C = LAST_V + 1
DATA_SIZE = LAST_C + N_CONSTRAINTS


def problem_data(beta, rho_min, step, x, y, theta, phi, p):
    """The `data` array of one solve, in the layout above, the callbacks' part zero."""
    data = np.zeros(DATA_SIZE)
    data[:COUNT] = np.concatenate([[beta, rho_min, step], x, y, np.ravel(theta), phi, np.array(p, dtype=float)])
    return data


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


@numba.njit(cache=True, error_model="numpy")
def _problem_data(data):
    """(beta, rho_min, p, x, y, theta, phi) of `data`."""
    p = TortugaParams(*to_fixed_tuple(data[PARAMS:PARAMS + N_PARAMS], N_PARAMS))
    theta = data[THETA:THETA + N * N].reshape((N, N))
    return data[BETA], data[RHO_MIN], p, data[X:X + N], data[Y:Y + N], theta, data[PHI:PHI + N]


@numba.njit(cache=True, error_model="numpy")
def _at(x_ptr, data_ptr):
    """(alpha, data) with data's last point made alpha: evaluated once per point."""
    alpha = numba.carray(x_ptr, (N,))  # NLopt's x, read only
    data = numba.carray(data_ptr, (DATA_SIZE,), np.float64)
    same = data[COUNT] > 0.0
    for i in range(N):
        same = same and alpha[i] == data[LAST_ALPHA + i]
    if not same:
        beta, rho_min, p, x, y, theta, phi = _problem_data(data)
        v_g, c = evaluate(alpha, beta, rho_min, p, x, y, theta, phi)
        data[COUNT] += 1.0
        data[LAST_ALPHA:LAST_ALPHA + N] = alpha
        data[LAST_V] = v_g
        data[LAST_C:LAST_C + N_CONSTRAINTS] = c
    return alpha, data


@numba.njit(cache=True, error_model="numpy")
def _gradients(alpha, data):
    beta, rho_min, p, x, y, theta, phi = _problem_data(data)
    return gradients(alpha, beta, rho_min, p, x, y, theta, phi, data[STEP])


@numba.extending.intrinsic
def _is_null(typingctx, pointer):
    """Whether a C pointer is NULL (NLopt passes no gradient array where it needs none)."""
    def codegen(context, builder, signature, args):
        return builder.icmp_unsigned("==", args[0], context.get_constant_null(signature.args[0]))
    return numba.types.boolean(pointer), codegen


OBJECTIVE = numba.types.double(numba.types.uint32, numba.types.CPointer(numba.types.double),
                               numba.types.CPointer(numba.types.double), numba.types.voidptr)
CONSTRAINTS = numba.types.void(numba.types.uint32, numba.types.CPointer(numba.types.double), numba.types.uint32,
                               numba.types.CPointer(numba.types.double), numba.types.CPointer(numba.types.double),
                               numba.types.voidptr)


@numba.cfunc(OBJECTIVE, cache=True, error_model="numpy")
def objective(n, x_ptr, grad_ptr, data_ptr):
    """nlopt_func: -V_g, to minimise (derivative-free: grad is not written)."""
    alpha, data = _at(x_ptr, data_ptr)
    return -data[LAST_V]


@numba.cfunc(CONSTRAINTS, cache=True, error_model="numpy")
def constraints(m, result_ptr, n, x_ptr, grad_ptr, data_ptr):
    """nlopt_mfunc: c(alpha) <= 0."""
    alpha, data = _at(x_ptr, data_ptr)
    numba.carray(result_ptr, (N_CONSTRAINTS,))[:] = data[LAST_C:LAST_C + N_CONSTRAINTS]


@numba.cfunc(OBJECTIVE, cache=True, error_model="numpy")
def objective_with_gradient(n, x_ptr, grad_ptr, data_ptr):
    """nlopt_func with its gradient (SLSQP): central differences of the compiled problem."""
    alpha, data = _at(x_ptr, data_ptr)
    if not _is_null(grad_ptr):
        numba.carray(grad_ptr, (N,))[:] = _gradients(alpha, data)[0]
    return -data[LAST_V]


@numba.cfunc(CONSTRAINTS, cache=True, error_model="numpy")
def constraints_with_gradient(m, result_ptr, n, x_ptr, grad_ptr, data_ptr):
    """nlopt_mfunc with its Jacobian, row k the gradient of c_k."""
    alpha, data = _at(x_ptr, data_ptr)
    numba.carray(result_ptr, (N_CONSTRAINTS,))[:] = data[LAST_C:LAST_C + N_CONSTRAINTS]
    if not _is_null(grad_ptr):
        numba.carray(grad_ptr, (N_CONSTRAINTS, N))[:, :] = _gradients(alpha, data)[1]
