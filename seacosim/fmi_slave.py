"""The one base class of the project's FMU slaves: ports declared once, bad input refused,
for FMI 2.0 and FMI 3.0 alike.

An FMU wrapper (`fmu.py` of a component) lists its ports as `Port` tuples and implements
`advance(t, h)`; this class registers the variables, keeps the metadata the build writes into
modelDescription.xml (units, ranges), and guards the FMI calls, so no wrapper repeats a check.
It is version-neutral: a binding (`fmi2_slave.Fmi2Slave` on pythonfmu, `fmi3_slave.Fmi3Slave`
on pythonfmu3) adds the FMI calls of its standard, and the build makes the FMU's slave class
`class Name(Component, Binding)`. Statuses below are named for FMI 2.0; FMI 3.0's are the same
(fmi3Discard, fmi3Error):

- a non-finite value, or a parameter outside its [min, max], is not taken: the variable keeps
  its last good value, the FMU logs an error naming it, and the next doStep is refused with
  fmi2Discard (the master sees a non-OK status, the host process is not harmed);
- a call against the standard's rules is refused with fmi2Error and a log line saying why, and
  changes nothing: an unknown value reference or one of another type, setting an output,
  changing a fixed parameter after initialisation, setting anything after fmi2Terminate, a
  doStep before fmi2ExitInitializationMode or after fmi2Terminate, a non-finite time or step,
  a step size <= 0, a time before the end of the last step, the calls of initialisation out of
  order (these raise CallError, which the binary turns into fmi2Error);
- a doStep that would leave a non-finite state (an output without direct feedthrough; a
  sampled controller's outputs at the step's start), or in which the model raises, is undone
  (the state stays that of the last good communication point) and logged: fmi2Discard for a
  numerical failure (ValueError, ArithmeticError), fmi2Error for any other exception, never
  fmi2Fatal; after a discarded step fmi2GetBooleanStatus(fmi2Terminated) is true (FMI 3.0:
  doStep's terminateSimulation); an output with feedthrough is checked when it is read, with
  the inputs it is read at, and a non-finite one is refused with fmi2Error naming it;
- the outputs are computed once per change of the inputs or the state, and the parameter
  NamedTuples of `values_of` once per change of their ports: a host that reads every output
  each step pays one model evaluation;
- `warn_once` logs a warning the first time, for conditions such as a saturated command;
- get/set FMU state covers every port value, the attributes listed in `hidden_state`, the time
  and the mode, so a replay after a restore is bit-identical; a state names its FMU (model and
  build) and is restored, in memory or serialized, only into that FMU and only if every value
  in it passes the checks of a set;
- a sampled controller (one that plans or holds a configuration) implements `make_plan(t)`, a
  pure function of its inputs, parameters and kept state that returns its plan (new values of
  its `hidden_state`), and `output(name, plan)`; the base computes the plan once per time,
  inputs and state, whoever reads, and keeps it at doStep with the inputs of t: reading
  outputs never changes the state.

Inside an FMU the component's modules are imported once per process, from the folder of the
first instance; a host may delete that folder and instantiate again from a fresh one. So data
files are read through `resource(path)`, in this instance's own resources folder.
"""

import json
import math
import operator
import sys
from pathlib import Path
from typing import NamedTuple, Optional

import numpy as np

from seacosim import fmu_runtime
from seacosim.parameters import metadata, range_error

INPUT, OUTPUT, PARAMETER = "input", "output", "parameter"


class Port(NamedTuple):
    """One FMI variable of a component: flat name (no dots), SI unit, description, start."""

    name: str
    kind: str  # INPUT, OUTPUT or PARAMETER
    unit: str
    description: str
    start: float = 0.0
    min: Optional[float] = None
    max: Optional[float] = None
    integer: bool = False
    text: bool = False  # a String parameter (a file name, say)
    depends_on: tuple = ()  # an output's direct feedthrough: the inputs it depends on at the same instant
    tunable: bool = False  # a parameter that may change between steps (scenario events)


