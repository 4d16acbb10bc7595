"""MPC baseline of paper 1 (section 4.3): a 60 s prediction window sampled every 1 s, cost
(1 - lambda) ISE + lambda E over the window (eqs. 19-21 on the window), command bounds
[a_min, a_max]; the first 10 s of the optimal sequence are applied, then the problem is solved
again. The prediction is the project's own plant and power model (`fmus/medusa_plant/model.py`,
`fmus/thruster_power/model.py`), compiled by numba as in the batch engine where numba is
installed (plain numpy otherwise; an FMU carries it compiled ahead of time,
`ahead_of_time_exports`); the optimiser is scipy's L-BFGS-B with box bounds, its
gradient by central differences, each pair run from the nominal run's state at its sample
(`prediction_kernel.gradient`).
"""

from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.optimize import minimize

from seacosim import ahead_of_time
from seacosim.conventions import FAILED_PORT, FAILED_STARBOARD, saturate
from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions, step
from seacosim.fmus.thruster_power.model import PowerParams, blade_angle_terms, vehicle_power
from seacosim.jit import cached_kernel_module, jitable, numba_enabled, source_files
from seacosim.parameters import param


class MpcSettings(NamedTuple):
    lam: param("1", "weighting factor of (1 - lambda) ISE + lambda E over the window", 0.0, 1.0) = 0.05
    # a plan's cost grows with the window (60 s: 0.7 s, 600 s: 32 s): five times the paper's is the bound
    window: param("s", "prediction window (paper: 60 s)", 1.0, 300.0) = 60.0
    sample: param("s", "command sample time, one command per sample (paper: 1 s)", 0.1) = 1.0
    applied: param("s", "part of the optimal sequence applied before the next solve (paper: 10 s)", 0.1) = 10.0
    dT: float = 0.1  # s, integration step of the prediction (the plant's)
    x_r: float = 0.0
    y_r: float = 0.0
    failed_thruster: int = FAILED_STARBOARD


@jitable
def _window_samples(s0, ise0, energy0, commands, first, last, settings, plant, power):
    """The prediction (eqs. 18-21 on the window) over samples first .. last - 1: the state (a
    6-tuple) and the sums ISE and E at sample `last`, from their values s0, ise0, energy0 at
    sample `first`.

    commands[k] is the command of sample k: a number, or a row of m commands for m sequences at
    once (numpy, no numba), which gives m states and sums."""
    angles = blade_angle_terms(power)
    failed = settings.failed_thruster
    conditions = PlantConditions(1, failed, 0.0, 0.0, 0.0)
    dT = settings.dT
    alive_p = 1.0 * (failed != FAILED_PORT)
    alive_s = 1.0 * (failed != FAILED_STARBOARD)
    s, ise, energy = s0, ise0, energy0  # not the parameters themselves: numba inlines this function
    for k in range(first, last):
        a = saturate(commands[k], plant.a_min, plant.a_max)
        a_p = a * alive_p
        a_s = a * alive_s
        for _ in range(int(round(settings.sample / dT))):
            dx = s[0] - settings.x_r
            dy = s[1] - settings.y_r
            ise += (dx * dx + dy * dy) * dT
            energy += vehicle_power(a_p, a_s, s[3], s[5], alive_p, alive_s, power, angles) * dT
            s = step(s, a_p, a_s, 0.0, dT, conditions, plant)
    return s, ise, energy


@jitable
def _window_objective(ise, energy, lam):
    """(1 - lambda) ISE + lambda E."""
    return (1.0 - lam) * ise + lam * energy


@jitable
def _window_cost(state, commands, settings, plant, power):
    """The objective of the working thruster driven by `commands` over the window (one cost, or
    m for m sequences in numpy)."""
    s = (state[0], state[1], state[2], state[3], state[4], state[5])
    _, ise, energy = _window_samples(s, 0.0, 0.0, commands, 0, commands.shape[0], settings, plant, power)
    return _window_objective(ise, energy, settings.lam)


