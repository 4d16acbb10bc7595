"""Trajectory-steps per second of the MEDUSA Fourier homing loop (plant + law + L-model power):
numba batch engine vs numpy vectorised over the same trajectories vs a plain Python loop,
measured side by side in one run. The three run the same function (closed_loop.make_simulator)."""

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from seacosim.jit import numba_enabled  # noqa: E402  (loads SVML before numba)
numba = numba_enabled()
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402
from flops import ARITHMETIC, TRANSCENDENTAL, operations_per_step, peak_flops  # noqa: E402

from seacosim.controllers.fourier_homing.coefficients import theta_for_lambda  # noqa: E402
from seacosim.fmus.medusa_plant.model import MedusaParams  # noqa: E402
from seacosim.fmus.thruster_power.model import PowerParams  # noqa: E402
from seacosim.orchestration.homing.batch import simulate_batch  # noqa: E402
from seacosim.orchestration.homing.closed_loop import TRAJECTORY_COLUMNS, HomingSetup  # noqa: E402
from seacosim.orchestration.homing.laws import LAWS  # noqa: E402
from seacosim.orchestration.homing.closed_loop import make_simulator  # noqa: E402


def sample_ics(n, seed=0):
    rng = np.random.default_rng(seed)
    ic = np.zeros((n, 6))
    ic[:, 0] = 100 * rng.random(n)
    ic[:, 2] = 2 * np.pi * rng.random(n)
    return ic


def best_rate(fn, trajectory_steps, repeats):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return trajectory_steps / best


N_TRAJ = 2000
CHI0 = [70.26, 70.26, 5.14, 0.1, 0.01, 0.001]  # moving, so that no term of the step is zero


def batch_rate():
    theta = theta_for_lambda(0.05)
    ics = sample_ics(N_TRAJ)
    full = HomingSetup()  # 16000 steps
    simulate_batch("fourier", ics[:1], theta)  # compile outside the timing
    return best_rate(lambda: simulate_batch("fourier", ics, theta, setup=full), N_TRAJ * full.n_steps, 3)


def batch_rate_without_svml():
    """The same engine in a fresh process with numba's SVML switched off, compiled afresh into a
    cache of its own: numba's cache key does not hold the SVML setting, so the shared cache
    would hand it the kernel compiled with SVML."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_DISABLE_INTEL_SVML="1", XDG_CACHE_HOME=cache, NUMBA_CACHE_DIR=cache)
        done = subprocess.run([sys.executable, __file__, "--batch-only"], env=env, capture_output=True, text=True,
                              check=True)
    return float(done.stdout)


def main():
    theta = theta_for_lambda(0.05)
    n_traj = N_TRAJ
    ics = sample_ics(n_traj)
    short = HomingSetup(n_steps=1000)
    batch = batch_rate()
    no_svml = batch_rate_without_svml()

    simulate = make_simulator(LAWS["fourier"].function)
    empty = np.empty((0, len(TRAJECTORY_COLUMNS)))
    args = (MedusaParams(), PowerParams(), empty)
    vectorised = best_rate(lambda: simulate(tuple(ics.T), theta, short, *args), n_traj * short.n_steps, 2)
    n_py = 4
    plain = best_rate(
        lambda: [simulate(tuple(ic), theta, short, *args) for ic in ics[:n_py]], n_py * short.n_steps, 2
    )
    print(f"machine: {describe()}; numba {numba.__version__}, "
          f"{numba.get_num_threads()} threads, SVML {'on' if numba.config.USING_SVML else 'off'}")
    print(f"MEDUSA Fourier homing loop with L-model power, {n_traj} trajectories")
    print(f"  batch engine (numba, {n_traj} x 16000 steps):    {batch:12.4g} trajectory-steps/s")
    print(f"  same, SVML off (scalar libm sin/cos):      {no_svml:12.4g} trajectory-steps/s")
    print(f"  numpy vectorised ({n_traj} x {short.n_steps} steps):         {vectorised:12.4g} trajectory-steps/s")
    print(f"  plain Python loop ({n_py} x {short.n_steps} steps):              {plain:12.4g} trajectory-steps/s")
    print(f"  ratio batch / numpy: {batch / vectorised:.1f}x; batch / plain Python: {batch / plain:.0f}x; "
          f"SVML on / off: {batch / no_svml:.2f}x")
    ops = operations_per_step(simulate, CHI0, theta, short, *args)
    arithmetic = sum(ops[k] for k in ARITHMETIC)
    kernels = peak_flops(numba.get_num_threads())
    print(f"  operations per trajectory-step (counted on the plain path): {arithmetic} arithmetic "
          f"({', '.join(f'{ops[k]} {k}' for k in ARITHMETIC if ops[k])}) and "
          f"{sum(ops[k] for k in TRANSCENDENTAL)} sin/cos")
    for name, one_thread, every_thread in kernels:
        print(f"  peak of FMA chains, {name}: {one_thread:.3g} flop/s on one thread, "
              f"{every_thread:.3g} on {numba.get_num_threads()}")
    peak = max(every_thread for _, _, every_thread in kernels)
    engine = batch * arithmetic
    if engine > peak:
        sys.exit(f"the engine's {engine:.3g} flop/s exceed the measured peak {peak:.3g}: "
                 "the peak kernels did not reach this CPU's limit, no share is printed")
    print(f"  the engine does {engine:.3g} flop/s: {100 * engine / peak:.0f} % of the peak "
          f"{peak:.3g} (the higher kernel); 35 % would be {0.35 * peak / arithmetic:.3g} trajectory-steps/s")


if __name__ == "__main__":
    if sys.argv[1:] == ["--batch-only"]:
        print(batch_rate())
    else:
        main()
