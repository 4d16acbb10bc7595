"""A component of a system that runs elsewhere, as a DCP slave (`dcp_master.Session`): it
stands in for an `Instance` in the master's Jacobi loop. At step i the master reads the outputs
the slave computed from the inputs of step i - 1, so a remote command arrives one step late, as
in Jacobi.

Operating modes. NRT: each step sends the inputs (DAT_input_output) and STC_do_step; the answer
is the slave's outputs after STC_send_outputs, matched by sequence id, so the run equals the
Jacobi run whatever the pacing, as long as each answer comes by its deadline. SRT and HRT: the slave steps on its own clock from STC_run's
start time, and the master's steps are paced half a period before the slave's, so the inputs of
step i reach the slave before its step i and its outputs the master before step i + 1; the
answer is the newest output PDU that came since the last step. HRT ends the run at the first
step without a fresh answer (`DeadlineMissed`).

Watchdog: when the answer for a step is not there by its deadline, the last outputs are held;
after `hold` seconds of simulation time without a fresh answer, the link's fail-safe outputs
(0 unless the scenario says otherwise) are applied; both transitions and the recovery are
logged with their times. Once in fail-safe the master no longer waits for the slave, so a dead
slave never holds up the run, and it asks the slave's state once a second (INF_state): a slave
that answers ALIVE has restarted, and is configured and started again (resync) before its
outputs count again.

Verdicts: each step's link status goes into the result as the component's columns `link.received`,
`link.dropped` (the link dropped this step's request), `link.late` (answers that came after
their deadline), `link.held` and `link.failsafe`; every step without a fresh answer is a miss,
recorded with its wall-clock time, step and sequence number (`misses`); `max_lost` and
`max_failsafe_steps` end the run with a RunError naming the link and the count once exceeded.
Transitions go to stderr at most once a second per link, the rest counted.

Network faults (a scenario's `links`) act on each step's request (the inputs, and in NRT the
STC_do_step with them): dropped, delayed (delay + uniform jitter), duplicated, held back behind
the next one (reordered), or lost in an outage window of simulation time. In NRT a dropped
request leaves the slave where it was: the next STC_do_step makes up the steps it missed.
"""

import heapq
import time
from array import array
from datetime import datetime, timezone
from typing import NamedTuple

import numpy as np

from seacosim.orchestration.dcp import OpMode, PduType as T, State as S
from seacosim.orchestration.dcp_master import CONTROL_TIMEOUT, Session, SessionError
from seacosim.orchestration.instance import RunError
from seacosim.orchestration.rate_limited import RateLimitedLog
from seacosim.orchestration.scenario import Link
from seacosim.orchestration.system import value_type

LINK_COLUMNS = ("received", "dropped", "late", "held", "failsafe")  # per step, as link.<name>
PROBE = 1.0  # s of wall time between two INF_state probes of a slave in fail-safe
MAX_PROBE = 30.0  # s between probes after failed resyncs, at most (the wait doubles each time)
RESYNC_TIMEOUT = 0.2  # s each request of a resync may take: the run goes on meanwhile
START_MARGIN = 1.5  # s from now, at least, to an SRT slave's first step (STC_run's whole seconds)


class LinkColumn(NamedTuple):
    """A column of the link's status in the result, where the master expects a model variable."""

    name: str


class DeadlineMissed(RunError):
    """Hard real time: a step without its answer in time ends the run (`seacosim hil` exits 3)."""

    exit_status = 3


def port_names(model):
    """(inputs, outputs): the component's Real inputs and outputs, in modelDescription order,
    the ones exchanged with its slave."""
    reals = [v for v in model.modelVariables if value_type(v) == "Real"]
    return [v.name for v in reals if v.causality == "input"], [v.name for v in reals if v.causality == "output"]


