"""Seconds per GA generation at paper scale: 200 thetas x 100 initial conditions, 16000 steps
each (3.2e8 trajectory-steps), on the batch engine; and the extrapolated time of 1000
generations. Measured by running two generations of the optimiser itself. Then the MPC
baseline's solve time per call (one 60 s plan) along a homing run from chi0w."""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402

from seacosim.jit import numba_enabled  # noqa: E402  (loads SVML before numba)
numba = numba_enabled()
import numpy as np  # noqa: E402

from seacosim.controllers.fourier_homing.coefficients import theta_for_lambda  # noqa: E402
from seacosim.orchestration.homing.design import (  # noqa: E402
    LOWER, UPPER, GASettings, j_max, optimise, sample_initial_conditions)
from seacosim.controllers.mpc_homing import model as mpc  # noqa: E402
from seacosim.controllers.mpc_homing.model import MpcSettings, plan, shifted  # noqa: E402
from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions, step  # noqa: E402


def main():
    j_max(theta_for_lambda(0.5), 0.5, sample_initial_conditions(2, 1))  # compile outside the timing
    settings = GASettings(lam=0.5, population=200, generations=2, n_ics=100)
    t0 = time.perf_counter()
    stamps = []
    optimise(settings, seed_theta=theta_for_lambda(0.5), progress=lambda _: stamps.append(time.perf_counter()))
    per_generation = (stamps[-1] - stamps[0]) / (len(stamps) - 1) if len(stamps) > 1 else stamps[0] - t0
    # the same amount of evaluation alone, side by side: what the GA adds to the batch engine
    # (a population drawn as the GA's first one is: the cost of a step varies some 10 % with theta)
    thetas = LOWER + (UPPER - LOWER) * np.random.default_rng(1).random((200, len(LOWER)))
    ics = sample_initial_conditions(100, settings.ic_seed)
    alone = []
    for _ in range(2):
        t0 = time.perf_counter()
        j_max(thetas, 0.5, ics)
        alone.append(time.perf_counter() - t0)
    steps = 200 * 100 * 16001
    print(f"machine: {describe()}; numba {numba.__version__}, {numba.get_num_threads()} threads, "
          f"SVML {'on' if numba.config.USING_SVML else 'off'}")
    print(f"GA generation, 200 x 100 closed loops of 16000 steps: {per_generation:.2f} s "
          f"({steps / per_generation:.3g} trajectory-steps/s); the same J_max evaluation alone: {min(alone):.2f} s "
          f"({steps / min(alone):.3g}/s), the GA's share {per_generation / min(alone):.2f}x; 1000 generations: "
          f"{1000 * per_generation / 3600:.2f} h (target: at most 2 s per generation)")
    settings, state, commands, times = MpcSettings(lam=0.05), (70.26, 70.26, 5.14, 0.0, 0.0, 0.0), None, []
    plan(state, settings)  # compile
    for _ in range(8):  # 80 s of receding horizon
        t0 = time.perf_counter()
        commands = plan(state, settings, None if commands is None else shifted(commands, settings))
        times.append(time.perf_counter() - t0)
        for k in range(100):
            state = step(state, commands[k // 10], 0.0, 0.0, 0.1, PlantConditions(failed_thruster=1), MedusaParams())
    print(f"MPC plan (60 commands, 600-step prediction, L-BFGS-B from 2 starts): median {np.median(times):.3f} s "
          f"per call, max {max(times):.3f} s (paper: about 5.2 s; target below 0.5 s)")
    # the same plan where the host has no numba: the prediction stepped by numpy, side by side
    compiled = (mpc._COST, mpc._GRADIENT)
    first = {}
    for label, functions in (("numba", compiled), ("numpy", (mpc._window_cost, mpc._numpy_gradient))):
        mpc._COST, mpc._GRADIENT = functions
        t0 = time.perf_counter()
        plan((70.26, 70.26, 5.14, 0.0, 0.0, 0.0), MpcSettings(lam=0.05))
        first[label] = time.perf_counter() - t0
    mpc._COST, mpc._GRADIENT = compiled
    print(f"MPC plan from chi0w: numba {first['numba']:.3f} s, numpy (a host without numba) {first['numpy']:.2f} s: "
          f"{first['numpy'] / first['numba']:.0f}x slower")


if __name__ == "__main__":
    main()
