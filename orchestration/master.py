"""The fixed-step co-simulation master's execution, shaped as libcosim shapes it: an algorithm
(`algorithms.py`: the step's order of reads and sets), manipulators that change what a
component is given (a scenario's events), observers told of each completed step
(`observers.py`: the finite-value check, the row spool, the result CSV; a HIL run adds its
own), and a pacer that says when each step starts. A system may mix FMI 2.0 and FMI 3.0 FMUs.

An FMU that reports an error, or an output that is NaN or infinite, stops the run; the rows up
to that time are kept and RunError names the FMU, the time and the status or the output.

The run's length must be a whole number of steps: a step size that does not divide it is
refused before any FMU is instantiated, so no step ends past the stop time.
"""

import math

from seacosim.conventions import MAX_STEPS
from seacosim.interrupts import check as check_interrupts, deferred
from seacosim.orchestration.algorithms import GAUSS_SEIDEL, algorithm as make_algorithm
from seacosim.orchestration.instance import Instance, RunError, call, taken_errors
from seacosim.orchestration.observers import FiniteValues, HeldErrors, ResultCsv, RowSpool, SimulatedTime
from seacosim.orchestration.step_calls import step_calls
from seacosim.orchestration.system import SystemFileError
from seacosim.orchestration.units import IDENTITY


def run(system, *, algorithm=GAUSS_SEIDEL, stop_time=None, step_size=None, output=None, scenario=None, pacer=None,
        instance_factory=None, observers=()):
    """Run the system; returns (column names, rows). `output`: a result CSV (`observers.ResultCsv`);
    `scenario` (a `scenario.ScenarioRun`): a manipulator, each component's inputs and tunable
    parameters at each step are what it makes of them; `pacer` (`realtime.Pacer`): each step
    starts when it says; `instance_factory(component)`: the instance of each component (a HIL
    run gives remote components a `remote.RemoteInstance`); `observers`: told of each step after
    the built-in ones. The rows come back as an (n, columns) float array mapped from a temporary
    file (`observers.RowSpool`), so a long run does not grow in memory."""
    steps = make_algorithm(algorithm, system)
    start = system.start_time
    stop = stop_time if stop_time is not None else system.stop_time
    h = step_size if step_size is not None else system.step_size
    n_steps = step_count(system.name, start, stop, h)
    manipulators = [scenario] if scenario is not None else []
    inputs_of = {name: [] for name in system.components}
    for c in system.connections:
        inputs_of[c.target].append(c)
    input_names = {name: [c.input for c in links] for name, links in inputs_of.items()}
    instances, outputs = {}, {}
    spool = RowSpool()
    told = [FiniteValues(instances), HeldErrors(instances), spool,
            SimulatedTime(system.name, start, start + n_steps * h)]
    try:
        if output is not None:
            told.append(ResultCsv(output))
        told.extend(observers)
        with deferred():  # Ctrl-C and SIGTERM between steps, not inside an FMU's Python code
            for name in steps.order:
                instances[name] = (instance_factory or held)(system.components[name])
            columns = ["time"] + [f"{name}.{v.name}" for name in steps.order for v in instances[name].outputs]
            for observer in told:
                observer.start(columns)
            for name in steps.order:
                _initialise(instances[name], system.components[name], start, stop)

            calls = {name: step_calls(instances[name], input_names[name]) for name in steps.order}
            # each input's source as (component, index in its outputs, unit conversion or None)
            places = {name: {v.name: k for k, v in enumerate(instances[name].outputs)} for name in steps.order}
            sources = {name: [(c.source, places[c.source][c.output], None if c.convert == IDENTITY else c.convert)
                              for c in links] for name, links in inputs_of.items()}

            def read(name):
                outputs[name] = call(instances[name], t, calls[name].get)

            def write(name):
                values = [outputs[source][k] if convert is None else convert(outputs[source][k])
                          for source, k, convert in sources[name]]
                names = input_names[name]
                for manipulator in manipulators:  # it may add names (a parameter it overrides)
                    names, values = manipulator.values_for(name, t, names, values)
                if names == input_names[name]:
                    if names:
                        call(instances[name], t, calls[name].set, values)
                elif names:
                    call(instances[name], t, instances[name].set, names, values)

            for i in range(n_steps + 1):
                t = start + i * h  # read and write see this step's t
                check_interrupts()
                if pacer is not None:
                    pacer.wait(i)
                steps.exchange(read, write)
                row = [t]
                for name in steps.order:
                    row += outputs[name]
                for observer in told:
                    observer.step(t, row)
                if i == n_steps:
                    break
                for name in steps.order:
                    call(instances[name], t, calls[name].do_step, t, h)
            return columns, spool.array()
    finally:
        for observer in told:
            observer.close()
        for inst in instances.values():
            inst.free()


def check_initialisation(system):
    """What a run does before its first step and nothing more, for `validate`: each component
    instantiated and initialised with the system's parameters, then freed; RunError naming the
    FMU that refuses them (`_initialise`: a lambda without a row in the coefficient table, say)."""
    for component in system.components.values():
        inst = held(component)
        try:
            _initialise(inst, component, system.start_time, system.stop_time)
        finally:
            inst.free()


def _initialise(inst, component, start, stop):
    """Set up and initialise with the system's parameters; RunError with the errors the FMU
    logged (a value it refused), before any step, rather than at the first step it refuses."""
    call(inst, start, inst.fmu.setupExperiment, startTime=start, stopTime=stop)
    call(inst, start, inst.fmu.enterInitializationMode)
    if component.parameters:
        call(inst, start, inst.set, list(component.parameters), list(component.parameters.values()))
    call(inst, start, inst.fmu.exitInitializationMode)
    errors = taken_errors(inst)
    if errors:
        raise RunError(component.name, start, 3, errors)


def held(component):
    """The Instance of a component whose errors the master says (`instance.hold_errors`)."""
    return Instance(component, hold_errors=True)


def step_count(name, start, stop, h):
    """The number of steps of h from start to stop; SystemFileError unless both are finite, h > 0
    and h divides the run's length (to 1e-9 of a step)."""
    if stop is None or h is None:
        raise SystemFileError(f"{name}: no stop time or step size (set them in the SSD or on the command line)")
    for what, value in (("start time", start), ("stop time", stop), ("step size", h)):
        if not math.isfinite(value):
            raise SystemFileError(f"{what} {value} is not finite")
    if not h > 0:
        raise SystemFileError(f"step size {h} must be > 0")
    if not stop > start:
        raise SystemFileError(f"stop time {stop} must be after start time {start}")
    steps = (stop - start) / h
    if not steps <= MAX_STEPS:  # inf too
        raise SystemFileError(f"the run from {start:g} to {stop:g} s in steps of {h:g} s has {steps:.3g} steps, "
                              f"more than {MAX_STEPS:.0e}")
    if steps < 1.0 - 1e-9 or abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        raise SystemFileError(f"step size {h} s does not divide the run from {start:g} to {stop:g} s "
                              f"({steps:.6g} steps); choose a step size or stop time that gives whole steps")
    return round(steps)
