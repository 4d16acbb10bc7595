"""Real-time pacing of `seacosim hil` with the homing controller served in another process over
UDP loopback: the real-time factor reached and the lateness of each step's start (p50 / p99 /
max) at the 0.1 s step, for K = 1 (60 s of wall time), 10, 100, and the largest K this machine
sustains (the factor reached within 1 % of the target). Needs build/fmus (make fmus)."""

import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402

from seacosim.orchestration.hil import run_hil  # noqa: E402

FMUS = Path("build") / "fmus"


def served_controller():
    process = subprocess.Popen([sys.executable, "-m", "seacosim.cli", "serve", "medusa_fourier.Controller",
                                "--fmus", str(FMUS), "--listen", "udp://127.0.0.1:0"], stdout=subprocess.PIPE, text=True)
    return process, process.stdout.readline().strip().rsplit(" ", 1)[-1]


def measure(address, factor, wall_seconds):
    _, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={address}"], factor=factor,
                              stop_time=round(wall_seconds * factor, 1), fmu_dir=FMUS, deadline=0.5)
    late, link = report["lateness_ms"], report["links"]["Controller"]
    print(f"K = {factor:6g}: {len(rows) - 1:6d} steps, factor reached {report['real_time_factor']:9.4f}, "
          f"lateness p50 {late['p50']:.3f} ms, p99 {late['p99']:.3f} ms, max {late['max']:.3f} ms, "
          f"overruns {report['overruns']}, remote answers {link['received']} / {link['sent']}", flush=True)
    return report


def main():
    print(f"machine: {describe()}")
    process, address = served_controller()
    try:
        reached = {factor: measure(address, factor, seconds)["real_time_factor"]
                   for factor, seconds in ((1.0, 60.0), (10.0, 20.0), (100.0, 10.0))}
        sustained = max((k for k, r in reached.items() if r >= 0.99 * k), default=None)
        factor = 1.25 * (sustained or 1.0)
        while sustained == factor / 1.25 and factor <= 5000.0:  # up by 25 % while it keeps pace
            if measure(address, factor, 5.0)["real_time_factor"] >= 0.99 * factor:
                sustained = factor
            factor *= 1.25
        print(f"largest K sustained (factor reached within 1 %): {sustained:g}")
    finally:
        process.kill()


if __name__ == "__main__":
    main()
