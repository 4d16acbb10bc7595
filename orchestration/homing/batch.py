"""Batch engine: N MEDUSA homing loops at once, compiled by numba, parallel over trajectories.

The loop body is `closed_loop.make_loop_step` compiled with numba; the model functions it calls
are the components' own (`@jitable`), so no equation is written here. Each trajectory may have
its own initial condition and its own law coefficients (a GA population times Monte-Carlo
initial conditions is one call).

Why blocks: one trajectory's step is a long chain of dependent operations (sin/cos of psi, the
harmonic recurrence, the divisions of eqs. 8-10), so a core running one trajectory at a time
waits on latency. Stepping BLOCK trajectories side by side within each time step gives the
core independent work to overlap; the threads (prange) take whole blocks.
"""

from functools import lru_cache

import numpy as np

from ...fmus.medusa_plant.model import MedusaParams
from ...fmus.thruster_power.model import PowerParams, blade_angle_terms
from ...jit import numba_enabled
from .closed_loop import HomingSetup, make_loop_stages, validate_initial_state, validate_setup
from .laws import LAWS, homing_law

numba = numba_enabled()

BLOCK = 64


def _row_getter(first, n):
    """njit'd (w, j) -> (w[first * BLOCK + j], ..., w[(first + n - 1) * BLOCK + j]): n rows of
    lane j as a fixed-length tuple, without creating an array view."""
    items = ", ".join(f"w[{first + k} * BLOCK + j]" for k in range(n))
    namespace = {"BLOCK": BLOCK}
    exec(f"def rows(w, j):\n    return ({items},)", namespace)
    return numba.njit(inline="always")(namespace["rows"])


# rows of the work array of a block
STATE, OLD, COSTS, COMMANDS, COEFFS = 0, 6, 12, 16, 18


@lru_cache(maxsize=None)
def compiled_kernel(law_name, substeps):
    """The numba kernel for one law and one number of plant sub-steps, compiled on first use.

    substeps is a compile-time constant so that the loops over a block have no loop of unknown
    length inside and LLVM can vectorise them across trajectories.
    """
    law, n_coeffs = LAWS[law_name]
    jit = numba.njit(error_model="numpy", inline="always")
    control, account, advance = make_loop_stages(law, jit)
    coeffs_of = _row_getter(COEFFS, n_coeffs)
    state_of = _row_getter(STATE, 6)
    old_state_of = _row_getter(OLD, 6)
    costs_of = _row_getter(COSTS, 4)

    @numba.njit(error_model="numpy", fastmath={"arcp", "contract"})
    def run_block(ic, coeffs, setup, plant, power, out):
        """All n + 1 samples of BLOCK trajectories; ic (6, BLOCK), coeffs (n_coeffs, BLOCK), out (4, BLOCK)."""
        setup = HomingSetup(*(setup[:4] + (substeps,) + setup[5:]))
        angles = blade_angle_terms(power)
        # One work array of constant shape (rows STATE.. above). Constant strides let LLVM prove
        # that the lanes j do not overlap, so it vectorises each j loop across trajectories.
        # Two loops per step instead of one: control + advance share sin/cos(psi), and each
        # body is short enough for the core to overlap the latency of several lanes.
        w = np.empty((COEFFS + n_coeffs) * BLOCK)
        w[: 6 * BLOCK] = ic.ravel()
        w[COSTS * BLOCK : (COSTS + 2) * BLOCK] = 0.0
        w[(COSTS + 2) * BLOCK : (COSTS + 4) * BLOCK] = -1.0
        w[COEFFS * BLOCK :] = coeffs.ravel()
        for i in range(setup.n_steps + 1):
            for j in range(BLOCK):
                s = state_of(w, j)
                a_port, a_stbd = control(s, coeffs_of(w, j), setup, plant)
                new = advance(i, s, a_port, a_stbd, setup, plant)
                for k in range(6):
                    w[(OLD + k) * BLOCK + j] = s[k]
                    w[(STATE + k) * BLOCK + j] = new[k]
                w[COMMANDS * BLOCK + j] = a_port
                w[(COMMANDS + 1) * BLOCK + j] = a_stbd
            for j in range(BLOCK):
                c, _ = account(
                    i,
                    old_state_of(w, j),
                    costs_of(w, j),
                    w[COMMANDS * BLOCK + j],
                    w[(COMMANDS + 1) * BLOCK + j],
                    setup,
                    plant,
                    power,
                    angles,
                )
                for k in range(4):
                    w[(COSTS + k) * BLOCK + j] = c[k]
        out[:3] = w[COSTS * BLOCK : (COSTS + 3) * BLOCK].reshape(3, BLOCK)
        out[3] = w[(COSTS + 3) * BLOCK : (COSTS + 4) * BLOCK] + 1.0

    @numba.njit(parallel=True)
    def kernel(ic, coeffs, setup, plant, power, out):
        for b in numba.prange(ic.shape[0]):
            run_block(ic[b], coeffs[b], setup, plant, power, out[b])

    return kernel


def simulate_batch(law, ic, coeffs, setup=HomingSetup(), plant=MedusaParams(), power=PowerParams()):
    """Run N closed loops; returns an (N, 4) array of J_ISE, J_E, i_first, i_stay.

    ic: (N, 6) or (6,) initial states; coeffs: (N, k) or (k,) law coefficients (theta for
    'fourier', (a0, da, dpsi) for 'switching'); either is broadcast against the other.
    Index columns as in `closed_loop.make_simulator`; `metrics.reach_times` turns them into seconds.
    """
    homing_law(law)
    validate_setup(setup, plant)
    ic = validate_initial_state(np.atleast_2d(ic))
    coeffs = np.atleast_2d(np.asarray(coeffs, dtype=float))
    if not np.all(np.isfinite(coeffs)):
        raise ValueError("law coefficients must be finite")
    if coeffs.shape[1] != LAWS[law].n_coefficients:
        raise ValueError(f"the {law} law takes {LAWS[law].n_coefficients} coefficients, got {coeffs.shape[1]}")
    n = max(ic.shape[0], coeffs.shape[0])
    out = np.empty((-(-n // BLOCK), 4, BLOCK))
    compiled_kernel(law, int(setup.substeps))(
        _blocks(ic, n), _blocks(coeffs, n), typed(setup), typed(plant), typed(power), out
    )
    return out.transpose(0, 2, 1).reshape(-1, 4)[:n]


def _blocks(rows, n):
    """(n, k) rows, broadcast and padded with copies of the last, as (n_blocks, k, BLOCK)."""
    rows = np.broadcast_to(rows, (n, rows.shape[1]))
    n_blocks = -(-n // BLOCK)
    padded = np.concatenate([rows, np.repeat(rows[-1:], n_blocks * BLOCK - n, axis=0)])
    return np.ascontiguousarray(padded.reshape(n_blocks, BLOCK, -1).transpose(0, 2, 1))


def typed(params):
    """Cast a parameter tuple to its declared field types, so numba compiles one signature."""
    defaults = type(params)()
    return type(params)(*(type(d)(v) for d, v in zip(defaults, params)))
