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

import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np

from seacosim.conventions import saturate
from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions, step, thrusters_working
from seacosim.fmus.thruster_power.model import PowerParams, blade_angle_terms, vehicle_power
from seacosim.jit import cached_kernel_module, numba_enabled, source_files
from seacosim.orchestration.homing.closed_loop import HomingSetup, make_loop_stages, validate_initial_state, validate_setup
from seacosim.orchestration.homing.laws import LAWS, homing_law

numba = numba_enabled()

BLOCK = 64
KERNEL_TEMPLATE = Path(__file__).with_name("batch_kernel.py")


def _row_getter(first, n):
    """njit'd (w, j) -> (w[first * BLOCK + j], ..., w[(first + n - 1) * BLOCK + j]): n rows of
    lane j as a fixed-length tuple, without creating an array view."""
    items = ", ".join(f"w[{first + k} * BLOCK + j]" for k in range(n))
    namespace = {"BLOCK": BLOCK, "__name__": __name__}  # an importable module, for numba's cache
    exec(f"def rows(w, j):\n    return ({items},)", namespace)
    return numba.njit(inline="always")(namespace["rows"])


# rows of the work array of a block
STATE, OLD, COSTS, COMMANDS, COEFFS = 0, 6, 12, 16, 18


@lru_cache(maxsize=None)
def compiled_kernel(law_name, substeps):
    """The numba kernel for one law and one number of plant sub-steps (`batch_kernel.py`),
    compiled on first use and cached on disk, so that later processes load it in about a second.

    substeps is a compile-time constant so that the loops over a block have no loop of unknown
    length inside and LLVM can vectorise them across trajectories.
    """
    law, n_coeffs = LAWS[law_name]
    # numba prunes vehicle_power's `if` on the constants account_block is given, and a pedantic
    # check of its own then warns of a variable out of scope: nothing for a user to do
    warnings.filterwarnings("ignore", category=numba.core.errors.NumbaIRAssumptionWarning,
                            module=r".*seacosim_kernel_batch_")  # the copied kernel file
    jit = numba.njit(error_model="numpy", inline="always")
    control, account, advance = make_loop_stages(law, jit)
    namespace = dict(
        numba=numba, np=np, HomingSetup=HomingSetup, PlantConditions=PlantConditions, blade_angle_terms=blade_angle_terms,
        thrusters_working=thrusters_working, BLOCK=BLOCK,
        STATE=STATE, OLD=OLD, COSTS=COSTS, COMMANDS=COMMANDS, COEFFS=COEFFS,
        control=control, account=account, advance=advance, n_coeffs=n_coeffs, substeps=substeps,
        coeffs_of=_row_getter(COEFFS, n_coeffs), state_of=_row_getter(STATE, 6),
        old_state_of=_row_getter(OLD, 6), costs_of=_row_getter(COSTS, 4),
    )
    # the files whose functions the kernel inlines: a change to any of them is a new cache entry
    sources = source_files(law, make_loop_stages, step, vehicle_power, saturate, _row_getter)
    return cached_kernel_module(KERNEL_TEMPLATE, f"batch_{law_name}_{substeps}", namespace, sources,
                                what=f"the batch engine for the {law_name} law"
                                + ("" if substeps == 1 else f", {substeps} sub-steps"), typical_s=60).kernel


def simulate_batch(law, ic, coeffs, *, setup=HomingSetup(), plant=MedusaParams(), power=PowerParams()):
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
    setup = typed(setup)
    compiled_kernel(law, int(setup.conditions.substeps))(
        _blocks(ic, n), _blocks(coeffs, n), setup._replace(conditions=0), setup.conditions, typed(plant), typed(power),
        out
    )
    return out.transpose(0, 2, 1).reshape(-1, 4)[:n]


def _blocks(rows, n):
    """(n, k) rows, broadcast and padded with copies of the last, as (n_blocks, k, BLOCK)."""
    rows = np.broadcast_to(rows, (n, rows.shape[1]))
    n_blocks = -(-n // BLOCK)
    padded = np.concatenate([rows, np.repeat(rows[-1:], n_blocks * BLOCK - n, axis=0)])
    return np.ascontiguousarray(padded.reshape(n_blocks, BLOCK, -1).transpose(0, 2, 1))


def typed(params):
    """Cast a parameter tuple (and the tuples it holds) to its declared field types, so numba
    compiles one signature."""
    defaults = type(params)()
    return type(params)(*(typed(v) if isinstance(d, tuple) else type(d)(v) for d, v in zip(defaults, params)))