class RemoteInstance:
    def __init__(self, component, address, description, *, op_mode=OpMode.NRT, step_size, link=None, seed=0,
                 deadline=0.005, max_lost=None, max_failsafe_steps=None, pacer=None):
        self.name, self.model = component.name, component.model
        self.address, self.url = address, _url(address)
        inputs, outputs = port_names(self.model)
        variables = {v.name: v for v in self.model.modelVariables}
        self.output_names = outputs
        self.outputs = [variables[name] for name in outputs] + [LinkColumn(f"link.{c}") for c in LINK_COLUMNS]
        self.stderr = RateLimitedLog()
        self.session = Session(address, description, inputs, outputs, step_size, op_mode)
        # until the first exchange, the start values the slave declares (a served FMU: its own)
        self.inputs = {v.name: float(v.start or 0.0) for v in self.session.inputs}
        self.op_mode, self.pacer = op_mode, pacer
        self.link = link or Link()
        self.deadline = deadline
        self.rng = np.random.default_rng(seed)
        self.fmu = self  # the master calls instance.fmu.<FMI call>
        self.held_errors = []  # of an FMU's log, which it has none of: the master reads an instance's
        self.queue, self.held_back = [], None  # (release wall time, order, datagrams); a reordered request
        self.requests, self.values, self.fresh_time = 0, None, None
        self.missed_steps = 0  # NRT: steps the slave has not been told to make (dropped requests)
        self.phase, self.cycle = "idle", 0  # NRT: where the last request's exchange is; the request it belongs to
        self.state = "live"
        self.stats = {"sent": 0, "dropped": 0, "duplicated": 0, "reordered": 0, "received": 0, "late": 0,
                      "malformed": 0, "held_steps": 0, "held_for_drops": 0, "failsafe_steps": 0, "resyncs": 0}
        self.dropped = set()  # the request numbers the link dropped
        self.transitions = []
        self.max_lost, self.max_failsafe_steps = max_lost, max_failsafe_steps
        self.misses = []  # one record per step without a fresh answer
        self.round_trips = array("d")  # NRT: s from each request to its answer (8 bytes a step)
        self.status = dict.fromkeys(LINK_COLUMNS, 0)
        self.probed_at, self.probe_every = 0.0, PROBE

    # -- the FMI calls the master makes --

    def setupExperiment(self, startTime=0.0, stopTime=None, tolerance=None):
        self.start = startTime

    def enterInitializationMode(self):
        pass

    def set(self, names, values):
        for name, value in zip(names, values):
            if name in self.inputs:  # parameters are the slave's own
                self.inputs[name] = float(value)

    def exitInitializationMode(self):
        try:
            self.values = self._start()
        except SessionError as error:
            raise RunError(self.name, self.start, 3, [f"{self.url}: {error}"]) from None
        self.fresh_time, self.used = self.start, self.session.newest[0] if self.session.newest else None
        self.status = {**dict.fromkeys(LINK_COLUMNS, 0), "received": 1}
        self.stats["sent"] += 1  # the start: its answer, the initial outputs
        self.stats["received"] += 1

    def _start(self):
        """Configure and start the slave; SRT and HRT: the pacer's schedule set half a period
        before the slave's."""
        if self.op_mode == OpMode.NRT:
            return self.session.start(list(self.inputs.values()))
        at = self.pacer.real_time_start(START_MARGIN)  # one start for every slave of the run
        values = self.session.start(list(self.inputs.values()), start_time=at)
        self.pacer.anchor(at - time.time() + time.monotonic() - self.pacer.period / 2)
        return values

    def get_outputs(self):
        if self.requests > 0:
            t = self.step_time + self.step_size
            late = self.stats["late"]
            # in fail-safe, no wait; any answer that came in the meantime shows the slave is back
            failsafe = self.state == "failsafe"
            answer = self._answer(self.sent_at + (0.0 if failsafe else self.deadline))
            if answer is not None and self.op_mode == OpMode.NRT and self.cycle != self.requests:
                self.stats["late"] += 1  # the answer to an earlier request, through at last
                answer = answer if failsafe else None
            if answer is None and failsafe:
                answer = self._probe(t)
            dropped = self.requests in self.dropped
            status = {"received": int(answer is not None), "dropped": int(dropped), "late": self.stats["late"] - late,
                      "held": 0, "failsafe": 0}
            if answer is not None:
                if self.op_mode == OpMode.NRT:  # request to answer: a round trip of the protocol
                    self.round_trips.append(time.monotonic() - self.sent_at)
                self.stats["received"] += 1
                if self.state != "live":
                    self._transition("recovered", t)
                self.values, self.fresh_time = answer, t
            elif self.op_mode == OpMode.HRT:
                raise DeadlineMissed(self.name, t, 3, [f"link {self.name} ({self.url}): no answer to request "
                                                       f"{self.requests} within its {self.deadline * 1e3:g} ms "
                                                       "deadline (--hard-real-time)"])
            elif t - self.fresh_time < self.link.hold - 1e-9:
                if self.state == "live":
                    self._transition("hold", t)
                self.stats["held_steps"] += 1
                self.stats["held_for_drops"] += dropped  # else late: the slave or the host
                status["held"] = 1
            else:
                if self.state != "failsafe":
                    self._transition("failsafe", t)
                self.values = [self.link.failsafe.get(name, 0.0) for name in self.output_names]
                self.stats["failsafe_steps"] += 1
                status["failsafe"] = 1
            self.status = status
            if answer is None:
                self.misses.append({"wall_clock": datetime.now(timezone.utc).isoformat(timespec="microseconds"),
                                    "component": self.name, "step": self.requests, "sequence": self.data_seq,
                                    "time": t, "cause": "dropped" if dropped else "late",
                                    "state": "failsafe" if status["failsafe"] else "held"})
                self._check_limits(t)
        return {**dict(zip(self.output_names, self.values)), **{f"link.{c}": v for c, v in self.status.items()}}

    def _answer(self, until):
        """The outputs answering the last request, if they come by `until` (monotonic)."""
        session = self.session
        if self.op_mode != OpMode.NRT:  # the newest output PDU, if newer than the last one used
            if session.newest is None or session.newest[0] == self.used:
                session.receive(until, output=(self.used + 1) % 65536 if self.used is not None else 0)
            session.receive(time.monotonic())  # and all that came before it: the newest counts, not the first
            self._pump()
            if session.newest is not None and session.newest[0] != self.used:
                self.used = session.newest[0]
                return session.newest[1]
            return None
        if self.phase in ("idle", "answered"):  # none in flight (the link dropped it), or its answer taken
            session.receive(until)
            return None
        while True:  # NRT: STC_do_step, NTF COMPUTED, STC_send_outputs, the outputs
            self._pump()
            if self.phase == "stepping":
                if session.state != S.COMPUTED:
                    if session.receive(min(until, self._next_release()), state=(S.COMPUTED,)) is None:
                        if time.monotonic() >= until:
                            return None
                        continue
                self.send_outputs = session.send_outputs()
                self.phase = "sending"
            if self.phase == "sending":
                if session.receive(until, output=self.expected_output) is None:
                    return None
                self.phase = "answered"  # the slave goes back to RUNNING: the next request waits for that
            return session.newest[1]

    def _ready(self):
        """NRT: whether the slave is back in RUNNING, ready for the next request (its
        notification follows the outputs at once; a deadline's wait at most)."""
        if self.phase == "answered":
            session = self.session
            if session.state == S.RUNNING or session.receive(time.monotonic() + self.deadline,
                                                             state=(S.RUNNING,)) is not None:
                self.phase = "idle"
        return self.phase == "idle"

    @property
    def data_seq(self):
        return (self.session.data_seq - 1) % 65536

    def _probe(self, t):
        """Fail-safe: now and then ask the slave's state (once a second, less often after each
        failed resync); a restarted one is started again, each request given RESYNC_TIMEOUT."""
        now = time.monotonic()
        if now - self.probed_at < self.probe_every or now - self.session.heard < PROBE:  # a slave that talks
            return None
        session = self.session
        try:
            session.timeout = RESYNC_TIMEOUT
            session.request(T.INF_state)
            if not session.restarted and session.state != S.ALIVE:
                return None
            self.stderr.line(f"{self.name}: the slave at {self.url} restarted (state ALIVE); configuring and "
                             f"starting it again at t = {t:g} s")
            session.timeout = CONTROL_TIMEOUT  # its FMU's instantiation may take a while
            values = session.start(list(self.inputs.values()), register_timeout=RESYNC_TIMEOUT)
        except SessionError as error:
            if session.restarted or session.state == S.ALIVE:
                self.probe_every = min(2 * self.probe_every, MAX_PROBE)
                self.stderr.line(f"{self.name}: resync failed: {error}; next try in {self.probe_every:g} s")
            return None
        finally:
            session.timeout = CONTROL_TIMEOUT
            self.probed_at = time.monotonic()
        self.probe_every = PROBE
        self.stats["resyncs"] += 1
        self.transitions.append({"time": t, "state": "resynchronised"})
        self.phase, self.missed_steps = "idle", 0
        self.used = session.newest[0] if session.newest else None
        return values

    def _check_limits(self, t):
        lost = self.requests + 1 - self.stats["received"]
        where = f"link {self.name} ({self.url})"
        if self.max_lost is not None and lost > self.max_lost:
            raise RunError(self.name, t, 3, [f"{where}: {lost} requests lost ({len(self.dropped)} dropped by the link, "
                                             f"the rest late), more than --max-lost {self.max_lost}"])
        if self.max_failsafe_steps is not None and self.stats["failsafe_steps"] > self.max_failsafe_steps:
            raise RunError(self.name, t, 3, [f"{where}: {self.stats['failsafe_steps']} fail-safe steps, more than "
                                             f"--max-failsafe-steps {self.max_failsafe_steps}"])

    def doStep(self, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint=True):
        self.requests += 1
        self.step_time, self.step_size = currentCommunicationPoint, communicationStepSize
        self.sent_at = time.monotonic()
        datagrams = []
        self.session.send_inputs(list(self.inputs.values()), send=datagrams.append)
        if self.op_mode == OpMode.NRT:
            self._pump()
            if not self._ready():  # the last request is not through yet: it goes again, this one waits
                self.missed_steps += 1
                self._send([self._pending()], currentCommunicationPoint)
                return
            self.session.do_step(1 + self.missed_steps, send=datagrams.append)
            self.expected_output, self.cycle = self.session.next_output_seq(), self.requests
            self.phase = "stepping"
        if not self._send(datagrams, currentCommunicationPoint) and self.op_mode == OpMode.NRT:
            self.missed_steps += 1
            self.phase = "idle"
            self.session.seq = (self.session.seq - 1) % 65536  # the slave never saw that sequence id
        elif self.op_mode == OpMode.NRT:
            self.missed_steps = 0

    def _pending(self):
        return self.session.step_sent if self.phase == "stepping" else self.send_outputs  # sending, answered

    def terminate(self):
        pass

    def free(self):
        self.session.stop()

    # -- the link --

    def _send(self, datagrams, t):
        """One request through the link's faults; False if the link dropped it."""
        link, now = self.link, time.monotonic()
        if link.outage and link.outage[0] <= t <= link.outage[1] or self.rng.random() < link.drop:
            self.stats["dropped"] += 1
            self.dropped.add(self.requests)
            return False
        copies = 2 if self.rng.random() < link.duplicate else 1
        self.stats["duplicated"] += copies - 1
        delay = link.delay + (self.rng.uniform(-link.jitter, link.jitter) if link.jitter else 0.0)
        if self.rng.random() < link.reorder and self.held_back is None:
            self.held_back = (datagrams, copies)
            self.stats["reordered"] += 1
            return True
        for _ in range(copies):
            heapq.heappush(self.queue, (now + max(0.0, delay), self.stats["sent"], datagrams))
            self.stats["sent"] += 1
        if self.held_back is not None:  # the held-back request goes after this one
            held, n = self.held_back
            self.held_back = None
            for _ in range(n):
                heapq.heappush(self.queue, (now + max(0.0, delay), self.stats["sent"], held))
                self.stats["sent"] += 1
        self._pump()
        return True

    def _pump(self):
        now = time.monotonic()
        while self.queue and self.queue[0][0] <= now:
            for datagram in heapq.heappop(self.queue)[2]:
                try:
                    self.session.socket.send(datagram)
                except OSError:  # nobody listens (the slave died): the watchdog handles it
                    pass

    def _next_release(self):
        return self.queue[0][0] if self.queue else float("inf")

    def _transition(self, state, t):
        self.state = "live" if state == "recovered" else state
        self.transitions.append({"time": t, "state": state})
        self.stderr.line(f"{self.name}: {state} at t = {t:g} s")

    def report(self):
        lost = self.requests + 1 - self.stats["received"]  # requests (the start included) never answered in time
        trips = np.frombuffer(self.round_trips, dtype=float) * 1e3
        round_trip = {q: float(np.percentile(trips, int(q[1:]))) for q in ("p50", "p99")} if trips.size else None
        return {**self.stats, **{f"slave_{k}": v for k, v in self.session.stats.items()}, "lost": lost,
                "misses": len(self.misses), "transitions": self.transitions, "round_trip_ms": round_trip}


def _url(address):
    host, port = address[:2]
    return f"dcp+udp://{f'[{host}]' if ':' in host else host}:{port}"
