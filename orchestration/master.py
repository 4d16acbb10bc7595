"""Fixed-step co-simulation master over fmpy's FMI 2.0 and FMI 3.0 APIs (a system may mix them:
an FMI 3.0 FMU is driven through `fmi3_driver.Fmi3Driver`, which takes the FMI 2.0 calls).

Gauss-Seidel (default): at each communication point t_i the inputs are resolved in dependency
order, following the outputs' direct feedthrough declared in each modelDescription (an output
that depends on an input of its own FMU at the same instant); then every FMU steps from t_i
with inputs of t_i. This reproduces the papers' discrete-time equations (plant outputs ->
controller -> power model, then all advance). An algebraic loop is refused.

Jacobi: every FMU steps on the outputs read at t_i before any input of t_i is set, so an output
with direct feedthrough reaches its consumer one step late. This is what libcosim's fixed-step
algorithm and fmpy's simulate_ssp do.

An FMU that reports an error, or an output that is NaN or infinite, stops the run; the rows up
to that time are kept and RunError names the FMU, the time and the status or the output.

The run's length must be a whole number of steps: a step size that does not divide it is
refused before any FMU is instantiated, so no step ends past the stop time.
"""

import csv
import fcntl
import io
import math
import shutil
import sys
import tempfile
import time

from ctypes import byref

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

from seacosim.orchestration import workdirs
from seacosim.orchestration.fmi3_driver import Fmi3Driver
from seacosim.conventions import MAX_STEPS
from seacosim.interrupts import check as check_interrupts, deferred
from seacosim.orchestration.system import SystemFileError, value_type

GAUSS_SEIDEL, JACOBI = "gauss-seidel", "jacobi"
STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}


FLUSH_SECONDS = 1.0  # a result CSV is on disk at most this much wall time behind the run


class RunError(RuntimeError):
    def __init__(self, component, time, status, log):
        detail = "; ".join(log[-3:]) if log else "no message"
        super().__init__(f"FMU {component} failed at t = {time:g} s with status {STATUS.get(status, status)}: {detail}")
        self.component, self.time, self.status = component, time, status


class Instance:
    """One FMU instance of a component, with its variables, outputs and log."""

    def __init__(self, component):
        self.name = component.name
        self.model = component.model
        self.variables = {v.name: v for v in self.model.modelVariables}
        self.outputs = [v for v in self.model.modelVariables if v.causality == "output"]
        self.output_vrs = [v.valueReference for v in self.outputs]
        # each variable's type as SSP names it (FMI 3.0's Float64 is a Real), and the outputs read
        # each step split by the call that reads them, worked out once
        self._kinds = {v.name: value_type(v) for v in self.model.modelVariables}
        reals = [v for v in self.outputs if self._kinds[v.name] == "Real"]
        others = [v for v in self.outputs if self._kinds[v.name] != "Real"]
        self._output_calls = [([v.name for v in group], [v.valueReference for v in group]) for group in (reals, others)]
        self.log = []
        self.unzipdir = workdirs.extract(component.fmu, "fmu", SystemFileError, "FMU")  # removed when freed
        fmi3 = self.model.fmiVersion.startswith("3")
        self.fmu = (Fmi3Driver if fmi3 else FMU2Slave)(
            guid=self.model.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.model.coSimulation.modelIdentifier,
            instanceName=component.name,
        )
        _INSTANCES[self.name] = self
        try:
            if fmi3:  # FMI 3.0's logger is no variadic C call: one per instance, no routing
                self.fmu.instantiate(self.record)
            else:
                self.fmu.instantiate(callbacks=_callbacks(), loggingOn=True)
        except Exception:  # fmpy raises a plain Exception when the instantiation returns NULL
            _INSTANCES.pop(self.name, None)
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            call = "fmi3InstantiateCoSimulation" if fmi3 else "fmi2Instantiate"
            raise RunError(self.name, 0.0, 3, self.log or [f"{call} returned NULL"]) from None

    def record(self, status, text):
        self.log.append(f"[{STATUS.get(status, status)}] {text}")
        if status >= 1:  # stderr: stdout may be a JSON result
            print(f"{self.name}: [{STATUS.get(status, status)}] {text}", file=sys.stderr)

    def set(self, names, values):
        by_type = {}
        for name, value in zip(names, values):
            kind = self._kinds[name]
            by_type.setdefault(kind, ([], []))
            by_type[kind][0].append(self.variables[name].valueReference)
            by_type[kind][1].append(value)
        for kind, (vrs, vals) in by_type.items():
            if kind == "Real":
                self.fmu.setReal(vrs, [float(v) for v in vals])
            elif kind in ("Integer", "Enumeration"):
                self.fmu.setInteger(vrs, [int(float(v)) for v in vals])
            elif kind == "Boolean":
                self.fmu.setBoolean(vrs, [str(v).lower() in ("1", "true") for v in vals])
            elif kind == "String":
                self.fmu.setString(vrs, [str(v) for v in vals])
            else:
                raise SystemFileError(f"component {self.name}: variables of type {kind} are not supported")

    def get_outputs(self):
        (reals, real_vrs), (ints, int_vrs) = self._output_calls
        values = dict(zip(reals, self.fmu.getReal(real_vrs)))
        if ints:
            values.update(zip(ints, self.fmu.getInteger(int_vrs)))
        return values

    def free(self):
        try:
            self.fmu.terminate()
        except FMICallException:
            pass
        self.fmu.freeInstance()
        _INSTANCES.pop(self.name, None)
        shutil.rmtree(self.unzipdir, ignore_errors=True)


