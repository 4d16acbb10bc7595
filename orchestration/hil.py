"""HIL-style runs (`seacosim hil`): the master paced to the wall clock, any component remote
over UDP, a scenario's component events and network faults, and a report of what was reached.
The master algorithm is Jacobi: a remote component's outputs of step i answer its inputs of
step i - 1."""

import csv
import json
from pathlib import Path

from seacosim.orchestration import wire
from seacosim.orchestration.cosim import DEFAULT_FMUS, RunResult, checked_scenario, logged_run
from seacosim.orchestration.algorithms import JACOBI
from seacosim.orchestration.instance import Instance
from seacosim.orchestration.realtime import Pacer
from seacosim.orchestration.remote import RemoteInstance
from seacosim.orchestration.scenario import Link
from seacosim.orchestration.shipped import resolve_system
from seacosim.orchestration.system import SystemFileError, apply_overrides, open_system

MIN_DEADLINE = 0.005  # s: an answer on loopback takes well under a millisecond


def parse_remotes(assignments):
    """{component: (host, port)} of COMPONENT=udp://HOST:PORT arguments."""
    remotes = {}
    for assignment in assignments:
        name, sep, address = assignment.partition("=")
        if not sep or not name:
            raise SystemFileError(f"--remote {assignment!r}: expected COMPONENT=udp://HOST:PORT")
        if name in remotes:
            raise SystemFileError(f"--remote {assignment!r}: {name} is given twice")
        try:
            remotes[name] = wire.parse_address(address)
        except ValueError as error:
            raise SystemFileError(f"--remote {assignment!r}: {error}") from None
        if remotes[name][1] == 0:
            raise SystemFileError(f"--remote {assignment!r}: port 0 is not an endpoint's port")
    return remotes


def write_misses(path, links):
    """Every step without a fresh answer of the remote components, one row each."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["wall_clock", "component", "step", "sequence", "time", "cause", "state"])
        writer.writeheader()
        for link in links:
            writer.writerows(link.misses)


def run_hil(system_path, *, remotes=(), factor=1.0, scenario=None, output=None, stop_time=None, sets=(),
            fmu_dir=DEFAULT_FMUS, port_map=None, deadline=None, max_lost=None, max_failsafe_steps=None, evaluate=None):
    """Run a system paced at `factor` times real time; returns (columns, rows, report). A remote
    answer later than `deadline` s of wall time after its request is held (default: the
    scenario link's deadline, else one communication period, at least 5 ms). A link that loses
    more than `max_lost` requests, or spends more than `max_failsafe_steps` steps in fail-safe,
    ends the run (RunError naming it). With `output`, every miss of every link also goes to
    <output>.misses.csv (wall-clock time, step, sequence number, cause), however the run ends.
    `evaluate(cosim.RunResult)`: what to say of the run (the CLI's metrics and plot), in
    report["metrics"]."""
    if deadline is not None and not deadline > 0:  # NaN too
        raise ValueError(f"--deadline must be > 0 s, got {deadline}")
    for option, value in (("--max-lost", max_lost), ("--max-failsafe-steps", max_failsafe_steps)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
            raise ValueError(f"{option} must be a whole number >= 0, got {value!r}")
    remotes = parse_remotes(remotes)
    with open_system(resolve_system(system_path), fmu_dir) as system:
        for name in remotes:
            if name not in system.components:
                raise SystemFileError(f"--remote {name}: system {system.name} has no component {name!r}")
        for assignment in sets:
            if assignment.partition(".")[0] in remotes:
                raise SystemFileError(f"--set {assignment!r}: {assignment.partition('.')[0]} is remote; its "
                                      "parameters are set where it is served")
        apply_overrides(system, sets)
        loaded = checked_scenario(scenario, system, stop_time, remote=set(remotes))
        if port_map:
            Path(port_map).write_text(json.dumps({name: wire.port_map(system.components[name].model, name)
                                                  for name in remotes}, indent=2) + "\n")
        pacer = Pacer(factor, system.step_size)
        links = loaded.links if loaded is not None else {}
        remote_instances = {}

        def instance(component):
            if component.name not in remotes:
                return Instance(component)
            link = links.get(component.name, Link())
            wait = deadline if deadline is not None else link.deadline if link.deadline is not None else \
                max(pacer.period, MIN_DEADLINE)
            remote_instances[component.name] = RemoteInstance(
                component, remotes[component.name], link, seed=loaded.seed if loaded else 0, deadline=wait,
                max_lost=max_lost, max_failsafe_steps=max_failsafe_steps)
            return remote_instances[component.name]

        try:
            columns, rows, events = logged_run(system, algorithm=JACOBI, scenario=loaded, output=output,
                                               stop_time=stop_time, pacer=pacer, instance_factory=instance)
        finally:
            if output:
                write_misses(Path(output).with_suffix(".misses.csv"), remote_instances.values())
        metrics = evaluate(RunResult(system, columns, rows, events)) if evaluate is not None else None
    report = pacer.report(len(rows))
    report["links"] = {name: inst.report() for name, inst in remote_instances.items()}
    report["events"] = events
    if metrics is not None:
        report["metrics"] = metrics
    return columns, rows, report
