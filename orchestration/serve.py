"""An FMU served as a DCP slave (`seacosim serve`): the other side of `hil --remote`, or of any
DCP master. The slave itself is `dcp_slave.Slave`; this module finds the component and runs it
until Ctrl-C or SIGTERM, then says what it received."""

import sys
from contextlib import contextmanager
from pathlib import Path

from fmpy import read_model_description

from seacosim.interrupts import check as check_interrupts, deferred
from seacosim.orchestration import dcpx, os_real_time, workdirs
from seacosim.orchestration.dcp_slave import Slave
from seacosim.orchestration.shipped import resolve_system
from seacosim.orchestration.system import Component, SystemFileError, open_system
from seacosim.outputs import refuse_onto

SCHEME = "dcp+udp://"


@contextmanager
def served_component(target, fmu_dir=None):
    """(Component, start time or None, the files it is read from) named by FMU.fmu or
    SYSTEM.COMPONENT (a shipped name, folder or .ssp)."""
    if target.endswith(".fmu"):
        if not Path(target).is_file():
            raise SystemFileError(f"FMU file not found: {target}")
        workdirs.check_archive(target, SystemFileError, "FMU")  # refused now, not at the first run
        yield Component(Path(target).stem, Path(target), {}, read_model_description(target)), None, {Path(target)}
        return
    system_name, dot, name = target.rpartition(".")
    if not dot:
        raise SystemFileError(f"{target!r} is neither an .fmu nor SYSTEM.COMPONENT")
    with open_system(resolve_system(system_name), fmu_dir) as system:
        if name not in system.components:
            raise SystemFileError(f"system {system.name} has no component {name!r}; it has "
                                  f"{', '.join(system.components)}")
        yield system.components[name], system.start_time, system.sources()


def parse_address(text, what="address"):
    """(host, port) of dcp+udp://HOST:PORT (IPv6 hosts in brackets); ValueError naming it otherwise."""
    rest = text[len(SCHEME):] if text.startswith(SCHEME) else None
    host, sep, port = (rest or "").rpartition(":")
    if rest is None or not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535 \
            or (":" in host) != (host.startswith("[") and host.endswith("]")):
        raise ValueError(f"{what} {text!r} is not {SCHEME}HOST:PORT (an IPv6 host in brackets)")
    return host.strip("[]"), int(port)


def serve(target, listen, fmu_dir=None, master=None, real_time=None):
    """Serve until interrupted; prints the address it listens on (port 0: a free one), then what
    the OS granted of `real_time` (`os_real_time.claim`'s report, asked before). `master`: the
    only host whose STC_register starts a session (default: any)."""
    address = parse_address(listen, "--listen")
    with served_component(target, fmu_dir) as (component, start_time, _):
        slave = Slave(component, address, start_time=start_time, master_host=master)
        print(f"serving {component.name} ({component.fmu.name}) as a DCP slave on {slave.address}", flush=True)
        if real_time:
            print(f"operating system: {os_real_time.summary(real_time)}", flush=True)
        try:
            slave.serve_forever(check_interrupts, deferred)
        except KeyboardInterrupt:
            pass
        finally:
            slave.close()
            stats, late = slave.report(), slave.report()["lateness_ms"]
            print(f"{component.name}: {stats['sessions']} sessions, {stats['steps']} steps; PDUs received "
                  f"{stats['received']}, outputs sent {stats['sent']}, malformed {stats['malformed']}, stale "
                  f"{stats['stale']}, foreign {stats['foreign']}, refused {stats['refused']}, queries while idle "
                  f"{stats['queries']}, gaps in the data {stats['data_gaps']}, failed sends {stats['send_failed']}; "
                  "real-time steps "
                  f"{stats['real_time_steps']}, lateness p50 {late['p50']:.3f} ms, p99 {late['p99']:.3f} ms, max "
                  f"{late['max']:.3f} ms, overruns {stats['overruns']}", flush=True)
            sys.stdout.flush()


def describe(target, listen, fmu_dir, path):
    """Write the slave description `serve` would give `target` on `listen` (its port as given)."""
    host, port = parse_address(listen, "--listen")
    with served_component(target, fmu_dir) as (component, _, sources):
        refuse_onto({"--describe": path}, sources, SystemFileError)
        Path(path).write_text(dcpx.describe(component.model, component.name, host, port), encoding="utf-8")