def _numpy_gradient(state, commands, settings, plant, power, h):
    """Central differences, the 2 n perturbed sequences stepped side by side by numpy."""
    n = commands.shape[0]
    sequences = commands[:, None] + h * np.hstack([np.eye(n), -np.eye(n)])
    costs = _window_cost(state, sequences, settings, plant, power)
    return (costs[:n] - costs[n:]) / (2 * h)


AHEAD_OF_TIME = "mpc_prediction"  # the compiled module an FMU carries (ahead_of_time.py)


def _kernel(numba):
    """The prediction kernel compiled by numba, cached on disk (`prediction_kernel.py`)."""
    # the files whose functions the prediction inlines: a change to any is a new cache entry
    return cached_kernel_module(Path(__file__).with_name("prediction_kernel.py"), "mpc",
                                {"numba": numba, "np": np, "window_cost": _window_cost,
                                 "window_samples": _window_samples, "window_objective": _window_objective},
                                source_files(_window_cost, step, vehicle_power, saturate), what="the MPC prediction",
                                typical_s=60)


def _compiled():
    """(cost, gradient): an FMU's module compiled ahead of time where it carries one this CPU
    runs, else numba's where it is installed (0.06 s a plan from chi0w), else numpy."""
    kernel = ahead_of_time.load(AHEAD_OF_TIME)
    if kernel is not None:
        return kernel.cost, kernel.gradient
    try:
        kernel = _kernel(numba_enabled())
    except ImportError:  # a host without numba, or inside an FMU
        return _window_cost, _numpy_gradient
    return kernel.cost, kernel.gradient


def ahead_of_time_exports():
    """(exports, what, numpy slowdown, source files) of the prediction for `ahead_of_time.compile_kernel`."""
    numba = numba_enabled()
    from numba import types, typeof

    kernel = _kernel(numba)
    array = types.float64[:]
    arguments = (array, array, typeof(MpcSettings(failed_thruster=FAILED_STARBOARD)), typeof(MedusaParams()),
                 typeof(PowerParams()))
    exports = {"cost": (kernel.cost.py_func, types.float64(*arguments)),
               "gradient": (kernel.gradient.py_func, array(*arguments, types.float64))}
    sources = [Path(__file__).with_name("prediction_kernel.py"), *source_files(_window_cost, step, vehicle_power,
                                                                                saturate)]
    return exports, "MPC prediction", "about 20x", sources


_COST, _GRADIENT = _compiled()


def plan(state, settings, start=None, plant=MedusaParams(), power=PowerParams()):
    """The optimal command sequence over the window from `state` (one command per sample)."""
    n = int(round(settings.window / settings.sample))
    state = np.asarray(state, dtype=float)
    # the problem is not convex: start from the warm start and from a constant command (not 0,
    # which is a stationary point of F = K |a| a), keep the best
    starts = [np.full(n, min(plant.a_max, level)) for level in (45.0,)]
    if start is not None:
        starts.append(np.asarray(start, dtype=float))
    settings = settings._replace(failed_thruster=int(settings.failed_thruster))
    args = (settings, plant, power)
    best = None
    for x0 in starts:
        scale = max(1.0, _COST(state, x0, *args))  # well-conditioned for L-BFGS-B
        result = minimize(
            lambda a: _COST(state, a, *args) / scale,
            x0,
            jac=lambda a: _GRADIENT(state, a, *args, 1e-4) / scale,
            method="L-BFGS-B",
            bounds=[(plant.a_min, plant.a_max)] * n,
            options={"maxiter": 200},
        )
        cost = _COST(state, result.x, *args)
        if best is None or cost < best[0]:
            best = (cost, result.x)
    return np.clip(best[1], plant.a_min, plant.a_max)


def shifted(previous, settings):
    """A warm start for the next solve: the previous plan moved on by the applied part."""
    k = int(round(settings.applied / settings.sample))
    return np.concatenate([previous[k:], np.repeat(previous[-1:], k)])