def parameter_ports(params_type, names=None):
    """The PARAMETER ports of an annotated parameter NamedTuple (`parameters.param`), with its
    defaults as start values; `names` picks and orders a subset."""
    meta, defaults = metadata(params_type), params_type()
    return tuple(Port(name, PARAMETER, meta[name].unit, meta[name].description, getattr(defaults, name),
                      min=meta[name].min, max=meta[name].max, integer=meta[name].integer, tunable=meta[name].tunable)
                 for name in (names or meta))


def _kind(port):
    """The Python type of port's values, which names its FMI type in a binding's tables."""
    return str if port.text else int if port.integer else float


def _typed(port, value):
    return _kind(port)(value)


class CallError(Exception):
    """An FMI call the FMU refuses or could not complete: the FMU's binary logs the message
    (category logStatusError) and returns fmi2Error. A refused call changes nothing."""


class Experiment(NamedTuple):
    """modelDescription's DefaultExperiment (the attributes pythonfmu and pythonfmu3 read)."""

    start_time: float
    stop_time: float
    step_size: float
    tolerance: Optional[float] = None


# the modes of FMI's co-simulation state machine that the checks need (FMI 3.0 without event mode)
INSTANTIATED, INITIALIZATION, STEP, TERMINATED = "instantiated", "initialization mode", "step mode", "terminated"
MODES = (INSTANTIATED, INITIALIZATION, STEP, TERMINATED)
STATE_TAG = "seacosim FMU state 1"  # marks a state (in memory or serialized) as one of these FMUs'


def _bad_value(port, value):
    """Why `value` cannot be port's value (a sentence naming it), or None."""
    if port.text:
        return None if isinstance(value, str) else f"{port.name} = {value!r}, which is not a string"
    if isinstance(value, bool) or not isinstance(value, int if port.integer else (int, float)):
        return f"{port.name} = {value!r}, which is not {'an integer' if port.integer else 'a number'}"
    return range_error(port.name, value, port.min, port.max, port.unit)


def _copy(value):
    """A copy that a later in-place change of the slave's value cannot reach (values hold numbers)."""
    return list(value) if isinstance(value, list) else value.copy() if isinstance(value, np.ndarray) else value


def _plain(value):
    """`value` in JSON's types (an array as {"ndarray": [...]}), so a state serializes as it is."""
    if isinstance(value, np.ndarray):
        return {"ndarray": [_plain(v) for v in value.tolist()]}
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {key: _plain(v) for key, v in value.items()}
    return value


def _unplain(value):
    if isinstance(value, dict) and set(value) == {"ndarray"} and isinstance(value["ndarray"], list):
        return np.array(value["ndarray"], dtype=float)
    if isinstance(value, list):
        return [_unplain(v) for v in value]
    return value


def _getter(names):
    """slave -> the tuple of its attributes `names` (operator.attrgetter, a tuple for any count)."""
    names = tuple(names)
    if len(names) == 1:
        return lambda slave: (getattr(slave, names[0]),)
    return operator.attrgetter(*names) if names else (lambda slave: ())


def _frozen(values):
    """Hidden state values as a comparable key (sequences as tuples)."""
    return tuple(tuple(v) if isinstance(v, (list, np.ndarray)) else v for v in values)


def _valid_hidden(value, current):
    """Whether a restored hidden value is finite data of the current value's kind (and length)."""
    def finite(v):
        if v is None or isinstance(v, (bool, str)):
            return True
        if isinstance(v, (int, float)):
            return math.isfinite(v)
        if isinstance(v, np.ndarray):
            return bool(np.all(np.isfinite(v)))
        return isinstance(v, list) and all(finite(x) for x in v)

    def kind(v):
        if v is None:
            return None
        if isinstance(v, (list, tuple, np.ndarray)):
            return "sequence", len(v)
        return "number" if isinstance(v, (int, float, np.generic)) and not isinstance(v, bool) else type(v).__name__

    return finite(value) and (kind(value) is None or kind(current) is None or kind(value) == kind(current))