# fmpy's native proxy, which formats the variadic C logger call, holds one Python logger for
# the process: it routes each message to its Instance by the instance name the FMU passes.
_INSTANCES = {}
_CALLBACKS = []


def _route(env, instance_name, status, category, message):
    name = instance_name.decode(errors="replace") if instance_name else ""
    text = message.decode(errors="replace") if message else ""
    target = _INSTANCES.get(name)
    if target is not None:
        target.record(status, text)
    else:
        print(f"{name}: [{STATUS.get(status, status)}] {text}", file=sys.stderr)


def _callbacks():
    if not _CALLBACKS:
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(_route)
        callbacks.allocateMemory = defaultCallbacks.allocateMemory
        callbacks.freeMemory = defaultCallbacks.freeMemory
        addLoggerProxy(byref(callbacks))
        _CALLBACKS.append(callbacks)
    return _CALLBACKS[0]


def feedthrough(model):
    """{output name: set of input names it depends on directly} from ModelStructure/Outputs."""
    result = {}
    for unknown in model.outputs:
        deps = unknown.dependencies
        inputs = {v.name for v in model.modelVariables if v.causality == "input"}
        result[unknown.variable.name] = inputs if deps is None else {d.name for d in deps if d.name in inputs}
    return result


def resolution_order(system):
    """Components in an order where every feedthrough output is final before it is read."""
    feeds = {name: feedthrough(c.model) for name, c in system.components.items()}
    before = {name: set() for name in system.components}
    for c in system.connections:
        if feeds[c.source].get(c.output):
            before[c.target].add(c.source)
    order, done, visiting = [], set(), []

    def visit(name):
        if name in done:
            return
        if name in visiting:
            loop = visiting[visiting.index(name):] + [name]
            raise SystemFileError("algebraic loop under Gauss-Seidel: " + " -> ".join(reversed(loop)))
        visiting.append(name)
        for other in sorted(before[name]):
            visit(other)
        visiting.pop()
        done.add(name)
        order.append(name)

    for name in system.components:
        visit(name)
    return order


def run(system, algorithm=GAUSS_SEIDEL, stop_time=None, step_size=None, output=None, scenario=None, pacer=None,
        instance_factory=None):
    """Run the system; returns (column names, rows). With `output`, the rows also go to a CSV
    in the FMI cross-check format (time first, quoted names), flushed as they come, so a run
    that fails midway leaves its results up to the failure. With `scenario` (a
    `scenario.ScenarioRun`), each component's inputs and tunable parameters at each step are
    what the scenario makes of them; its log lists the events applied. With `pacer`
    (`realtime.Pacer`), each step starts when the pacer says; `instance_factory(component)`
    makes the instance of each component (default: an FMU `Instance`; a HIL run gives remote
    components a `remote.RemoteInstance`). The rows come back as an (n, columns) float array
    mapped from a temporary file (`RowSpool`), so a long run does not grow in memory."""
    if algorithm not in (GAUSS_SEIDEL, JACOBI):
        raise SystemFileError(f"algorithm must be {GAUSS_SEIDEL} or {JACOBI}, got {algorithm!r}")
    start = system.start_time
    stop = stop_time if stop_time is not None else system.stop_time
    h = step_size if step_size is not None else system.step_size
    n_steps = step_count(system.name, start, stop, h)
    order = resolution_order(system) if algorithm == GAUSS_SEIDEL else list(system.components)
    feeds = {name: feedthrough(c.model) for name, c in system.components.items()}
    # outputs without feedthrough are final at t_i before any input is set; read those first
    read_first = [name for name in order if not all(feeds[name].values())]
    read_after = {name for name in order if any(feeds[name].values())}
    inputs_of = {name: [] for name in system.components}
    for c in system.connections:
        inputs_of[c.target].append(c)
    input_names = {name: [c.input for c in links] for name, links in inputs_of.items()}
    instances = {}
    rows = None
    writer = file = None
    try:
        with deferred():  # Ctrl-C and SIGTERM between steps, not inside an FMU's Python code
            for name in order:
                instances[name] = (instance_factory or Instance)(system.components[name])
            columns = ["time"] + [f"{name}.{v.name}" for name in order for v in instances[name].outputs]
            rows = RowSpool(len(columns))
            if output is not None:
                file = ResultFile(output)
                writer = csv.writer(file.pending, quoting=csv.QUOTE_NONNUMERIC)
                writer.writerow(columns)
            for name in order:
                inst, component = instances[name], system.components[name]
                _call(inst, start, inst.fmu.setupExperiment, startTime=start, stopTime=stop)
                _call(inst, start, inst.fmu.enterInitializationMode)
                if component.parameters:
                    _call(inst, start, inst.set, list(component.parameters), list(component.parameters.values()))
                _call(inst, start, inst.fmu.exitInitializationMode)
            outputs = {}
            for i in range(n_steps + 1):
                t = start + i * h
                check_interrupts()
                if pacer is not None:
                    pacer.wait(i)
                for name in order if algorithm == JACOBI else read_first:
                    outputs[name] = _call(instances[name], t, instances[name].get_outputs)
                for name in order:
                    inst = instances[name]
                    names = input_names[name]
                    values = [outputs[c.source][c.output] for c in inputs_of[name]]
                    if scenario is not None:
                        names, values = scenario.values_for(name, t, names, values)
                    if names:
                        _call(inst, t, inst.set, names, values)
                    if algorithm == GAUSS_SEIDEL and name in read_after:
                        outputs[name] = _call(inst, t, inst.get_outputs)
                row = [t] + [outputs[name][v.name] for name in order for v in instances[name].outputs]
                bad = next(((c, v) for c, v in zip(columns[1:], row[1:]) if not math.isfinite(v)), None)
                if bad is not None:  # never a result that reads as a number
                    column, value = bad
                    component = column.partition(".")[0]
                    raise RunError(component, t, 3, instances[component].log + [f"output {column} is {value}"])
                rows.append(row)
                if writer:
                    writer.writerow(row)
                    file.flush_if_due()
                if i == n_steps:
                    break
                for name in order:
                    _call(instances[name], t, instances[name].fmu.doStep, currentCommunicationPoint=t, communicationStepSize=h)
            return columns, rows.array()
    finally:
        if rows is not None:
            rows.close()
        if file:
            file.close()
        for inst in instances.values():
            inst.free()


