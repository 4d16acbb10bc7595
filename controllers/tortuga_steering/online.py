"""Online steering optimisation of problem (11) (paper 2, section 3.5): NLopt's COBYLA started
from the LUT, and for comparison NLopt's SLSQP with analytic gradients and ISRES (global).

Every solver's answer is checked with the model (`within_tolerances`); `solve` never returns a worse
feasible V_g than its start: if the solver ends infeasible or lower, the start is returned and
the result says so.

Where numba is installed, the problem is compiled (`online_kernel.py`, from the model's own
functions: about 0.7 us per evaluation against 50 us of numpy on four angles) into C callbacks
that NLopt's C library calls directly (`nlopt_c`), so a solve makes no call back into Python;
SLSQP's gradients are central differences of it. Without numba: NLopt's Python binding on the
numpy problem and the model's analytic gradients. The compiled problem equals the numpy one to
rounding, where a solver's path may part (bench_tortuga counts how often).
"""

import time
from functools import lru_cache, partial
from pathlib import Path
from typing import NamedTuple

import nlopt
import numpy as np

from seacosim.fmus.tortuga_allocation.model import (
    TortugaParams,
    attenuations,
    attenuations_of,
    direction_error,
    hull_angles,
    manoeuvrability,
    positions,
    problem_gradients,
    tandem_angles,
    torque_at,
    velocity_gain,
    velocity_gains,
    wrap,
)
from seacosim import nlopt_c
from seacosim.jit import cached_kernel_module, jitable, numba_enabled, source_files

ALGORITHMS = {"cobyla": nlopt.LN_COBYLA, "slsqp": nlopt.LD_SLSQP, "isres": nlopt.GN_ISRES}
SEARCH_HALF_WIDTH = np.deg2rad(60.0)  # as the LUT: alpha_i within beta_d +- 60 deg
# how far a solution may overstep each constraint of `evaluate` (rad, rad, N m, N m, 1): NLopt's
# constraint tolerances, which a "feasible" solution meets
TOLERANCES = np.array([1e-9, 1e-9, 1e-6, 1e-6, 1e-9])


class Solution(NamedTuple):
    alpha: np.ndarray
    V_g: float
    feasible: bool
    improved: bool  # False: the solver did not beat its start and the start is returned
    evaluations: int
    seconds: float


@jitable
def problem(alpha, at, beta, rho_min, p, x, y):
    """(V_g, c) of problem (11) for alpha and its attenuations at: the objective and the
    constraints as c(alpha) <= 0, each bound of direction (eq. 7) and torque (eq. 8) apart so that
    every c_k is smooth, and rho (eq. 10). x, y: the thruster positions."""
    G_x, G_y = velocity_gains(alpha, at, p)
    err = direction_error(G_x, G_y, beta)
    gamma = torque_at(alpha, at, x, y, p)
    c = np.empty(5)
    c[0] = err - p.direction_tol
    c[1] = -err - p.direction_tol
    c[2] = gamma - p.gamma_d
    c[3] = -gamma - p.gamma_d
    c[4] = rho_min - manoeuvrability(alpha, at, beta, p)
    return velocity_gain(G_x, G_y, beta), c


@lru_cache(maxsize=64)
def geometry(p):
    """(x, y, theta, phi): positions, tandem and hull directions of data p."""
    return (*positions(p), tandem_angles(p), hull_angles(p))


@lru_cache(maxsize=1)
def _compiled():
    """The compiled `online_kernel` module, or None without numba."""
    try:
        numba = numba_enabled()
    except ImportError:  # an FMU host without numba: numpy
        return None
    from numba.np.unsafe.ndarray import to_fixed_tuple

    namespace = {"numba": numba, "np": np, "problem": problem, "attenuations_of": attenuations_of,
                 "TortugaParams": TortugaParams, "N_PARAMS": len(TortugaParams._fields),
                 "to_fixed_tuple": to_fixed_tuple}
    return cached_kernel_module(Path(__file__).with_name("online_kernel.py"), "online", namespace,
                                source_files(problem, wrap, TortugaParams), what="the steering problem (11)",
                                typical_s=30)


def evaluate(alpha, beta, rho_min, p):
    """(V_g, c) of problem (11) at alpha (`problem`)."""
    alpha = np.asarray(alpha, dtype=float)
    kernel = _compiled()
    if kernel is not None:
        v_g, c = kernel.evaluate(alpha, float(beta), float(rho_min), p, *geometry(p))
        return float(v_g), c
    x, y, _, _ = geometry(p)
    v_g, c = problem(alpha, attenuations(alpha, p), beta, rho_min, p, x, y)
    return float(v_g), c


def within_tolerances(alpha, beta, rho_min, p):
    """(V_g, whether every constraint of problem (11) holds to TOLERANCES)."""
    v_g, c = evaluate(alpha, beta, rho_min, p)
    return v_g, bool(np.all(c <= TOLERANCES))


GRADIENT_STEP = 1e-7  # rad, central differences of the compiled problem


