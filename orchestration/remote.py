"""A component of a system that runs elsewhere: the master exchanges its inputs and outputs with
an endpoint over UDP (`wire.py`) instead of stepping an FMU. It stands in for an `Instance` in
the master's Jacobi loop: at step i the master reads the outputs the endpoint answered to the
inputs of step i - 1, so a remote command arrives one step late, as in Jacobi.

Watchdog: when the answer for a step is not there by its deadline, the last outputs are held;
after `hold` seconds of simulation time without a fresh answer, the link's fail-safe outputs
(0 unless the scenario says otherwise) are applied; both transitions and the recovery are
logged with their times. Once in fail-safe the master no longer waits for the endpoint, so a
dead endpoint never holds up the run. Malformed and stale answers are counted and ignored.

Verdicts: each step's link status goes into the result as the component's columns `link.received`,
`link.dropped` (the link dropped this step's request), `link.late` (answers that came after
their deadline), `link.held` and `link.failsafe`; every step without a fresh answer is a miss,
recorded with its wall-clock time, step and sequence number (`misses`); `max_lost` and
`max_failsafe_steps` end the run with a RunError naming the link and the count once exceeded.
Transitions go to stderr at most once a second per link, the rest counted.

Network faults (a scenario's `links`) act on the packets the master sends: dropped, delayed
(delay + uniform jitter), duplicated, held back behind the next one (reordered), or lost in an
outage window of simulation time. A lost request means no answer, so each costs one held step.
"""

import heapq
import select
import socket
import time
from datetime import datetime, timezone
from typing import NamedTuple

import numpy as np

from seacosim.orchestration import wire
from seacosim.orchestration.instance import RunError
from seacosim.orchestration.rate_limited import RateLimitedLog
from seacosim.orchestration.scenario import Link

CONNECT_TIMEOUT = 5.0  # s for the endpoint's answer to INIT
LINK_COLUMNS = ("received", "dropped", "late", "held", "failsafe")  # per step, as link.<name>


class LinkColumn(NamedTuple):
    """A column of the link's status in the result, where the master expects a model variable."""

    name: str


