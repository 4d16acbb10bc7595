"""Start-up of the compiled paths, cold (an empty numba cache) against warm (the cache a first
process left), side by side in one run: each is a fresh process timed from its start to its
first result. The paths: `seacosim simulate --engine batch` (the batch engine), the first MPC
plan (the MpcHoming prediction) and one LUT search (the Tortuga kernel)."""

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402

JOBS = {
    "simulate --engine batch": [sys.executable, "-m", "seacosim.cli", "simulate", "--law", "fourier", "--lambda", "0.5",
                                "--engine", "batch", "--json"],
    "first MPC plan": [sys.executable, "-c", "import numpy as np; from seacosim.controllers.mpc_homing.model import "
                       "plan, MpcSettings; plan(np.array([70.26, 70.26, 5.14, 0, 0, 0]), MpcSettings())"],
    "LUT search, one beta_d": [sys.executable, "-c", "from seacosim.controllers.tortuga_steering.lut_search import "
                               "best_configurations; best_configurations(0.5, step_deg=5.0)"],
}


def timed(command, cache_home):
    env = dict(os.environ, XDG_CACHE_HOME=cache_home, PYTHONWARNINGS="ignore")
    env.pop("NUMBA_CACHE_DIR", None)
    t0 = time.perf_counter()
    subprocess.run(command, env=env, check=True, capture_output=True)
    return time.perf_counter() - t0


def main():
    print(f"machine: {describe()}")
    with tempfile.TemporaryDirectory() as cache_home:  # empty: the first run of each job compiles
        for name, command in JOBS.items():
            cold = timed(command, cache_home)
            warm = min(timed(command, cache_home) for _ in range(2))
            print(f"{name:24s} cold {cold:6.2f} s, warm {warm:5.2f} s: {cold / warm:5.1f}x", flush=True)


if __name__ == "__main__":
    main()
