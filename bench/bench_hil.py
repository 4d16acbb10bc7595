"""Real-time pacing of `seacosim hil` with the homing controller a DCP slave (`seacosim serve`)
in another process over UDP loopback.

1. SRT at real time (K = 1) for steps of 0.1, 0.01 and 0.001 s: the lateness of each step's
   start (p50 / p99 / max) and the overruns (steps that began more than a period late) at the
   master's side and at the slave's, which steps on its own clock; the smallest step both held
   with 0 overruns.
2. NRT at the 0.1 s step for K = 10, 100 and up by 25 % while the factor reached stays within
   1 % of the target: the largest K this machine sustains.
3. The round trip of one NRT step (request to answer: STC_do_step, its notification,
   STC_send_outputs, the outputs) of the served controller, against a bare Python UDP echo
   of one datagram each way on the same loopback, p50 / p99.
4. A busy machine: a busy loop on every core, SRT at the 0.01 s step, first as a normal process,
   then with what `hil` and `serve` ask of the OS (--rt-priority 50, --lock-memory; the master
   and the slave each on a CPU of its own where there are two): overruns and p99 lateness of
   both, the OS's answers printed. This part's claims stay on this process: it runs last.
Needs build/fmus (make fmus)."""

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402

from seacosim.orchestration import os_real_time  # noqa: E402
from seacosim.orchestration.hil import run_hil  # noqa: E402

FMUS = Path("build") / "fmus"
SLAVE_LINE = re.compile(r"lateness p50 ([\d.]+) ms, p99 ([\d.]+) ms, max ([\d.]+) ms, overruns (\d+)")


class ServedController:
    def __init__(self, options=()):
        self.process = subprocess.Popen([sys.executable, "-m", "seacosim.cli", "serve", "medusa_fourier.Controller",
                                         "--fmus", str(FMUS), *options], stdout=subprocess.PIPE, text=True)
        self.address = self.process.stdout.readline().strip().rsplit(" ", 1)[-1]
        self.granted = self.process.stdout.readline().strip() if options else ""

    def stop(self):
        """The slave's own lateness and overruns, from the summary it prints on SIGINT."""
        self.process.send_signal(signal.SIGINT)
        out, _ = self.process.communicate(timeout=30)
        p50, p99, late_max, overruns = SLAVE_LINE.search(out.strip().splitlines()[-1]).groups()
        return {"p50": float(p50), "p99": float(p99), "max": float(late_max)}, int(overruns)


def run(address, factor, wall_seconds, step, mode):
    _, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={address}"], factor=factor,
                              stop_time=round(wall_seconds * factor, 1), step_size=step, fmu_dir=FMUS, mode=mode,
                              deadline=0.5 if mode == "nrt" else None)
    return report


def real_time(step, wall_seconds, served_options=()):
    served = ServedController(served_options)
    if served.granted:
        print(f"  slave: {served.granted.removeprefix('operating system: ')}")
    try:
        report = run(served.address, 1.0, wall_seconds, step, "srt")
    finally:
        slave, slave_overruns = served.stop()
    late, link = report["lateness_ms"], report["links"]["Controller"]
    print(f"step {step:5g} s: {report['steps'] - 1:6d} steps; master lateness p50 {late['p50']:.3f} ms, p99 "
          f"{late['p99']:.3f} ms, max {late['max']:.3f} ms, overruns {report['overruns']}; slave lateness p50 "
          f"{slave['p50']:.3f} ms, p99 {slave['p99']:.3f} ms, max {slave['max']:.3f} ms, overruns {slave_overruns}; "
          f"fresh answers {link['received']} / {link['sent']}", flush=True)
    return report["overruns"] + slave_overruns


def main():
    print(f"machine: {describe()}")
    print("1. SRT, real time (K = 1)")
    held = [step for step, seconds in ((0.1, 30.0), (0.01, 20.0), (0.001, 10.0)) if real_time(step, seconds) == 0]
    print(f"smallest step held with 0 overruns at both ends: {min(held) if held else 'none'} s")
    print("2. NRT, the 0.1 s step, faster than real time")
    faster_than_real_time()
    print("3. round trip on loopback, p50 / p99")
    round_trips()
    print(f"4. a busy loop on each of the {os.cpu_count()} cores, SRT at the 0.01 s step")
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(os.cpu_count())]
    try:
        print("  as normal processes:")
        real_time(0.01, 20.0)
        cpus = os.cpu_count() >= 2
        granted = os_real_time.claim(50, {0} if cpus else None, lock_memory=True)
        print(f"  master: {os_real_time.summary(granted)}")
        options = ["--rt-priority", "50", "--lock-memory", *(["--cpus", "1"] if cpus else [])]
        print("  with SCHED_FIFO and locked memory:")
        real_time(0.01, 20.0, options)
    finally:
        for hog in hogs:
            hog.kill()


ECHO = """import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", 0))
print(s.getsockname()[1], flush=True)
while True:
    data, peer = s.recvfrom(2048)
    s.sendto(data, peer)
"""


def round_trips(count=5000):
    echo = subprocess.Popen([sys.executable, "-c", ECHO], stdout=subprocess.PIPE, text=True)
    try:
        port = int(echo.stdout.readline())
        client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        payload = bytes(64)  # about a DCP data PDU with three reals
        trips = []
        for _ in range(count + 100):
            t0 = time.perf_counter()
            client.sendto(payload, ("127.0.0.1", port))
            client.recv(2048)
            trips.append(time.perf_counter() - t0)
        echo_ms = np.percentile(np.array(trips[100:]) * 1e3, [50, 99])
    finally:
        echo.kill()
    served = ServedController()
    try:
        report = run(served.address, 1000.0, 1.0, 0.1, "nrt")  # as fast as it goes: 1000 steps
    finally:
        served.stop()
    served_ms = report["links"]["Controller"]["round_trip_ms"]
    print(f"  bare Python UDP echo: {echo_ms[0] * 1e3:.0f} / {echo_ms[1] * 1e3:.0f} us; served FourierHoming, one NRT "
          f"step: {served_ms['p50'] * 1e3:.0f} / {served_ms['p99'] * 1e3:.0f} us; ratio at p50 "
          f"{served_ms['p50'] / echo_ms[0]:.1f}x (target 2x)", flush=True)


def faster_than_real_time():
    served = ServedController()
    try:
        def reached(factor, seconds):
            report = run(served.address, factor, seconds, 0.1, "nrt")
            print(f"K = {factor:7g}: factor reached {report['real_time_factor']:9.4f}, overruns {report['overruns']}",
                  flush=True)
            return report["real_time_factor"] >= 0.99 * factor

        sustained = max((k for k in (10.0, 100.0) if reached(k, 10.0)), default=None)
        factor = 1.25 * (sustained or 1.0)
        while sustained == factor / 1.25 and factor <= 5000.0:  # up by 25 % while it keeps pace
            if reached(factor, 5.0):
                sustained = factor
            factor *= 1.25
        print(f"largest K sustained (factor reached within 1 %): {sustained:g}")
    finally:
        served.stop()


if __name__ == "__main__":
    main()
