"""One FMU instance of a system's component, over fmpy's FMI 2.0 and FMI 3.0 APIs (an FMI 3.0
FMU is driven through `fmi3_driver.Fmi3Driver`, which takes the FMI 2.0 calls), with its log;
and RunError, which names the FMU, the time and the status of a failed call.

What the FMU logs goes to the instance's log, and its warnings to stderr as they come. A host
that says an FMU's errors itself (the master: in the RunError of the call they belong to)
holds its instances' Error and Fatal lines (`hold_errors`), so that the user reads each once;
the lines no RunError takes are echoed after the step (`echo_errors`) or when it is freed."""

import re
import shutil
import sys
from ctypes import byref

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

from seacosim.orchestration import workdirs
from seacosim.orchestration.fmi3_driver import Fmi3Driver
from seacosim.orchestration.system import SystemFileError, value_type

STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}


_TAG = re.compile(r"^\[(?:" + "|".join(STATUS.values()) + r")\] ")


class RunError(RuntimeError):
    def __init__(self, component, time, status, lines):
        word = STATUS.get(status, status)
        detail = "; ".join(_TAG.sub("", line) for line in lines)  # the status is said once, the call's
        when = "" if "at t = " in detail else f" at t = {time:g} s"  # and the time, where the FMU gives it
        super().__init__(f"FMU {component} failed{when} with status {word}: {detail or 'no message'}")
        self.component, self.time, self.status = component, time, status


class Instance:
    """One FMU instance of a component, with its variables, outputs and log; `hold_errors`: its
    Error and Fatal lines wait in `held_errors` for the host to say (`taken_errors`)."""

    def __init__(self, component, hold_errors=False):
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
        self.log, self.hold_errors, self.held_errors = [], hold_errors, []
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
            said = [line for line in self.log if line.startswith(("[Error]", "[Fatal]"))]  # the held ones, if held
            raise RunError(self.name, 0.0, 3, said or [f"{call} returned NULL"]) from None

    def record(self, status, text):
        line = f"[{STATUS.get(status, status)}] {text}"
        self.log.append(line)
        if status >= 3 and self.hold_errors:
            self.held_errors.append(line)
        elif status >= 1:
            _echo(self.name, line)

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
        echo_errors(self)
        _INSTANCES.pop(self.name, None)
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def taken_errors(instance):
    """The Error and Fatal lines `instance` holds, taken from it: the RunError made of them says them."""
    lines = list(instance.held_errors)
    instance.held_errors.clear()
    return lines


def echo_errors(instance):
    """The lines `instance` holds, which no RunError says, to stderr."""
    for line in taken_errors(instance):
        _echo(instance.name, line)


def _echo(name, line):
    print(f"{name}: {line}", file=sys.stderr)  # stderr: stdout may be a JSON result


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
        _echo(name, f"[{STATUS.get(status, status)}] {text}")


def _callbacks():
    if not _CALLBACKS:
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(_route)
        callbacks.allocateMemory = defaultCallbacks.allocateMemory
        callbacks.freeMemory = defaultCallbacks.freeMemory
        addLoggerProxy(byref(callbacks))
        _CALLBACKS.append(callbacks)
    return _CALLBACKS[0]


def call(instance, t, fn, *args, **kwargs):
    """fn(*args, **kwargs) of `instance` at time t; RunError if the FMU refuses it, with the errors it holds."""
    try:
        return fn(*args, **kwargs)
    except FMICallException as error:
        raise RunError(instance.name, t, error.status, taken_errors(instance)) from None
