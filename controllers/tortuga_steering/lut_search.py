"""Brute-force search of the Tortuga steering look-up table (paper 2, section 3.4).

For each beta_d every alpha_i runs over beta_d +- 60 deg on a grid (1 deg: 121^4 = 2.1e8
configurations), and the best V_g (eq. 6) that meets the direction (eq. 7), torque (eq. 8) and
manoeuvrability (eq. 10) constraints is kept for each rho_min. The model's quantities are sums
of one-angle terms and of two-angle interaction terms, so the search tabulates those terms
with the model's own functions (`fmus/tortuga_allocation/model.py`) and a numba kernel sums
table entries, parallel over alpha_1. The winners are re-checked with the model itself.
"""

import numpy as np

from seacosim.fmus.tortuga_allocation.model import (
    N_THRUSTERS,
    TortugaParams,
    feasible,
    gain_over_vectored,
    hull_angles,
    hull_attenuation,
    pair_attenuation,
    positions,
    tandem_angles,
)
from seacosim.jit import describe_compiles, numba_enabled
from seacosim.progress import bar
from seacosim.controllers.tortuga_steering.lut import BETAS_DEG, RHO_MINS

numba = numba_enabled()
describe_compiles(__name__, "the LUT search", 20)
FINE_STEP_DEG = 1.0  # the paper's grid, where a coarser one finds no feasible configuration


def terms(beta, grid, p):
    """The one- and two-angle tables of the search at beta_d over `grid` (angles, rad).

    one[i, k, a]: for thruster i at grid[a], k = cos, sin, moment arm D_i, cos(alpha - beta),
    |sin(alpha - beta)|, hull attenuation, |sin|, |cos| (the last two for eq. 9's readings of rho). pair[i, j, a, b]: attenuation of T_i (at grid[a]) by
    T_j (at grid[b]).
    """
    x, y = positions(p)
    theta, phi = tandem_angles(p), hull_angles(p)
    one = np.empty((N_THRUSTERS, 8, grid.size))
    for i in range(N_THRUSTERS):
        one[i] = [np.cos(grid), np.sin(grid), x[i] * np.sin(grid) - y[i] * np.cos(grid),
                  np.cos(grid - beta), np.abs(np.sin(grid - beta)), hull_attenuation(grid, phi[i], p),
                  np.abs(np.sin(grid)), np.abs(np.cos(grid))]
    pair = np.zeros((N_THRUSTERS, N_THRUSTERS, grid.size, grid.size))
    for i in range(N_THRUSTERS):
        for j in range(N_THRUSTERS):
            if i != j:
                pair[i, j] = pair_attenuation(grid[:, None], grid[None, :], theta[i, j], p)
    return one, pair


@numba.njit(parallel=True, cache=True)
def _search(one, pair, beta, rho_mins, D_u, D_v, f_max, gamma_d, tol, reading):
    n = one.shape[2]
    n_rho = rho_mins.size
    best = np.full((n, n_rho), -np.inf)
    where = np.zeros((n, n_rho, 3), dtype=np.int64)
    cb, sb = np.cos(beta), np.sin(beta)
    D_l = 1.0 / (cb * cb / D_u + sb * sb / D_v)
    D_t = 1.0 / (sb * sb / D_u + cb * cb / D_v)
    for a in numba.prange(n):
        idx = np.empty(4, dtype=np.int64)
        idx[0] = a
        for b in range(n):
            idx[1] = b
            for c in range(n):
                idx[2] = c
                for d in range(n):
                    idx[3] = d
                    G_x = 0.0
                    G_y = 0.0
                    moment = 0.0
                    along = 0.0
                    across = 0.0
                    gl_x = 0.0
                    gl_y = 0.0
                    for i in range(4):
                        at = 1.0 - one[i, 5, idx[i]]
                        for j in range(4):
                            if j != i:
                                at -= pair[i, j, idx[i], idx[j]]
                        G_x += at * one[i, 0, idx[i]]
                        G_y += at * one[i, 1, idx[i]]
                        moment += at * one[i, 2, idx[i]]
                        along += at * one[i, 3, idx[i]]
                        across += abs(at * one[i, 4, idx[i]])
                        gl_x += abs(at) * one[i, 6, idx[i]]
                        gl_y += abs(at) * one[i, 7, idx[i]]
                    G_x /= D_u
                    G_y /= D_v
                    err = np.arctan2(G_y, G_x) - beta
                    err -= 2.0 * np.pi * np.floor((err + np.pi) / (2.0 * np.pi))
                    if abs(err) > tol or abs(f_max * moment) > gamma_d:
                        continue
                    v_g = G_x * cb + G_y * sb
                    if reading == 0:
                        rho = (across / D_t) / (along / D_l)
                    else:  # eq. 9 as printed (1) or with '-' (2)
                        sign = 1.0 if reading == 1 else -1.0
                        rho = abs(gl_x / D_u * abs(cb) + sign * gl_y / D_v * abs(sb)) / v_g
                    for k in range(n_rho):
                        if rho >= rho_mins[k] and v_g > best[a, k]:
                            best[a, k] = v_g
                            where[a, k, 0] = b
                            where[a, k, 1] = c
                            where[a, k, 2] = d
    return best, where


