"""HIL-style runs (`seacosim hil`): the master paced to the wall clock, any component a remote
DCP slave over UDP (`remote.py`), a scenario's component events and network faults, and a
report of what was reached. The master algorithm is Jacobi: a remote component's outputs of
step i answer its inputs of step i - 1."""

import csv
from pathlib import Path

from seacosim.orchestration import dcpx
from seacosim.orchestration.dcp import OpMode
from seacosim.orchestration.cosim import DEFAULT_FMUS, RunResult, checked_scenario, logged_run, refuse_overwriting, written
from seacosim.orchestration.algorithms import JACOBI
from seacosim.orchestration.master import held
from seacosim.orchestration.realtime import Pacer
from seacosim.orchestration.remote import RemoteInstance
from seacosim.orchestration.serve import parse_address
from seacosim.orchestration.scenario import Link
from seacosim.orchestration.shipped import resolve_system
from seacosim.orchestration.system import SystemFileError, apply_overrides, open_system

MIN_DEADLINE = 0.005  # s: an answer on loopback takes well under a millisecond


def parse_remotes(assignments):
    """{component: (host, port)} of COMPONENT=dcp+udp://HOST:PORT arguments."""
    remotes = {}
    for name, address in assignments_of("--remote", assignments, "dcp+udp://HOST:PORT").items():
        try:
            remotes[name] = parse_address(address)
        except ValueError as error:
            raise SystemFileError(f"--remote {name}={address}: {error}") from None
        if remotes[name][1] == 0:
            raise SystemFileError(f"--remote {name}={address}: port 0 is not a slave's port")
    return remotes


def assignments_of(option, assignments, value):
    """{name: text} of NAME=TEXT arguments, each name once."""
    named = {}
    for assignment in assignments:
        name, sep, text = assignment.partition("=")
        if not sep or not name:
            raise SystemFileError(f"{option} {assignment!r}: expected COMPONENT={value}")
        if name in named:
            raise SystemFileError(f"{option} {assignment!r}: {name} is given twice")
        named[name] = text
    return named


def op_mode(factor, mode=None, hard_real_time=False):
    """The DCP operating mode of the run's slaves: HRT on request, else `mode` (nrt or srt),
    else SRT at real time and NRT at any other factor (a real-time slave keeps the wall clock's
    pace, not the master's)."""
    if hard_real_time or mode in ("srt", "hrt"):
        if factor != 1.0:
            raise ValueError(f"{'--hard-real-time' if hard_real_time else '--op-mode srt'} runs at real time: "
                             f"--real-time-factor must be 1, got {factor:g} (NRT keeps any factor)")
        return OpMode.HRT if hard_real_time or mode == "hrt" else OpMode.SRT
    if mode not in (None, "nrt"):
        raise ValueError(f"--op-mode must be nrt or srt, got {mode!r}")
    return OpMode.SRT if mode is None and factor == 1.0 else OpMode.NRT


def write_misses(path, links):
    """Every step without a fresh answer of the remote components, one row each."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["wall_clock", "component", "step", "sequence", "time", "cause", "state"])
        writer.writeheader()
        for link in links:
            writer.writerows(link.misses)


def run_hil(system_path, *, remotes=(), factor=1.0, scenario=None, output=None, stop_time=None, step_size=None,
            sets=(), fmu_dir=DEFAULT_FMUS, descriptions=(), mode=None, hard_real_time=False, catch_up="burst",
            deadline=None, max_lost=None, max_failsafe_steps=None, evaluate=None, plot=None):
    """Run a system paced at `factor` times real time; returns (columns, rows, report). Each
    remote component is a DCP slave, described by its COMPONENT=FILE.dcpx of `descriptions` or
    else by the description `seacosim serve` gives its FMU, run in `op_mode(factor, mode,
    hard_real_time)`. A remote answer later than `deadline` s of wall time after its request is
    held (default: the scenario link's deadline, else one communication period, at least 5 ms;
    in hard real time it ends the run, exit status 3). `catch_up`: the pacing after a late
    step (`realtime.py`). A link that loses
    more than `max_lost` requests, or spends more than `max_failsafe_steps` steps in fail-safe,
    ends the run (RunError naming it). With `output`, every miss of every link also goes to
    <output>.misses.csv (wall-clock time, step, sequence number, cause), however the run ends.
    `evaluate(cosim.RunResult)`: what to say of the run (the CLI's metrics and `plot`), in
    report["metrics"]."""
    if deadline is not None and not deadline > 0:  # NaN too
        raise ValueError(f"--deadline must be > 0 s, got {deadline}")
    for option, value in (("--max-lost", max_lost), ("--max-failsafe-steps", max_failsafe_steps)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
            raise ValueError(f"{option} must be a whole number >= 0, got {value!r}")
    remotes = parse_remotes(remotes)
    files = assignments_of("--dcpx", descriptions, "FILE.dcpx")
    mode = op_mode(factor, mode, hard_real_time)
    with open_system(resolve_system(system_path), fmu_dir) as system:
        refuse_overwriting(system, written(output, ".misses.csv", plot=plot), scenario)
        for name in [*remotes, *files]:
            if name not in system.components:
                raise SystemFileError(f"--remote/--dcpx {name}: system {system.name} has no component {name!r}")
        for name in set(files) - set(remotes):
            raise SystemFileError(f"--dcpx {name}: {name} is not remote (--remote {name}=dcp+udp://HOST:PORT)")
        described = {name: dcpx.read(files[name]) if name in files else
                     dcpx.from_model(system.components[name].model, name) for name in remotes}
        for assignment in sets:
            if assignment.partition(".")[0] in remotes:
                raise SystemFileError(f"--set {assignment!r}: {assignment.partition('.')[0]} is remote; its "
                                      "parameters are set where it is served")
        apply_overrides(system, sets)
        loaded = checked_scenario(scenario, system, stop_time, remote=set(remotes))
        h = step_size if step_size is not None else system.step_size
        if h is None or not h > 0:
            raise SystemFileError(f"step size {h} must be > 0 (--step-size, or the SSD's annotation)")
        pacer = Pacer(factor, h, catch_up)
        links = loaded.links if loaded is not None else {}
        remote_instances = {}

        def instance(component):
            if component.name not in remotes:
                return held(component)
            link = links.get(component.name, Link())
            wait = deadline if deadline is not None else link.deadline if link.deadline is not None else \
                max(pacer.period, MIN_DEADLINE)
            remote_instances[component.name] = RemoteInstance(
                component, remotes[component.name], described[component.name], op_mode=mode, step_size=h, link=link,
                seed=loaded.seed if loaded else 0, deadline=wait, max_lost=max_lost,
                max_failsafe_steps=max_failsafe_steps, pacer=pacer)
            return remote_instances[component.name]

        try:
            columns, rows, events = logged_run(system, algorithm=JACOBI, scenario=loaded, output=output,
                                               stop_time=stop_time, step_size=h, pacer=pacer,
                                               instance_factory=instance)
        finally:
            if output:
                write_misses(Path(output).with_suffix(".misses.csv"), remote_instances.values())
        metrics = evaluate(RunResult(system, columns, rows, events)) if evaluate is not None else None
    report = pacer.report(len(rows))
    report["op_mode"] = mode.name
    report["links"] = {name: inst.report() for name, inst in remote_instances.items()}
    report["events"] = events
    if metrics is not None:
        report["metrics"] = metrics
    return columns, rows, report
