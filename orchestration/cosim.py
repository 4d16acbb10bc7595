"""Co-simulation runs as the command line asks for them: a system (shipped name, folder or .ssp),
overrides, an algorithm, a scenario, a result CSV."""

import csv
import sys
from dataclasses import dataclass
from pathlib import Path

from seacosim.orchestration.algorithms import GAUSS_SEIDEL
from seacosim.orchestration.master import run
from seacosim.orchestration.scenario import ScenarioRun, check_scenario, load_scenario
from seacosim.outputs import refuse_onto
from seacosim.orchestration.shipped import resolve_system
from seacosim.orchestration.system import SystemFileError, apply_overrides, open_system

DEFAULT_FMUS = Path("build") / "fmus"  # where `seacosim build` writes, in the working directory


@dataclass
class RunResult:
    system: object
    columns: list
    rows: list
    events: list  # the scenario events applied: dicts of time, component, variable, action, value


def run_system(system_path, *, sets=(), algorithm=GAUSS_SEIDEL, stop_time=None, output=None, step_size=None,
               fmu_dir=DEFAULT_FMUS, scenario=None, plot=None):
    """Check and run a system, with the component events of a scenario file; returns a RunResult.
    An archive's extraction folder is removed before this returns, whether the run succeeded or
    not. With `output`, the events applied also go to <output>.events.csv. `plot`: the figure a
    caller will draw, refused here with the outputs if it would overwrite an input."""
    with open_system(resolve_system(system_path), fmu_dir) as system:
        refuse_overwriting(system, written(output, plot=plot), scenario)
        apply_overrides(system, sets)
        loaded = checked_scenario(scenario, system, stop_time)
        columns, rows, events = logged_run(system, algorithm=algorithm, scenario=loaded, output=output,
                                           stop_time=stop_time, step_size=step_size)
    return RunResult(system, columns, rows, events)


def refuse_overwriting(system, outputs, scenario=None):
    """SystemFileError naming the option for an output (option -> path, None for none) that is a
    file the run reads (the system's files, its FMUs, the scenario; a link to one too), or that
    two options name (`outputs.refuse_onto`)."""
    refuse_onto(outputs, system.sources() | ({Path(scenario)} if scenario else set()), SystemFileError)


def checked_scenario(path, system, stop_time, remote=()):
    """The scenario file at `path` checked against `system` for a run to `stop_time` (default the
    system's); None without a file."""
    if path is None:
        return None
    loaded = load_scenario(path)
    stop = stop_time if stop_time is not None else system.stop_time
    check_scenario(loaded, system, system.start_time, stop if stop is not None else float("inf"), remote)
    for name in sorted(set(loaded.links) - set(remote)):
        system.warnings.append(f"{path}: links: {name} is not remote in this run (seacosim hil --remote "
                               f"{name}=...): its network faults do not apply")
    return loaded


def written(output, *side_files, plot=None):
    """{option: path} of the files a run with `output` and `plot` writes: the result, its
    .events.csv and the `side_files` suffixes (hil's .misses.csv), the figure."""
    files = {"--plot": plot}
    if output is not None:
        files.update({"--output": Path(output), **{f"--output (its {suffix})": Path(output).with_suffix(suffix)
                                                   for suffix in (".events.csv", *side_files)}})
    return files


def logged_run(system, *, algorithm, scenario, output=None, **options):
    """`master.run` with a loaded scenario's events (None: none), which go to <output>.events.csv
    however the run ends; returns (columns, rows, the events applied)."""
    for warning in system.warnings:
        print(f"warning: {warning}", file=sys.stderr)  # stdout may be a JSON result
    events = ScenarioRun(scenario) if scenario is not None else None
    if output:
        Path(output).parent.mkdir(parents=True, exist_ok=True)
    try:
        columns, rows = run(system, algorithm=algorithm, output=output, scenario=events, **options)
    finally:
        if output and events is not None:
            write_events(Path(output).with_suffix(".events.csv"), events.log)
    return columns, rows, events.log if events is not None else []


def write_events(path, log):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["time", "component", "variable", "action", "value"])
        writer.writeheader()
        writer.writerows(log)
