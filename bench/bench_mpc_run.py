"""`seacosim run medusa_mpc` against what its plans cost: the co-simulation's wall time over
(number of plans x median plan time + the Fourier system's run time), side by side in one run,
each run a fresh process with a warm numba cache, and over the plans' summed cost (issue 24's
target: at most 1.2x). The plan times
are those of the same closed loop from chi0w, all 160 plans, stepped in one process."""

import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402

STOP_TIME = 1600.0  # s of simulated time, the shipped run: 160 plans of the 10 s the MPC applies


def timed_run(system, fmus):
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "seacosim.cli", "run", system, "--fmus", str(fmus), "--stop-time",
                    str(STOP_TIME), "--json"], check=True, capture_output=True)
    return time.perf_counter() - t0


def plan_seconds(plans):
    """The seconds of each plan along the same closed loop in one process (plant stepped between
    plans as the co-simulation does): plans get dearer near the recovery point."""
    code = ("import time, numpy as np\nfrom seacosim.controllers.mpc_homing.model import plan, MpcSettings, shifted\n"
            "from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions, step\n"
            "s, c, ts = (70.26, 70.26, 5.14, 0.0, 0.0, 0.0), None, []\nplan(s, MpcSettings())\n"
            f"for n in range({plans}):\n    t = time.perf_counter()\n"
            "    c = plan(s, MpcSettings(), None if c is None else shifted(c, MpcSettings()))\n"
            "    ts.append(time.perf_counter() - t)\n    for k in range(100):\n"
            "        s = step(s, c[k // 10], 0.0, n * 10 + k * 0.1, 0.1, PlantConditions(failed_thruster=1), "
            "MedusaParams())\n"
            "print(' '.join(map(repr, ts)))\n")
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return [float(t) for t in done.stdout.split()]


def main(fmus=Path("build/fmus")):
    print(f"machine: {describe()}")
    timed_run("medusa_mpc", fmus)  # warms numba's cache for the FMU's bundle
    mpc, fourier = timed_run("medusa_mpc", fmus), timed_run("medusa_fourier", fmus)
    plans = int(STOP_TIME / 10.0)
    times = sorted(plan_seconds(plans))
    median = times[plans // 2]
    budget = plans * median + fourier
    print(f"run medusa_mpc for {STOP_TIME:g} s: {mpc:.1f} s; {plans} plans x {median:.3f} s median (plans of the same "
          f"closed loop, in one process: {sum(times):.1f} s in all, {times[0]:.3f} - {times[-1]:.3f} s each) + the "
          f"Fourier system's run {fourier:.1f} s = {budget:.1f} s; ratio {mpc / budget:.2f}; to the plans' summed cost "
          f"{mpc / sum(times):.2f}x (target 1.2x) and a plan's median {median:.3f} s (target 0.2 s)")


if __name__ == "__main__":
    main()
