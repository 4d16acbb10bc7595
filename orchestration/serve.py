"""An FMU served as a remote component (`seacosim serve`): the other side of `hil --remote`.

It answers the master's packets (`wire.py`): INIT starts a fresh instance (the component's
parameters from its system, if it came from one) and answers the outputs at the start time;
each INPUTS packet sets the inputs, steps, and answers the outputs after the step. A packet
that is malformed, or older than the last one answered, is counted and ignored; a lost one
just means that the next step starts from the time the next packet carries.

A session belongs to its master: the address and port whose INIT started it. Any packet from
another sender (an INIT, a BYE, inputs with any sequence number) is foreign: counted, logged
on stderr at most once a second, and ignored, so it cannot restart, stop or reorder the
session. The session ends with its master's BYE, or after `idle` s without a packet from it
(a master that died), when the next INIT may come from anyone. A packet is handled whole
before Ctrl-C or SIGTERM is taken, so `serve` exits cleanly whatever it was sent.
"""

import json
import socket
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from fmpy import read_model_description

from seacosim.interrupts import check as check_interrupts, deferred
from seacosim.orchestration import wire, workdirs
from seacosim.orchestration.rate_limited import RateLimitedLog
from seacosim.orchestration.instance import Instance
from seacosim.orchestration.shipped import resolve_system
from seacosim.orchestration.system import Component, SystemFileError, open_system


@contextmanager
def served_component(target, fmu_dir=None):
    """The Component named by FMU.fmu or SYSTEM.COMPONENT (a shipped name, folder or .ssp)."""
    if target.endswith(".fmu"):
        if not Path(target).is_file():
            raise SystemFileError(f"FMU file not found: {target}")
        workdirs.check_archive(target, SystemFileError, "FMU")  # refused now, not at the first run
        yield Component(Path(target).stem, Path(target), {}, read_model_description(target))
        return
    system_name, dot, name = target.rpartition(".")
    if not dot:
        raise SystemFileError(f"{target!r} is neither an .fmu nor SYSTEM.COMPONENT")
    with open_system(resolve_system(system_name), fmu_dir) as system:
        if name not in system.components:
            raise SystemFileError(f"system {system.name} has no component {name!r}; it has "
                                  f"{', '.join(system.components)}")
        yield system.components[name]


SESSION_IDLE = 5.0  # s without a packet from its master after which a session is over
POLL = 0.2  # s between two looks for Ctrl-C while no packet comes


class Endpoint:
    """One served component on one UDP socket."""

    def __init__(self, component, address, idle=SESSION_IDLE):
        self.component = component
        self.map = wire.port_map(component.model, component.name)
        self.counts = {wire.INIT: 0, wire.INPUTS: len(self.map["inputs"]), wire.BYE: 0}
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(address)
        self.instance, self.last = None, -1
        self.owner, self.owner_seen, self.idle = None, 0.0, idle  # the session's master and when it last sent
        self.stderr = RateLimitedLog()  # the lines about foreign packets
        self.stats = {"received": 0, "answered": 0, "malformed": 0, "stale": 0, "foreign": 0, "runs": 0}

    @property
    def address(self):
        host, port = self.socket.getsockname()
        return f"udp://{host}:{port}"

    def serve_forever(self):
        self.socket.settimeout(POLL)
        while True:
            check_interrupts()
            try:
                packet, sender = self.socket.recvfrom(65536)
            except TimeoutError:
                continue
            with deferred():  # Ctrl-C after the packet, never inside the FMU's calls
                self.handle(packet, sender)

    def _foreign(self, sender):
        """Whether a packet from `sender` is not the session's master's (and so ignored)."""
        now = time.monotonic()
        if self.owner is not None and sender != self.owner and now - self.owner_seen > self.idle:
            print(f"{self.component.name}: the session of {self.owner[0]}:{self.owner[1]} is over ({self.idle:g} s "
                  "without a packet)", file=sys.stderr, flush=True)
            self._stop()
        if self.owner is None or sender == self.owner:
            return False
        self.stats["foreign"] += 1
        self.stderr.line(f"{self.component.name}: ignored a packet from {sender[0]}:{sender[1]}, not the session's "
                         f"master {self.owner[0]}:{self.owner[1]} ({self.stats['foreign']} foreign in all)")
        return True

    def handle(self, packet, sender):
        self.stats["received"] += 1
        if self._foreign(sender):
            return
        try:
            kind, sequence, at, step, values = wire.decode(packet, self.counts)
        except wire.Malformed:
            self.stats["malformed"] += 1
            return
        if self.owner is None and kind != wire.INIT:  # no session: only an INIT starts one
            self.stats["stale"] += 1
            return
        self.owner_seen = time.monotonic()
        try:
            if kind == wire.INIT:
                self._start(at)
                self.owner, self.last = sender, 0
            elif kind == wire.BYE:
                self._stop()
                return
            elif self.instance is None or sequence <= self.last:
                self.stats["stale"] += 1
                return
            else:
                self.instance.set(self.map["inputs"], values)
                self.instance.fmu.doStep(currentCommunicationPoint=at, communicationStepSize=step)
                self.last, at = sequence, at + step
            outputs = self.instance.get_outputs()
        except Exception as error:  # fmpy's FMICallException: no answer, the master's watchdog acts
            print(f"{self.component.name}: {error}", file=sys.stderr, flush=True)
            return
        self.socket.sendto(wire.encode(wire.OUTPUTS, sequence, at, 0.0,
                                       [float(outputs[name]) for name in self.map["outputs"]]), sender)
        self.stats["answered"] += 1

    def _start(self, at):
        self._stop()
        self.instance = Instance(self.component)
        fmu = self.instance.fmu
        fmu.setupExperiment(startTime=at)
        fmu.enterInitializationMode()
        if self.component.parameters:
            self.instance.set(list(self.component.parameters), list(self.component.parameters.values()))
        fmu.exitInitializationMode()
        self.stats["runs"] += 1

    def _stop(self):
        self.owner = None
        if self.instance is not None:
            self.instance.free()
            self.instance = None

    def close(self):
        self._stop()
        self.socket.close()


def serve(target, listen, fmu_dir=None, port_map=None):
    """Serve until interrupted; prints the address it listens on (port 0: a free one)."""
    address = wire.parse_address(listen)
    with served_component(target, fmu_dir) as component:
        endpoint = Endpoint(component, address)
        if port_map:
            Path(port_map).write_text(json.dumps(endpoint.map, indent=2) + "\n")
        print(f"serving {component.name} ({component.fmu.name}) on {endpoint.address}", flush=True)
        try:
            endpoint.serve_forever()
        except KeyboardInterrupt:
            pass
        finally:
            endpoint.close()
            stats = endpoint.stats
            print(f"{component.name}: {stats['runs']} sessions; packets received {stats['received']}, answered "
                  f"{stats['answered']}, malformed {stats['malformed']}, stale {stats['stale']}, foreign "
                  f"{stats['foreign']}", flush=True)