class CheckedSlave:
    # what a binding gives: its pythonfmu base class after this one, the FMI function prefix, its
    # variable classes by value type, and its enums (causality, variability, initial, status)
    FMI = ""
    VARIABLES: dict = {}
    CAUSALITY = VARIABILITY = INITIAL = STATUS = None
    ports: tuple = ()
    terminals: tuple = ()  # FMI 3.0 terminals (terminals.Terminal) over the ports
    hidden_state: tuple = ()  # attribute names that are state but not ports (set in __init__)
    default_experiment = Experiment(start_time=0.0, stop_time=1600.0, step_size=0.1)
    author = "seacosim"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.invalid = {}  # port name -> reason, while an unusable value is pending
        self.assigned = set()  # the ports a host has set: the others hold their start values
        self.warned = []
        self.mode = INSTANTIATED
        self.time = 0.0  # the communication point: the start time, then the end of the last step
        self.discarded = False  # the last doStep was discarded: the slave cannot go on by itself
        for port in self.ports:
            setattr(self, port.name, _typed(port, port.start))
            self.register_variable(self._variable(port))
        self._port_of = {vr: port for vr, port in zip(self.vars, self.ports)}
        self._outputs = [port for port in self.ports if port.kind == OUTPUT]
        # outputs of the state alone (no direct feedthrough): what a doStep leaves them is final
        self._state_outputs = [port for port in self._outputs if not port.depends_on]
        # what a doStep may change: undone when it fails
        self._changeable = [port.name for port in self._outputs] + list(self.hidden_state)
        # ports hold numbers or strings (immutable); only hidden state may need a copy
        self._output_getter = _getter([port.name for port in self._outputs])
        self._hidden_getter = _getter(self.hidden_state)
        # the checks of a get/set by value reference, worked out once: {value type: {vr: port}}
        kinds = (float, int, bool, str)
        self._readable = {kind: {} for kind in kinds}
        self._settable_before, self._settable_in_step = {kind: {} for kind in kinds}, {kind: {} for kind in kinds}
        for vr, port in self._port_of.items():
            kind = _kind(port)
            self._readable[kind][vr] = port
            if port.kind != OUTPUT:
                self._settable_before[kind][vr] = port
                if port.kind == INPUT or port.tunable:
                    self._settable_in_step[kind][vr] = port
        self._output_vrs = {vr for vr, port in self._port_of.items() if port.kind == OUTPUT}
        self._output_values = None  # {output: value} at the present inputs and state, until one changes
        self.sampled = type(self).make_plan is not CheckedSlave.make_plan
        # no state to advance and no output of the state: a doStep only moves the time (a law)
        self._stateless = not self.sampled and not self._state_outputs and type(self).advance is CheckedSlave.advance
        self._plan_key = _getter([port.name for port in self.ports if port.kind != OUTPUT])
        self._sampled_plan = (None, None)  # (time, inputs, parameters and kept state; the plan made of them)
        self._values = {}  # values_of's NamedTuples, until a port of theirs is set
        self._values_using = {}  # port name -> the NamedTuple types in _values with a field of that name
        self._memo = {}  # memo's {name: (key, value)}
        for status, line in fmu_runtime.REPORT:  # inside an FMU: the interpreter and packages it took
            self.log(line, self.STATUS[status])

    def _variable(self, port):
        """The binding's variable of `port` (its enums are indexed by member name)."""
        kind = self.VARIABLES[_kind(port)]
        if port.kind == PARAMETER:
            variability = "tunable" if port.tunable else "fixed"
        else:
            variability = "discrete" if port.integer or port.text else "continuous"
        if port.kind == OUTPUT:
            return kind(port.name, causality=self.CAUSALITY.output, variability=self.VARIABILITY[variability],
                        initial=self.INITIAL.calculated, description=port.description,
                        getter=lambda: self._evaluate([port])[port.name])
        return kind(port.name, causality=self.CAUSALITY[port.kind], variability=self.VARIABILITY[variability],
                    start=port.start, description=port.description, getter=lambda: getattr(self, port.name),
                    setter=lambda value: self._set(port, value))

    def _set(self, port, value):
        value = _typed(port, value)
        reason = _bad_value(port, value)
        if reason:
            self._refuse(port.name, reason)
        else:
            self.invalid.pop(port.name, None)
            setattr(self, port.name, value)
            self._changed(port.name)
            self.assigned.add(port.name)

    def _changed(self, name=None):
        """Forget what was computed from port `name` (None: from anything)."""
        self._output_values = None
        if name is None:
            self._values.clear()
            self._values_using.clear()
        else:
            for params_type in self._values_using.pop(name, ()):
                self._values.pop(params_type, None)

    def _refuse(self, name, reason):
        self.invalid[name] = reason
        self.log(f"{reason}; the value is not taken and doStep is refused until it is set again", self.STATUS.error)

    # ---- Get* / Set*: every value reference is checked before anything is read or set ----

    def _checked(self, vrs, kind, setting=False):
        for vr in vrs:
            variable = self.vars.get(vr)
            if variable is None:
                raise CallError(f"value reference {vr} is not a variable of {self.modelName} (its value references "
                                f"are 0 to {len(self.vars) - 1})")
            if not isinstance(variable, self.VARIABLES[kind]):
                raise CallError(f"value reference {vr} ({variable.name}) is of type {type(variable).__name__}, "
                                f"not {self.VARIABLES[kind].__name__}")
            if setting:
                self._check_settable(self._port_of[vr])

    def _check_settable(self, port):
        """The rules for Set* in co-simulation (FMI 2.0 section 4.2.4, FMI 3.0 section 4.1)."""
        if port.kind == OUTPUT:
            raise CallError(f"{port.name} is an output (causality output): a host cannot set it")
        if self.mode == TERMINATED:
            raise CallError(f"{port.name} cannot be set after {self.FMI}Terminate")
        if port.kind == PARAMETER and not port.tunable and self.mode == STEP:
            raise CallError(f"{port.name} is a fixed parameter (variability fixed): it cannot change after "
                            f"initialisation ({self.FMI}ExitInitializationMode); inputs and tunable parameters can")

    def _get(self, vrs, kind):
        readable = self._readable[kind]
        ports = [readable.get(vr) for vr in vrs]
        if None in ports:
            self._checked(vrs, kind)  # raises the CallError that names the reference
        if self._output_vrs.isdisjoint(vrs):
            return [kind(getattr(self, port.name)) for port in ports]
        outputs = self.outputs()
        values = [kind(outputs[port.name] if port.kind == OUTPUT else getattr(self, port.name)) for port in ports]
        bad = [] if kind is str or all(map(math.isfinite, values)) else [
            f"{port.name} = {value}" for port, value in zip(ports, values) if not math.isfinite(value)]
        if bad:
            raise CallError(f"the model gives a non-finite {', '.join(bad)} at t = {self.time} from finite inputs and "
                            "state; not a result, so not returned")
        return values

    def outputs(self):
        """{name: value} of every output at the present inputs and state, computed once until a
        set, a step or a restore changes them."""
        if self._output_values is None:
            with np.errstate(all="ignore"):  # a non-finite output is refused below, through the log
                self._output_values = self._evaluate(self._outputs)
        return self._output_values

    def _evaluate(self, ports):
        if not self.sampled:
            return {port.name: self.output(port.name) for port in ports}
        plan = self._plan()
        return {port.name: self.output(port.name, plan) for port in ports}

    def _plan(self):
        """A sampled controller's plan at the communication point: make_plan(t), made once per
        time, inputs, parameters and kept state (a read and the doStep after it: one solve)."""
        key = (self.time, self._plan_key(self), _frozen(self._hidden_getter(self)))
        if self._sampled_plan[0] != key:
            self._sampled_plan = (key, self.make_plan(self.time))
        return self._sampled_plan[1]

    def make_plan(self, t):
        """A sampled controller's plan at t: {hidden_state name: value}, from its inputs,
        parameters and kept state, changing none of them (it may log)."""

    def _put(self, vrs, values, kind):
        settable = {} if self.mode == TERMINATED else (
            self._settable_in_step if self.mode == STEP else self._settable_before)[kind]
        ports = [settable.get(vr) for vr in vrs]
        if None in ports:
            self._checked(vrs, kind, setting=True)  # raises the CallError that says why
        for port, value in zip(ports, values):  # every reference checked before anything is set
            self._set(port, value)

    def get_boolean(self, vrs):
        return self._get(vrs, bool)

    def get_string(self, vrs):
        return self._get(vrs, str)

    def set_boolean(self, vrs, values):
        self._put(vrs, values, bool)

    def set_string(self, vrs, values):
        self._put(vrs, values, str)

    def resource(self, path):
        """A data file of the component (a path beside its module) in this instance's resources
        folder; the path itself outside an FMU."""
        if not self.resources:
            return Path(path)
        package = sys.modules[self._build()]
        root = Path(package.__file__).parent
        return Path(self.resources) / root.name / Path(path).relative_to(root)

    def output(self, name, plan=None):
        """The value of output `name` (a sampled controller's from its `plan`); wrappers whose
        outputs feed through from inputs override it."""
        return getattr(self, name)

    def values_of(self, params_type):
        """A parameter NamedTuple filled from the ports of the same names (its fields), built once
        until one of those ports is set."""
        values = self._values.get(params_type)
        if values is None:
            values = self._values[params_type] = params_type(*(getattr(self, name) for name in params_type._fields))
            for name in params_type._fields:
                self._values_using.setdefault(name, set()).add(params_type)
        return values

    def memo(self, name, key, compute):
        """compute(), kept under `name` and reused while `key` (a tuple of what it reads) is the
        same: one model evaluation for all the outputs of one set of inputs, the parameter-only
        terms once per parameter change. Tuples compare item by item, by identity first, so a
        values_of tuple (a new object only once a port of it is set) costs no field-by-field
        comparison; key items must compare to a bool by == (numbers, strings, tuples)."""
        kept = self._memo.get(name)
        if kept is None or kept[0] != key:
            kept = self._memo[name] = (key, compute())
        return kept[1]

    def warn(self, message):
        self.log(message, self.STATUS.warning)

    def warn_once(self, key, message):
        if key not in self.warned:
            self.warned.append(key)
            self.warn(message)

    # ---- the state machine ----

    def _require(self, mode, call):
        if self.mode != mode:
            raise CallError(f"{call} is not allowed in mode '{self.mode}' (only in '{mode}')")

    def _setup(self, call, start_time, stop_time):
        self._require(INSTANTIATED, call)
        if not math.isfinite(start_time) or (stop_time is not None and not stop_time >= start_time):
            raise CallError(f"{call}: start time {start_time} must be finite and stop time {stop_time} not before it")
        self.time = float(start_time)
        self._output_values = None  # outputs may depend on the time; parameters are as they were

    def _enter_initialization(self):
        self._require(INSTANTIATED, f"{self.FMI}EnterInitializationMode")
        self.mode = INITIALIZATION

    def exit_initialization_mode(self):
        self._require(INITIALIZATION, f"{self.FMI}ExitInitializationMode")
        # run with a pending bad value too (it kept its last good one): the next doStep is refused
        # anyway, and a fixed parameter cannot be set again after this point
        self.initialize()
        self._changed()
        self.mode = STEP

    def initialize(self):
        """Called once parameters and start values are set (exit from initialisation mode)."""

    def terminate(self):
        self.mode = TERMINATED

    def _terminated_status(self):
        """fmi2GetBooleanStatus(fmi2Terminated), FMI 3.0's terminateSimulation: after a discarded
        step the slave cannot go on by itself (the same call would be refused again), so a master
        that asks stops instead of retrying for ever (fmpy's simulate_fmu does)."""
        return self.discarded or self.mode == TERMINATED

    def _check_step(self, t, h):
        if self.mode != STEP:
            raise CallError(f"doStep at t = {t} refused: " + (
                f"the instance is terminated ({self.FMI}Terminate)" if self.mode == TERMINATED else
                f"the instance is not initialised (mode '{self.mode}'); doStep needs "
                f"{self.FMI}ExitInitializationMode first"))
        if not (math.isfinite(t) and math.isfinite(h)):
            raise CallError(f"doStep refused: time {t} and step size {h} must be finite numbers")
        if not h > 0:
            raise CallError(f"doStep at t = {t} refused: step size {h} must be > 0")
        if t < self.time - self._rounding():
            raise CallError(f"doStep at t = {t} refused: time cannot go backwards, the last step ended at "
                            f"t = {self.time} (restore an earlier FMU state to go back)")

    def _rounding(self):
        """How far a master's t = t0 + i h may lie from our sum of steps and still be our time."""
        return 1e-9 * max(1.0, abs(self.time))

    def do_step(self, current_time, step_size):
        self._check_step(current_time, step_size)
        if self.invalid:
            self.log(f"doStep at t = {current_time} refused: " + "; ".join(self.invalid.values()), self.STATUS.error)
            self.discarded = True
            return False
        if self._stateless:  # nothing that could fail or need undoing
            self.time = current_time + step_size
            self._output_values = None
            self.discarded = False
            return True
        mark = self._mark()
        try:
            with np.errstate(all="ignore"):  # a bad value is reported below, through the FMI log
                values = None
                if self.sampled:  # it keeps here its plan at t, made with the inputs of t
                    # the plan the reads at this point made: at our time where the master's t
                    # differs from it only by rounding (20.000000000000004 for 20.0: a second solve)
                    if abs(current_time - self.time) > self._rounding():
                        self.time = current_time
                    values = self._evaluate(self._outputs)
                    for name, value in self._plan().items():
                        setattr(self, name, value)
                self.time = current_time
                self.advance(current_time, step_size)
                self.time = current_time + step_size
                self._output_values = None  # the step changed the state (parameters it leaves alone)
                if values is None:  # the outputs with feedthrough wait for the inputs of t + h
                    values = self._evaluate(self._state_outputs)
            if not all(map(math.isfinite, values.values())):
                bad = [name for name, value in values.items() if not math.isfinite(value)]
                raise ValueError(f"non-finite {', '.join(bad)} (step size {step_size} too large?)")
            if not self.sampled and len(values) == len(self._outputs):
                self._output_values = values  # for the reads of the next communication point
        except (ValueError, ArithmeticError) as error:  # numerical: a master may retry with a shorter step
            self._undo(mark)  # the state stays that of the last good communication point
            self.log(f"doStep at t = {current_time} failed and was undone: {error}", self.STATUS.error)
            self.discarded = True
            return False
        except Exception as error:  # a fault of the model: fmi2Error, the state undone all the same
            self._undo(mark)
            raise CallError(f"doStep at t = {current_time} failed and was undone: {type(error).__name__}: "
                            f"{error}") from error
        except BaseException:  # SystemExit, KeyboardInterrupt: undone too, and passed on (fmi2Error)
            self._undo(mark)
            raise
        self.discarded = False
        return True

    def advance(self, t, h):
        """Advance the component's state from t to t + h."""

    # ---- FMU state: every port value, the attributes of hidden_state, the time, the mode and the
    #      warnings logged, so a replay after a restore is bit-identical. A state carries its FMU
    #      (model name and build: the bundle package, named after the hash of its code) and is
    #      restored only after every value in it has passed the checks of a set. ----

    def _state_names(self):
        return [port.name for port in self.ports] + list(self.hidden_state)

    def _snapshot(self):
        state = {name: _copy(getattr(self, name)) for name in self._state_names()}
        state.update(time=self.time, mode=self.mode, warned=list(self.warned))
        return state

    def _restore(self, state):
        for name, value in state.items():
            if name == "warned":  # a key given as a tuple comes back from JSON as a list
                self.warned = [tuple(key) if isinstance(key, list) else key for key in value]
            else:
                setattr(self, name, _copy(value))
        self._changed()

    def _mark(self):
        """What a doStep may change (outputs, hidden state, the time, the warnings logged:
        inputs and parameters it leaves alone), to undo it."""
        values = self._output_getter(self) + tuple(map(_copy, self._hidden_getter(self)))
        return values, self.time, len(self.warned)

    def _undo(self, mark):
        values, self.time, warned = mark
        for name, value in zip(self._changeable, values):
            setattr(self, name, value)
        del self.warned[warned:]  # warnings are only ever appended
        self._output_values = None  # a step changes no input or parameter: values_of's tuples stand

    def _build(self):
        """The package this code runs from: seacosim, or an FMU's bundle (named after its hash)."""
        return __name__.partition(".")[0]

    def _get_fmu_state(self):
        return {"fmu": STATE_TAG, "model": self.modelName, "build": self._build(), "values": _plain(self._snapshot())}

    def _set_fmu_state(self, state):
        self._restore(self._checked_state(state))
        self.invalid = {}
        self.discarded = False

    def _fmu_state_to_bytes(self, state):
        self._checked_state(state)
        return json.dumps(state, separators=(",", ":")).encode("utf-8")

    def _fmu_state_from_bytes(self, data):
        try:
            state = json.loads(bytes(data).decode("utf-8"))
        except ValueError as error:  # UnicodeDecodeError and JSONDecodeError are ValueErrors
            raise CallError(f"the {len(data)} bytes are not a serialized FMU state of a seacosim FMU "
                            f"({type(error).__name__}: {error})") from None
        self._checked_state(state)
        return state

    def _checked_state(self, state):
        """The values of `state` ready to restore; CallError naming what is wrong if it is not
        a valid state of this FMU."""
        if not isinstance(state, dict) or state.get("fmu") != STATE_TAG:
            raise CallError(f"this is not an FMU state of a seacosim FMU; {self.modelName} cannot restore it")
        if (state.get("model"), state.get("build")) != (self.modelName, self._build()):
            raise CallError(f"the FMU state is one of {state.get('model')} (build {state.get('build')}), not of "
                            f"this FMU, {self.modelName} (build {self._build()}): it is not restored")
        values, names = state.get("values"), self._state_names() + ["time", "mode", "warned"]
        if not isinstance(values, dict) or set(values) != set(names):
            given = set(values) if isinstance(values, dict) else set()
            raise CallError(f"the FMU state of {self.modelName} is incomplete or altered (missing: "
                            f"{', '.join(sorted(set(names) - given)) or '-'}; unknown: "
                            f"{', '.join(sorted(map(str, given - set(names)))) or '-'}): it is not restored")
        values = {name: _unplain(values[name]) for name in names}
        for port in self.ports:
            reason = _bad_value(port, values[port.name])
            if reason:
                raise CallError(f"the FMU state holds {reason}: it is not restored")
        for name in self.hidden_state:
            if not _valid_hidden(values[name], getattr(self, name)):
                raise CallError(f"the FMU state holds {name} = {str(values[name])[:80]}, not a valid value of it: "
                                "it is not restored")
        time, mode, warned = values["time"], values["mode"], values["warned"]
        if isinstance(time, bool) or not isinstance(time, (int, float)) or not math.isfinite(time) \
                or mode not in MODES or not isinstance(warned, list):
            raise CallError(f"the FMU state holds time = {time!r}, mode = {mode!r}: not valid, it is not restored")
        values["time"] = float(time)
        return values