def step_count(name, start, stop, h):
    """The number of steps of h from start to stop; SystemFileError unless both are finite, h > 0
    and h divides the run's length (to 1e-9 of a step)."""
    if stop is None or h is None:
        raise SystemFileError(f"{name}: no stop time or step size (set them in the SSD or on the command line)")
    for what, value in (("start time", start), ("stop time", stop), ("step size", h)):
        if not math.isfinite(value):
            raise SystemFileError(f"{what} {value} is not finite")
    if not h > 0 or not stop > start:
        raise SystemFileError(f"step size {h} must be > 0 and stop time {stop} after start time {start}")
    steps = (stop - start) / h
    if not steps <= MAX_STEPS:  # inf too
        raise SystemFileError(f"the run from {start:g} to {stop:g} s in steps of {h:g} s has {steps:.3g} steps, "
                              f"more than {MAX_STEPS:.0e}")
    if steps < 1.0 - 1e-9 or abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        raise SystemFileError(f"step size {h} s does not divide the run from {start:g} to {stop:g} s "
                              f"({steps:.6g} steps); choose a step size or stop time that gives whole steps")
    return round(steps)


class RowSpool:
    """The run's rows, spooled as float64 to an unnamed temporary file and mapped back read-only
    when the run ends: the process's memory stays flat however long the run, since the OS pages
    the map in only as it is read (and out again under pressure)."""

    def __init__(self, width):
        self.file = tempfile.TemporaryFile()
        self.width, self.count = width, 0

    def append(self, row):
        self.file.write(np.asarray(row, dtype=float).tobytes())
        self.count += 1

    def array(self):
        """The rows as an (n, width) array; a file-backed map, not a copy."""
        if not self.count:
            return np.empty((0, self.width))
        self.file.flush()
        return np.memmap(self.file, dtype=float, mode="r", shape=(self.count, self.width))

    def close(self):
        self.file.close()  # a map handed out keeps its own reference to the data


class ResultFile:
    """A result CSV written in whole rows: rows collect in `pending` and go to disk in one write
    at least every FLUSH_SECONDS of wall time and when the file is closed (also on an exception,
    Ctrl-C or SIGTERM), so the file always ends on a complete row."""

    def __init__(self, path):
        self.path = path
        try:
            self.file = open(path, "ab", buffering=0)  # truncated once it is ours (the lock)
        except OSError as error:
            raise OSError(f"result file {path}: {error.strerror or error}") from None
        try:  # two runs into one file would interleave their rows
            fcntl.flock(self.file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.file.close()
            raise OSError(f"result file {path}: another run is writing it") from None
        self.file.truncate(0)
        self.pending = io.StringIO(newline="")
        self.last = time.monotonic()

    def flush_if_due(self):
        if time.monotonic() - self.last >= FLUSH_SECONDS:
            self.flush()

    def flush(self):
        text = self.pending.getvalue()
        if text:
            try:
                self.file.write(text.encode())
            except OSError as error:  # a full disk, a device that refuses writes
                raise OSError(f"result file {self.path}: {error.strerror or error}") from None
            self.pending.seek(0)
            self.pending.truncate()
        self.last = time.monotonic()

    def close(self):
        try:
            self.flush()
        finally:
            self.file.close()


def _call(instance, t, fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except FMICallException as error:
        raise RunError(instance.name, t, error.status, instance.log) from None
