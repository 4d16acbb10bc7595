"""Pacing a fixed-step master to a monotonic clock, as libcosim's real-time mode does: step i
starts at t0 + i h / K (K, the real-time factor: 1 real time, 10 ten times faster), and what
was reached is measured.

After a late step the schedule either bursts (`burst`, the default: the steps whose starts
have passed run back to back until the master is on time again, so simulation time stays tied
to wall time) or skips (`skip`: the late step runs at once and the schedule moves on by the
whole periods it missed, so no two steps run closer than the work takes and simulation time
falls behind wall time by the skipped periods, which are counted)."""

import math
import time
from array import array

import numpy as np

MIN_FACTOR, MAX_FACTOR = 1e-3, 1e6  # a thousandth of real time (a 0.1 s step every 100 s) .. as fast as it goes
SPIN = 0.0005  # s: sleep until this close to a step's start, then spin, for sub-millisecond starts
CATCH_UP = ("burst", "skip")


class Pacer:
    def __init__(self, factor, step_size, catch_up="burst"):
        if not MIN_FACTOR <= factor <= MAX_FACTOR:  # NaN too
            raise ValueError(f"--real-time-factor must lie in [{MIN_FACTOR:g}, {MAX_FACTOR:g}], got {factor}")
        if catch_up not in CATCH_UP:
            raise ValueError(f"--catch-up must be one of {', '.join(CATCH_UP)}, got {catch_up!r}")
        self.factor, self.period, self.catch_up = factor, step_size / factor, catch_up
        self.start = None
        self.skipped = 0  # whole periods the schedule moved on by (skip)
        self.lateness = array("d")  # s, each step's start after its target (8 bytes a step)

    def real_time_start(self, margin):
        """The whole Unix second at least `margin` s from now when the run's real-time DCP slaves
        take their first step (STC_run's start time): the same for every slave of the run."""
        if getattr(self, "unix_start", None) is None:
            self.unix_start = math.ceil(time.time() + margin)
        return self.unix_start

    def anchor(self, start):
        """Step 0 is due at the monotonic time `start` (before the first wait)."""
        self.start = start

    def target(self, i):
        """The monotonic time step i is due to start."""
        return self.start + (i + self.skipped) * self.period

    def wait(self, i):
        """Block until step i's start; record how late it began."""
        now = time.monotonic()
        if self.start is None:
            self.start = now
        target = self.target(i)
        if self.catch_up == "skip" and now - target >= self.period:
            self.skipped += math.floor((now - target) / self.period)
            target = self.target(i)
        if target - now > SPIN:
            time.sleep(target - now - SPIN)
        while time.monotonic() < target:
            pass
        self.lateness.append(time.monotonic() - target)

    def report(self, steps):
        """Real-time factor reached over the run, step-start lateness (ms), overruns (steps that
        began more than a period late) and the periods skipped."""
        wall = self.target(steps - 1) + self.lateness[-1] - self.start if steps > 1 else 0.0
        late = np.frombuffer(self.lateness, dtype=float) * 1e3
        return {"real_time_factor_target": self.factor,
                "real_time_factor": (steps - 1) * self.period * self.factor / wall if wall > 0 else None,
                "lateness_ms": {"p50": float(np.percentile(late, 50)), "p99": float(np.percentile(late, 99)),
                                "max": float(late.max())},
                "overruns": int(np.sum(late > self.period * 1e3)), "steps": steps,
                "catch_up": self.catch_up, "skipped_periods": self.skipped}