class RemoteInstance:
    def __init__(self, component, address, link=None, seed=0, deadline=0.005, max_lost=None,
                 max_failsafe_steps=None):
        self.name, self.model = component.name, component.model
        self.address = wire.parse_address(address) if isinstance(address, str) else address
        self.map = wire.port_map(self.model, self.name)
        variables = {v.name: v for v in self.model.modelVariables}
        self.outputs = [variables[name] for name in self.map["outputs"]] + \
            [LinkColumn(f"link.{c}") for c in LINK_COLUMNS]
        self.inputs = {name: float(variables[name].start or 0.0) for name in self.map["inputs"]}
        self.link = link or Link()
        self.deadline = deadline
        self.rng = np.random.default_rng(seed)
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.connect(self.address)
        self.fmu = self  # the master calls instance.fmu.<FMI call>
        self.log = []
        self.queue, self.held_back = [], None  # (release wall time, order, packet); a reordered packet
        self.expected, self.values, self.fresh_time = 0, None, None
        self.state = "live"
        self.stats = {"sent": 0, "dropped": 0, "duplicated": 0, "reordered": 0, "received": 0, "late": 0,
                      "malformed": 0, "held_steps": 0, "held_for_drops": 0, "failsafe_steps": 0}
        self.dropped = set()  # the sequence numbers of the requests the link dropped
        self.transitions = []
        self.max_lost, self.max_failsafe_steps = max_lost, max_failsafe_steps
        self.misses = []  # one record per step without a fresh answer
        self.status = dict.fromkeys(LINK_COLUMNS, 0)
        self.stderr = RateLimitedLog()

    # -- the FMI calls the master makes --

    def setupExperiment(self, startTime=0.0, stopTime=None, tolerance=None):
        self.start = startTime

    def enterInitializationMode(self):
        pass

    def set(self, names, values):
        for name, value in zip(names, values):
            if name in self.inputs:  # parameters are the endpoint's own
                self.inputs[name] = float(value)

    def exitInitializationMode(self):
        self.socket.sendall(wire.encode(wire.INIT, 0, self.start))
        self.stats["sent"] += 1
        answer = self._receive(0, time.monotonic() + CONNECT_TIMEOUT)
        if answer is None:
            raise RunError(self.name, self.start, 3, [f"endpoint udp://{self.address[0]}:{self.address[1]} did not "
                                                      f"answer within {CONNECT_TIMEOUT:g} s (is `seacosim serve` running?)"])
        self.values, self.fresh_time = answer, self.start
        self.status = {**dict.fromkeys(LINK_COLUMNS, 0), "received": 1}

    def get_outputs(self):
        if self.expected > 0:
            t = self.step_time + self.step_size
            late = self.stats["late"]
            # in fail-safe, no wait; any answer that came in the meantime shows the endpoint is back
            failsafe = self.state == "failsafe"
            answer = self._receive(self.expected, self.sent_at + (0.0 if failsafe else self.deadline), failsafe)
            dropped = self.expected in self.dropped
            status = {"received": int(answer is not None), "dropped": int(dropped), "late": self.stats["late"] - late,
                      "held": 0, "failsafe": 0}
            if answer is not None:
                if self.state != "live":
                    self._transition("recovered", t)
                self.values, self.fresh_time = answer, t
            elif t - self.fresh_time < self.link.hold - 1e-9:
                if self.state == "live":
                    self._transition("hold", t)
                self.stats["held_steps"] += 1
                self.stats["held_for_drops"] += dropped  # else late: the endpoint or the host
                status["held"] = 1
            else:
                if self.state != "failsafe":
                    self._transition("failsafe", t)
                self.values = [self.link.failsafe.get(name, 0.0) for name in self.map["outputs"]]
                self.stats["failsafe_steps"] += 1
                status["failsafe"] = 1
            self.status = status
            if answer is None:
                self.misses.append({"wall_clock": datetime.now(timezone.utc).isoformat(timespec="microseconds"),
                                    "component": self.name, "step": self.expected, "sequence": self.expected,
                                    "time": t, "cause": "dropped" if dropped else "late",
                                    "state": "failsafe" if status["failsafe"] else "held"})
                self._check_limits(t)
        return {**dict(zip(self.map["outputs"], self.values)), **{f"link.{c}": v for c, v in self.status.items()}}

    def _check_limits(self, t):
        lost = self.expected + 1 - self.stats["received"]
        where = f"link {self.name} (udp://{self.address[0]}:{self.address[1]})"
        if self.max_lost is not None and lost > self.max_lost:
            raise RunError(self.name, t, 3, [f"{where}: {lost} requests lost ({len(self.dropped)} dropped by the link, "
                                             f"the rest late), more than --max-lost {self.max_lost}"])
        if self.max_failsafe_steps is not None and self.stats["failsafe_steps"] > self.max_failsafe_steps:
            raise RunError(self.name, t, 3, [f"{where}: {self.stats['failsafe_steps']} fail-safe steps, more than "
                                             f"--max-failsafe-steps {self.max_failsafe_steps}"])

    def doStep(self, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint=True):
        self.expected += 1
        self.step_time, self.step_size = currentCommunicationPoint, communicationStepSize
        self.sent_at = time.monotonic()
        packet = wire.encode(wire.INPUTS, self.expected, currentCommunicationPoint, communicationStepSize,
                             [self.inputs[name] for name in self.map["inputs"]])
        self._send(packet, currentCommunicationPoint)

    def terminate(self):
        pass

    def free(self):
        try:
            self.socket.sendall(wire.encode(wire.BYE, self.expected + 1, 0.0))
        except OSError:
            pass
        self.socket.close()

    # -- the link --

    def _send(self, packet, t):
        link, now = self.link, time.monotonic()
        if link.outage and link.outage[0] <= t <= link.outage[1] or self.rng.random() < link.drop:
            self.stats["dropped"] += 1
            self.dropped.add(self.expected)
            return
        copies = 2 if self.rng.random() < link.duplicate else 1
        self.stats["duplicated"] += copies - 1
        delay = link.delay + (self.rng.uniform(-link.jitter, link.jitter) if link.jitter else 0.0)
        if self.rng.random() < link.reorder and self.held_back is None:
            self.held_back = (packet, copies)
            self.stats["reordered"] += 1
            return
        for _ in range(copies):
            heapq.heappush(self.queue, (now + max(0.0, delay), self.stats["sent"], packet))
            self.stats["sent"] += 1
        if self.held_back is not None:  # the held-back packet goes after this one
            held, n = self.held_back
            self.held_back = None
            for _ in range(n):
                heapq.heappush(self.queue, (now + max(0.0, delay), self.stats["sent"], held))
                self.stats["sent"] += 1
        self._pump()

    def _pump(self):
        now = time.monotonic()
        while self.queue and self.queue[0][0] <= now:
            try:
                self.socket.send(heapq.heappop(self.queue)[2])
            except OSError:  # nobody listens (the endpoint died): the watchdog handles it
                pass

    def _receive(self, sequence, until, older=False):
        """The values of the answer to packet `sequence`, waiting until the monotonic time
        `until`; None if it did not come (with `older`: the newest older answer, if one came).
        Older answers count as late; bad ones as malformed."""
        counts = {wire.OUTPUTS: len(self.map["outputs"])}
        newest = None
        while True:
            self._pump()
            now = time.monotonic()
            pending = [q[0] for q in self.queue]
            timeout = max(0.0, min([until] + pending) - now)
            if not select.select([self.socket], [], [], timeout)[0]:
                if time.monotonic() >= until:
                    return newest if older else None
                continue
            try:
                packet = self.socket.recv(65536)
            except OSError:  # ECONNREFUSED from an earlier send to a dead endpoint
                continue
            try:
                _, number, _, _, values = wire.decode(packet, counts)
            except wire.Malformed:
                self.stats["malformed"] += 1
                continue
            if number == sequence:
                self.stats["received"] += 1
                return values
            self.stats["late" if number < sequence else "malformed"] += 1
            if number < sequence:
                newest = values

    def _transition(self, state, t):
        self.state = "live" if state == "recovered" else state
        self.transitions.append({"time": t, "state": state})
        self.stderr.line(f"{self.name}: {state} at t = {t:g} s")

    def report(self):
        lost = self.expected + 1 - self.stats["received"]  # requests (INIT included) never answered in time
        return {**self.stats, "lost": lost, "misses": len(self.misses), "transitions": self.transitions}
