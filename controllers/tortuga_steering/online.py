"""Online steering optimisation of problem (11) (paper 2, section 3.5): NLopt's COBYLA started
from the LUT, and for comparison NLopt's SLSQP with analytic gradients and ISRES (global).

Every solver's answer is checked with the model (`within_tolerances`); `solve` never returns a worse
feasible V_g than its start: if the solver ends infeasible or lower, the start is returned and
the result says so.
"""

import time
from typing import NamedTuple

import nlopt
import numpy as np

from ...fmus.tortuga_allocation.model import (
    TortugaParams,
    attenuations,
    direction_error,
    manoeuvrability,
    problem_gradients,
    torque,
    velocity_gain,
    velocity_gains,
    wrap,
)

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


def evaluate(alpha, beta, rho_min, p):
    """(V_g, c) of problem (11): the objective and the constraints as c(alpha) <= 0, each bound of
    direction (eq. 7) and torque (eq. 8) apart so that every c_k is smooth, and rho (eq. 10)."""
    at = attenuations(alpha, p)
    G_x, G_y = velocity_gains(alpha, at, p)
    err = direction_error(G_x, G_y, beta)
    gamma = torque(alpha, at, p)
    c = np.array([err - p.direction_tol, -err - p.direction_tol, gamma - p.gamma_d, -gamma - p.gamma_d,
                  rho_min - manoeuvrability(alpha, at, beta, p)])
    return float(velocity_gain(G_x, G_y, beta)), c


def within_tolerances(alpha, beta, rho_min, p):
    """(V_g, whether every constraint of problem (11) holds to TOLERANCES)."""
    v_g, c = evaluate(alpha, beta, rho_min, p)
    return v_g, bool(np.all(c <= TOLERANCES))


def gradients(alpha, beta, p):
    """Analytic gradients of -V_g and of each row of `evaluate`'s c, from the model."""
    dV_g, d_err, d_torque, d_rho = problem_gradients(alpha, beta, p)
    return -dV_g, np.array([d_err, -d_err, d_torque, -d_torque, -d_rho])


def solve(beta, rho_min, start, p=TortugaParams(), algorithm="cobyla", xtol=1e-7, maxeval=2000, maxtime=None,
          seed=0):
    """Maximise V_g over alpha subject to problem (11)'s constraints, from `start` (rad).

    The direction constraint is eq. 7's equality (to NLopt's tolerance): p.direction_tol is the
    slack a finite grid needs, which the LUT's start is held to, and which continuous angles do
    not need (with it, the solver trades direction for speed)."""
    start = beta + wrap(np.asarray(start, dtype=float) - beta)  # the branch of each angle nearest beta_d
    grid, p = p, p._replace(direction_tol=0.0)
    t0 = time.perf_counter()
    opt = nlopt.opt(ALGORITHMS[algorithm], start.size)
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
            grad[:] = gradients(alpha, beta, p)[0]
        return -at(alpha)[0]

    def g(result, alpha, grad):
        result[:] = at(alpha)[1]
        if grad.size:
            grad[:] = gradients(alpha, beta, p)[1]

    opt.set_min_objective(f)
    opt.add_inequality_mconstraint(g, list(TOLERANCES / 10))
    lower = beta - SEARCH_HALF_WIDTH - np.pi * (algorithm != "isres")
    upper = beta + SEARCH_HALF_WIDTH + np.pi * (algorithm != "isres")
    opt.set_lower_bounds(lower)
    opt.set_upper_bounds(upper)
    opt.set_xtol_abs(xtol)
    opt.set_maxeval(maxeval)
    if maxtime:
        opt.set_maxtime(maxtime)
    if algorithm == "isres":
        nlopt.srand(seed)
        opt.set_population(300)
    try:
        # ISRES searches the LUT's box, beta_d +- 60 deg, which a LUT entry of a neighbouring
        # beta_d may leave: NLopt refuses a start outside its bounds
        alpha = opt.optimize(np.clip(start, lower, upper))
    except (nlopt.RoundoffLimited, RuntimeError, ValueError):
        alpha = start
    v_g, ok = within_tolerances(alpha, beta, rho_min, p)
    v0, ok0 = within_tolerances(start, beta, rho_min, grid)
    if (not ok and ok0) or (ok and ok0 and v_g < v0):
        return Solution(start, float(v0), bool(ok0), False, count[0], time.perf_counter() - t0)
    return Solution(alpha, float(v_g), bool(ok), bool(ok), count[0], time.perf_counter() - t0)
