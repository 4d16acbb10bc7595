"""Pacing a fixed-step master to a monotonic clock, as libcosim's real-time mode does: step i
starts at t0 + i h / K (K, the real-time factor: 1 real time, 10 ten times faster), and what
was reached is measured."""

import time

import numpy as np

MIN_FACTOR, MAX_FACTOR = 1e-3, 1e6  # a thousandth of real time (a 0.1 s step every 100 s) .. as fast as it goes
SPIN = 0.0005  # s: sleep until this close to a step's start, then spin, for sub-millisecond starts


class Pacer:
    def __init__(self, factor, step_size):
        if not MIN_FACTOR <= factor <= MAX_FACTOR:  # NaN too
            raise ValueError(f"--real-time-factor must lie in [{MIN_FACTOR:g}, {MAX_FACTOR:g}], got {factor}")
        self.factor, self.period = factor, step_size / factor
        self.start = None
        self.lateness = []

    def wait(self, i):
        """Block until step i's start; record how late it began."""
        now = time.monotonic()
        if self.start is None:
            self.start = now
        target = self.start + i * self.period
        if target - now > SPIN:
            time.sleep(target - now - SPIN)
        while time.monotonic() < target:
            pass
        self.lateness.append(time.monotonic() - target)

    def report(self, steps):
        """Real-time factor reached over the run, step-start lateness (ms) and overruns (steps that
        began more than a period late)."""
        wall = (self.start + (steps - 1) * self.period + self.lateness[-1]) - self.start if steps > 1 else 0.0
        late = np.array(self.lateness) * 1e3
        return {"real_time_factor_target": self.factor,
                "real_time_factor": (steps - 1) * self.period * self.factor / wall if wall > 0 else None,
                "lateness_ms": {"p50": float(np.percentile(late, 50)), "p99": float(np.percentile(late, 99)),
                                "max": float(late.max())},
                "overruns": int(np.sum(late > self.period * 1e3)), "steps": steps}
