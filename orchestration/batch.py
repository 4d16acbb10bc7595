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

import numba
import numpy as np

from numba.np.unsafe.ndarray import to_fixed_tuple

from controllers.fourier_homing.model import N_COEFFICIENTS, fourier_law
from controllers.switching_homing.model import SwitchingParams, switching_law
from fmus.medusa_plant.model import MedusaParams
from fmus.thruster_power.model import PowerParams, blade_angle_terms
from orchestration.closed_loop import HomingSetup, make_loop_step, validate_initial_state, validate_setup

# law name -> (law, number of coefficients)
LAWS = {"fourier": (fourier_law, N_COEFFICIENTS), "switching": (switching_law, len(SwitchingParams._fields))}
BLOCK = 64


def _column_getter(n):
    """njit'd (w, j) -> (w[10, j], ..., w[10 + n - 1, j]): a law's coefficients as a fixed-length tuple,
    without creating an array view (which would cost reference counting in the inner loop)."""
    items = ", ".join(f"w[{10 + k} * BLOCK + j]" for k in range(n))
    namespace = {"BLOCK": BLOCK}
    exec(f"def column(w, j):\n    return ({items},)", namespace)
    return numba.njit(inline="always")(namespace["column"])


@lru_cache(maxsize=None)
def compiled_kernel(law_name, substeps):
    """The numba kernel for one law and one number of plant sub-steps, compiled on first use.

    substeps is a compile-time constant so that the inner loop over a block has no loop of
    unknown length inside and LLVM can vectorise it across trajectories.
    """
    law, n_coeffs = LAWS[law_name]
    loop_step = make_loop_step(law, jit=numba.njit(error_model="numpy", inline="always"))
    column = _column_getter(n_coeffs)

    @numba.njit(error_model="numpy")
    def run_block(ic, coeffs, setup, plant, power, out):
        """All n + 1 samples of BLOCK trajectories; ic (6, BLOCK), coeffs (n_coeffs, BLOCK), out (4, BLOCK)."""
        setup = HomingSetup(*(setup[:4] + (substeps,) + setup[5:]))
        angles = blade_angle_terms(power)
        # one work array of constant shape: rows 0-5 the state, 6-9 the costs, then the law's
        # coefficients. Constant strides let LLVM prove that the lanes j do not overlap, so it
        # vectorises the j loop across trajectories.
        w = np.empty((10 + n_coeffs) * BLOCK)
        w[: 6 * BLOCK] = ic.ravel()
        w[6 * BLOCK : 8 * BLOCK] = 0.0
        w[8 * BLOCK : 10 * BLOCK] = -1.0
        w[10 * BLOCK :] = coeffs.ravel()
        for i in range(setup.n_steps + 1):
            for j in range(BLOCK):
                s, c, _ = loop_step(
                    i,
                    (w[0 * BLOCK + j], w[1 * BLOCK + j], w[2 * BLOCK + j], w[3 * BLOCK + j], w[4 * BLOCK + j], w[5 * BLOCK + j]),
                    (w[6 * BLOCK + j], w[7 * BLOCK + j], w[8 * BLOCK + j], w[9 * BLOCK + j]),
                    column(w, j),
                    setup,
                    plant,
                    power,
                    angles,
                )
                w[0 * BLOCK + j], w[1 * BLOCK + j], w[2 * BLOCK + j], w[3 * BLOCK + j], w[4 * BLOCK + j], w[5 * BLOCK + j] = s
                w[6 * BLOCK + j], w[7 * BLOCK + j], w[8 * BLOCK + j], w[9 * BLOCK + j] = c
        out[:3] = w[6 * BLOCK : 9 * BLOCK].reshape(3, BLOCK)
        out[3] = w[9 * BLOCK : 10 * BLOCK] + 1.0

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
    if law not in LAWS:
        raise ValueError(f"law must be one of {sorted(LAWS)}, got {law!r}")
    validate_setup(setup, plant)
    ic = validate_initial_state(np.atleast_2d(ic))
    coeffs = np.atleast_2d(np.asarray(coeffs, dtype=float))
    if not np.all(np.isfinite(coeffs)):
        raise ValueError("law coefficients must be finite")
    if coeffs.shape[1] != LAWS[law][1]:
        raise ValueError(f"the {law} law takes {LAWS[law][1]} coefficients, got {coeffs.shape[1]}")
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
