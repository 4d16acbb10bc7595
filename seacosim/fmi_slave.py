"""The one base class of the project's pythonfmu slaves: ports declared once, bad input refused.

An FMU wrapper (`fmu.py` of a component) lists its ports as `Port` tuples and implements
`advance(t, h)`; this class registers the variables, keeps the metadata the build writes into
modelDescription.xml (units, ranges), and guards the FMI calls:

- a non-finite value, or a parameter outside its [min, max], is not taken: the variable keeps
  its last good value, the FMU logs an error naming it, and the next doStep is refused (the
  master sees a non-OK status, the host process is not harmed);
- a doStep with a non-positive step size is refused with an error, and one that would leave a
  non-finite output is undone (the state stays that of the last good communication point);
- the FMU's binary (`native/fmi2_python.c`) turns a refused doStep into fmi2Discard and a
  Python exception into fmi2Error; the log message of a refusal carries status fmi2Error;
- `warn_once` logs a warning the first time, for conditions such as a saturated command;
- get/set FMU state covers every port value and the attributes listed in `hidden_state`, so
  a replay after a restore is bit-identical.

pythonfmu's builder finds the slave class with the pattern "class Name(Fmi2Slave):", so a
wrapper imports this class under the name Fmi2Slave.

Inside an FMU the component's modules are imported once per process, from the folder of the
first instance; a host may delete that folder and instantiate again from a fresh one. So data
files are read through `resource(path)`, in this instance's own resources folder.
"""

import math
import sys
from pathlib import Path
from typing import NamedTuple, Optional

import numpy as np

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from .parameters import metadata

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
                      min=meta[name].min, max=meta[name].max) for name in (names or params_type._fields))


def _typed(port, value):
    return str(value) if port.text else int(value) if port.integer else float(value)


class CheckedSlave(Fmi2Slave):
    ports: tuple = ()
    hidden_state: tuple = ()  # attribute names that are state but not ports
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1600.0, step_size=0.1)
    author = "seacosim"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.invalid = {}  # port name -> reason, while an unusable value is pending
        self.warned = []
        for port in self.ports:
            setattr(self, port.name, _typed(port, port.start))
            self.register_variable(self._variable(port))

    def _variable(self, port):
        kind = String if port.text else Integer if port.integer else Real
        if port.kind == OUTPUT:
            return kind(
                port.name,
                causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous if not port.integer else Fmi2Variability.discrete,
                initial=Fmi2Initial.calculated,
                description=port.description,
                getter=lambda: self.output(port.name),
            )
        causality = Fmi2Causality.input if port.kind == INPUT else Fmi2Causality.parameter
        if port.kind == PARAMETER:
            variability = Fmi2Variability.tunable if port.tunable else Fmi2Variability.fixed
        else:
            variability = Fmi2Variability.discrete if port.integer or port.text else Fmi2Variability.continuous
        return kind(
            port.name,
            causality=causality,
            variability=variability,
            start=port.start,
            description=port.description,
            getter=lambda: getattr(self, port.name),
            setter=lambda value: self._set(port, value),
        )

    def _set(self, port, value):
        value = _typed(port, value)
        if port.text:
            self.invalid.pop(port.name, None)
            setattr(self, port.name, value)
        elif not math.isfinite(value):
            self._refuse(port.name, f"{port.name} = {value} is not a finite number")
        elif (port.min is not None and value < port.min) or (port.max is not None and value > port.max):
            self._refuse(port.name, f"{port.name} = {value} is outside [{port.min}, {port.max}] {port.unit}")
        else:
            self.invalid.pop(port.name, None)
            setattr(self, port.name, value)

    def _refuse(self, name, reason):
        self.invalid[name] = reason
        self.log(f"{reason}; the value is not taken and doStep is refused until it is set again", Fmi2Status.error)

    def get_real(self, vrs):
        with np.errstate(all="ignore"):  # a non-finite output is reported by doStep
            return super().get_real(vrs)

    def resource(self, path):
        """A data file of the component (a path beside its module) in this instance's resources
        folder; the path itself outside an FMU."""
        if not self.resources:
            return Path(path)
        package = sys.modules[type(self).__module__.partition(".")[0]]
        root = Path(package.__file__).parent
        return Path(self.resources) / root.name / Path(path).relative_to(root)

    def output(self, name):
        """The value of output `name`; wrappers whose outputs feed through from inputs override it."""
        return getattr(self, name)

    def values_of(self, params_type):
        """A parameter NamedTuple filled from the ports of the same names (its fields)."""
        return params_type(*(getattr(self, name) for name in params_type._fields))

    def warn_once(self, key, message):
        if key not in self.warned:
            self.warned.append(key)
            self.log(message, Fmi2Status.warning)

    def exit_initialization_mode(self):
        if not self.invalid:
            self.initialize()

    def initialize(self):
        """Called once parameters and start values are set (exit from initialisation mode)."""

    def do_step(self, current_time, step_size):
        if self.invalid:
            self.log(f"doStep at t = {current_time} refused: " + "; ".join(self.invalid.values()), Fmi2Status.error)
            return False
        if not step_size > 0:
            self.log(f"doStep at t = {current_time} refused: step size {step_size} must be > 0", Fmi2Status.error)
            return False
        before = self._get_fmu_state()
        try:
            with np.errstate(all="ignore"):  # a bad value is reported below, through the FMI log
                self.advance(current_time, step_size)
            bad = [port.name for port in self.ports if port.kind == OUTPUT and not math.isfinite(self.output(port.name))]
            if bad:
                raise ValueError(f"non-finite {', '.join(bad)} (step size {step_size} too large?)")
        except ValueError as error:
            self._set_fmu_state(before)  # the state stays that of the last good communication point
            self.log(f"doStep at t = {current_time} failed and was undone: {error}", Fmi2Status.error)
            return False
        return True

    def advance(self, t, h):
        """Advance the component's state from t to t + h."""

    def _get_fmu_state(self):
        names = [port.name for port in self.ports if port.kind != OUTPUT or hasattr(self, port.name)]
        state = {name: getattr(self, name) for name in names + list(self.hidden_state)}
        state["warned"] = list(self.warned)
        return state

    def _set_fmu_state(self, state):
        for name, value in state.items():
            setattr(self, name, list(value) if name == "warned" else value)
        self.invalid = {}