def gradients(alpha, beta, rho_min, p):
    """Gradients of -V_g and of each row of `evaluate`'s c: central differences of the compiled
    problem where numba is installed, else the model's analytic gradients."""
    kernel = _compiled()
    if kernel is not None:
        return kernel.gradients(np.asarray(alpha, dtype=float), float(beta), float(rho_min), p, *geometry(p),
                                GRADIENT_STEP)
    dV_g, d_err, d_torque, d_rho = problem_gradients(alpha, beta, p)
    return -dV_g, np.array([d_err, -d_err, d_torque, -d_torque, -d_rho])


def solve(beta, rho_min, start, *, p=TortugaParams(), algorithm="cobyla", xtol=1e-7, maxeval=2000, maxtime=None,
          seed=0):
    """Maximise V_g over alpha subject to problem (11)'s constraints, from `start` (rad).

    The direction constraint is eq. 7's equality (to NLopt's tolerance): p.direction_tol is the
    slack a finite grid needs, which the LUT's start is held to, and which continuous angles do
    not need (with it, the solver trades direction for speed)."""
    start = beta + wrap(np.asarray(start, dtype=float) - beta)  # the branch of each angle nearest beta_d
    grid, p = p, p._replace(direction_tol=0.0)
    t0 = time.perf_counter()
    lower = beta - SEARCH_HALF_WIDTH - np.pi * (algorithm != "isres")
    upper = beta + SEARCH_HALF_WIDTH + np.pi * (algorithm != "isres")
    settings = dict(lower=lower, upper=upper, xtol=xtol, maxeval=maxeval, maxtime=maxtime,
                    population=300 if algorithm == "isres" else None, seed=seed if algorithm == "isres" else None)
    kernel = _compiled()
    run = partial(_optimise_compiled, kernel) if kernel is not None and nlopt_c.available() else _optimise_python
    # ISRES searches the LUT's box, beta_d +- 60 deg, which a LUT entry of a neighbouring
    # beta_d may leave: NLopt refuses a start outside its bounds
    alpha, count = run(ALGORITHMS[algorithm], np.clip(start, lower, upper), beta, rho_min, p, **settings)
    if alpha is None:  # NLopt failed (round-off limited, say): the start stands
        alpha = start
    v_g, ok = within_tolerances(alpha, beta, rho_min, p)
    v0, ok0 = within_tolerances(start, beta, rho_min, grid)
    if (not ok and ok0) or (ok and ok0 and v_g < v0):
        return Solution(start, float(v0), bool(ok0), False, count, time.perf_counter() - t0)
    return Solution(alpha, float(v_g), bool(ok), bool(ok), count, time.perf_counter() - t0)


def _optimise_compiled(kernel, algorithm, start, beta, rho_min, p, lower, upper, xtol, maxeval, maxtime, population,
                       seed):
    """(alpha, evaluations) of NLopt's C library on the kernel's C callbacks; alpha None on failure."""
    data = kernel.problem_data(beta, rho_min, GRADIENT_STEP, *geometry(p), p)
    gradient = algorithm == nlopt.LD_SLSQP
    objective = kernel.objective_with_gradient if gradient else kernel.objective
    constraints = kernel.constraints_with_gradient if gradient else kernel.constraints
    alpha = np.array(start, dtype=float)
    code = nlopt_c.minimise(algorithm, alpha, objective.address, constraints.address, TOLERANCES / 10, data,
                            np.full(alpha.size, lower, dtype=float), np.full(alpha.size, upper, dtype=float), xtol,
                            maxeval, maxtime, population, seed)
    return (alpha if code > 0 else None), int(data[kernel.COUNT])


def _optimise_python(algorithm, start, beta, rho_min, p, lower, upper, xtol, maxeval, maxtime, population,
                     seed):
    """(alpha, evaluations) of NLopt's Python binding on `evaluate` (compiled where numba is,
    else numpy); alpha None on failure."""
    opt = nlopt.opt(algorithm, start.size)
    count = [0]
    last = {}

    def at(alpha):  # NLopt asks for objective and constraints at the same point: evaluate once
        key = alpha.tobytes()
        if key not in last:
            count[0] += 1
            last.clear()
            last[key] = evaluate(alpha, beta, rho_min, p)
        return last[key]

    def f(alpha, grad):
        if grad.size:
            grad[:] = gradients(alpha, beta, rho_min, p)[0]
        return -at(alpha)[0]

    def g(result, alpha, grad):
        result[:] = at(alpha)[1]
        if grad.size:
            grad[:] = gradients(alpha, beta, rho_min, p)[1]

    opt.set_min_objective(f)
    opt.add_inequality_mconstraint(g, list(TOLERANCES / 10))
    opt.set_lower_bounds(lower)
    opt.set_upper_bounds(upper)
    opt.set_xtol_abs(xtol)
    opt.set_maxeval(maxeval)
    if maxtime:
        opt.set_maxtime(maxtime)
    if population:
        nlopt.srand(seed)
        opt.set_population(population)
    try:
        return opt.optimize(start), count[0]
    except (nlopt.RoundoffLimited, RuntimeError, ValueError):
        return None, count[0]