def best_configurations(beta, rho_mins=RHO_MINS, step_deg=1.0, p=TortugaParams()):
    """{rho_min: (alpha (4,), V_g)} of the brute-force search at beta_d (rad); None if infeasible."""
    grid = beta + np.deg2rad(np.arange(-60.0, 60.0 + step_deg / 2, step_deg))
    one, pair = terms(beta, grid, p)
    best, where = _search(one, pair, beta, np.asarray(rho_mins, dtype=float), p.D_u, p.D_v, p.f_max,
                          p.gamma_d, p.direction_tol, int(p.rho_reading))
    result = {}
    for k, rho_min in enumerate(rho_mins):
        a = int(np.argmax(best[:, k]))
        if not np.isfinite(best[a, k]):
            result[float(rho_min)] = None
            continue
        alpha = grid[[a, *where[a, k]]]
        v_g, ok = feasible(alpha, beta, rho_min, p)
        if not ok:  # on a constraint's boundary the kernel's and numpy's rounding may differ
            slack = p._replace(direction_tol=p.direction_tol * (1 + 1e-9), gamma_d=p.gamma_d * (1 + 1e-9))
            v_g, ok = feasible(alpha, beta, rho_min - 1e-12, slack)
        if not ok:  # the kernel and the model must agree
            raise AssertionError(f"brute force and model disagree at beta {beta}, rho_min {rho_min}: {alpha}")
        result[float(rho_min)] = (alpha, float(v_g))
    return result


def generate(step_deg=1.0, *, p=TortugaParams(), betas_deg=BETAS_DEG, rho_mins=RHO_MINS, progress=True, fill=True):
    """The LUT over beta_d in [0, 90] deg and rho_min: a dict of arrays (see `save`). With
    `fill`, a cell with no feasible configuration on the grid is filled and named in the table's
    "filled" list: first a search of that beta_d on the 1-degree grid, then `fill_cell`;
    without, it stays NaN."""
    n_b, n_r = len(betas_deg), len(rho_mins)
    alpha = np.full((n_b, n_r, N_THRUSTERS), np.nan)
    v_g = np.full((n_b, n_r), np.nan)
    for k, beta_deg in enumerate(bar(betas_deg, show=progress, desc="LUT beta_d", unit="beta")):
        beta = np.deg2rad(beta_deg)
        for r, (rho_min, found) in enumerate(best_configurations(beta, rho_mins, step_deg, p).items()):
            if found is not None:
                alpha[k, r], v_g[k, r] = found
    filled = []
    for k in sorted(set(np.nonzero(np.isnan(v_g))[0])) if fill else ():  # a finer grid first: the paper's 1 deg
        missing = [r for r in range(n_r) if np.isnan(v_g[k, r])]
        if step_deg > FINE_STEP_DEG:
            finer = best_configurations(np.deg2rad(betas_deg[k]), [rho_mins[r] for r in missing], FINE_STEP_DEG, p)
            for r, found in zip(missing, finer.values()):
                if found is not None:
                    alpha[k, r], v_g[k, r] = found
                    filled.append((float(betas_deg[k]), float(rho_mins[r]),
                                   f"none on the {step_deg:g}-degree grid: filled by the {FINE_STEP_DEG:g}-degree search"))
    for k, r in zip(*np.nonzero(np.isnan(v_g))) if fill else ():
        found, how = fill_cell(alpha, v_g, np.asarray(betas_deg, float), k, r, rho_mins[r], p)
        filled.append((float(betas_deg[k]), float(rho_mins[r]), how))
        if found is not None:
            alpha[k, r], v_g[k, r] = found
    gain, lp_gain, realised = (np.full((n_b, n_r), np.nan) for _ in range(3))
    for k, r in zip(*np.nonzero(np.isfinite(v_g))):
        gain[k, r], lp_gain[k, r], realised[k, r] = gain_over_vectored(alpha[k, r], np.deg2rad(betas_deg[k]), p)
    return {"beta_deg": np.asarray(betas_deg, float), "rho_min": np.asarray(rho_mins, float), "alpha": alpha,
            "V_g": v_g, "gain": gain, "lp_gain": lp_gain, "realised_gain": realised, "step_deg": np.float64(step_deg),
            "params": np.array(p, dtype=float), "param_names": np.array(TortugaParams._fields),
            "filled": np.array([f"beta_d {b:g} deg, rho_min {r:g}: {how}" for b, r, how in filled])}


def fill_cell(alpha, v_g, betas_deg, k, r, rho_min, p):
    """((alpha, V_g), how) for a cell even the 1-degree grid left empty: a local search, the online
    COBYLA (`online.solve`) started from each found configuration of the same rho_min at the
    other beta_d, rotated by the difference of beta_d, nearest first; the best feasible answer.
    (None, how) if none is feasible."""
    from seacosim.controllers.tortuga_steering.online import solve

    beta = np.deg2rad(betas_deg[k])
    best = None
    for other in sorted(np.flatnonzero(np.isfinite(v_g[:, r])), key=lambda j: abs(betas_deg[j] - betas_deg[k])):
        start = alpha[other, r] + (beta - np.deg2rad(betas_deg[other]))
        result = solve(beta, rho_min, start, p=p)
        if result.feasible and feasible(result.alpha, beta, rho_min, p)[1] and (best is None or result.V_g > best[1]):
            best = (np.asarray(result.alpha), float(result.V_g))
    if best is None:
        return None, "no feasible configuration on the grids, nor by COBYLA from the other rows: left empty"
    return best, "no feasible configuration on the grids: filled by COBYLA from the other rows, rotated"
