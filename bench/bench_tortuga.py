"""Tortuga steering, measured side by side in one run:

1. LUT seconds per beta_d: the numba brute force over 121^4 configurations (1-degree grid)
   against a plain numpy evaluation of the same grid with the model's functions (timed on a
   slice of alpha_1 values and scaled to the whole grid, said so in the output);
2. median milliseconds per solve and feasible fraction for COBYLA and SLSQP on the same 100
   random (beta_d, rho_min) problems started from the LUT, and ISRES on the first 10 of them
   (3 s time limit each).
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402

from seacosim.controllers.tortuga_steering import lut, lut_search, online  # noqa: E402
from seacosim.controllers.tortuga_steering.online import solve  # noqa: E402
from seacosim.fmus.tortuga_allocation.model import TortugaParams, feasible  # noqa: E402

P = TortugaParams()


def lut_seconds(beta):
    lut_search.best_configurations(beta, p=P)  # compile
    t0 = time.perf_counter()
    lut_search.best_configurations(beta, p=P)
    return time.perf_counter() - t0


def numpy_seconds(beta, slices=3):
    """The same 1-degree grid through model.feasible, for `slices` values of alpha_1, scaled."""
    grid = beta + np.deg2rad(np.arange(-60.0, 60.5, 1.0))
    rest = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), axis=-1).reshape(-1, 3)
    t0 = time.perf_counter()
    for a1 in grid[:slices]:
        alpha = np.hstack([np.full((rest.shape[0], 1), a1), rest])
        feasible(alpha, beta, 0.2, P)
    return (time.perf_counter() - t0) * grid.size / slices


def solver_stats(algorithm, problems, table, **options):
    times, ok, objectives = [], 0, []
    for beta, rho in problems:
        result = solve(beta, rho, lut.lookup(table, beta, rho), p=P, algorithm=algorithm, **options)
        times.append(result.seconds)
        ok += result.feasible
        objectives.append(result.V_g)
    return 1e3 * float(np.median(times)), ok / len(problems), np.array(objectives)


def numpy_path():
    """The online solver without its compiled problem: what a host without numba runs."""
    compiled = online._compiled
    online._compiled = lambda: None
    return compiled


def main():
    beta = np.deg2rad(30.0)
    fast, slow = lut_seconds(beta), numpy_seconds(beta)
    table = lut.load()
    rng = np.random.default_rng(2024)
    problems = [(rng.uniform(-np.pi, np.pi), rng.uniform(0.2, 1.0)) for _ in range(100)]
    print(f"machine: {describe()}")
    print(f"LUT, beta_d = 30 deg, 121^4 configurations: numba brute force {fast:.2f} s; plain numpy "
          f"(model.feasible, 3 of 121 alpha_1 slices, scaled) {slow:.1f} s; ratio {slow / fast:.0f}x "
          f"(paper: 20 min in C++)")
    runs = (("cobyla", {}, problems), ("slsqp", {}, problems), ("isres", {"maxtime": 3.0, "maxeval": 10**7}, problems[:10]))
    compiled = {name: solver_stats(name, subset, table, **options) for name, options, subset in runs}
    restore = numpy_path()
    plain = {name: solver_stats(name, subset, table, **options) for name, options, subset in runs[:2]}
    online._compiled = restore
    for name, _, subset in runs:
        ms, fraction, objectives = compiled[name]
        line = f"  {name:6s} on {len(subset):3d} problems: median {ms:8.2f} ms per solve, feasible {fraction:.0%}"
        if name in plain:
            ms_numpy, _, numpy_objectives = plain[name]
            differ = np.abs(objectives - numpy_objectives) > 1e-9
            line += (f"; numpy problem {ms_numpy:.2f} ms ({ms_numpy / ms:.1f}x slower); objective equal to 1e-9 in "
                     f"{np.sum(~differ)} of {len(subset)}, compiled higher in {np.sum(objectives > numpy_objectives + 1e-9)}")
        print(line)


if __name__ == "__main__":
    main()
