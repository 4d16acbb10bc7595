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
BLOCK = 8


@lru_cache(maxsize=None)
def compiled_kernel(law_name):
    """The numba kernel for one law, compiled on first use."""
    law, n_coeffs = LAWS[law_name]
    loop_step = make_loop_step(law, jit=numba.njit(error_model="numpy", inline="always"))

    @numba.njit(error_model="numpy")
    def run_block(ic, coeffs, setup, plant, power, out):
        """All n + 1 samples of up to BLOCK trajectories; out[j] = J_ISE, J_E, i_first, i_stay."""
        m = ic.shape[0]
        angles = blade_angle_terms(power)
        state = np.empty((BLOCK, 6))
        costs = np.zeros((BLOCK, 4))
        state[:m] = ic
        costs[:, 2:] = -1.0
        for i in range(setup.n_steps + 1):
            for j in range(m):
                # a tuple, not an array view: fixed length lets LLVM unroll the harmonics
                theta = to_fixed_tuple(coeffs[j], n_coeffs)
                s, c, _ = loop_step(
                    i,
                    (state[j, 0], state[j, 1], state[j, 2], state[j, 3], state[j, 4], state[j, 5]),
                    (costs[j, 0], costs[j, 1], costs[j, 2], costs[j, 3]),
                    theta,
                    setup,
                    plant,
                    power,
                    angles,
                )
                for k in range(6):
                    state[j, k] = s[k]
                for k in range(4):
                    costs[j, k] = c[k]
        out[:, :3] = costs[:m, :3]
        out[:, 3] = costs[:m, 3] + 1.0

    @numba.njit(parallel=True)
    def kernel(ic, coeffs, setup, plant, power, out):
        n = ic.shape[0]
        for b in numba.prange((n + BLOCK - 1) // BLOCK):
            lo = b * BLOCK
            hi = min(n, lo + BLOCK)
            run_block(ic[lo:hi], coeffs[lo:hi], setup, plant, power, out[lo:hi])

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
    ic = np.ascontiguousarray(np.broadcast_to(ic, (n, 6)))
    coeffs = np.ascontiguousarray(np.broadcast_to(coeffs, (n, coeffs.shape[1])))
    out = np.empty((n, 4))
    compiled_kernel(law)(ic, coeffs, typed(setup), typed(plant), typed(power), out)
    return out


def typed(params):
    """Cast a parameter tuple to its declared field types, so numba compiles one signature."""
    defaults = type(params)()
    return type(params)(*(type(d)(v) for d, v in zip(defaults, params)))
