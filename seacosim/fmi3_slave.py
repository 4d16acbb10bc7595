"""The FMI 3.0 binding of `fmi_slave.CheckedSlave`: pythonfmu3's Fmi3Slave behind the guards.

The build writes each FMU's slave class as `class Name(Component, Fmi3Slave)`, which pythonfmu3's
builder finds (its pattern "class Name(...Fmi3Slave...):") and the project's FMI 3.0 binary
(`native/fmi3_python.c`) calls by pythonfmu3's method names. FMI 3.0 has no setupExperiment:
the start and stop times come with fmi3EnterInitializationMode; a co-simulation without event
mode goes from initialisation straight to step mode, so the guards' state machine is FMI 2.0's."""

from pythonfmu3 import Boolean, Fmi3Causality, Fmi3Initial, Fmi3Status, Fmi3Variability, Float64, Int32, String
from pythonfmu3 import Fmi3Slave as _Pythonfmu3
from pythonfmu3.fmi3slave import Fmi3StepResult

from seacosim.fmi_slave import CallError, CheckedSlave

_DECLARED = ("author", "license", "description", "default_experiment")  # class attributes pythonfmu3 sets to None


class Fmi3Slave(CheckedSlave, _Pythonfmu3):
    FMI = "fmi3"
    VARIABLES = {float: Float64, int: Int32, bool: Boolean, str: String}
    CAUSALITY, VARIABILITY, INITIAL, STATUS = Fmi3Causality, Fmi3Variability, Fmi3Initial, Fmi3Status

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._time_vr = len(self.ports)  # after the ports' value references (model_description.py)
        for name in _DECLARED:  # pythonfmu3 writes these instance attributes into modelDescription.xml
            setattr(self, name, getattr(type(self), name, None))

    def get_float64(self, vrs):
        if self._time_vr in vrs:  # the independent variable (modelDescription.xml): the communication point
            return [self.time if vr == self._time_vr else self._get([vr], float)[0] for vr in vrs]
        return self._get(vrs, float)

    def get_int32(self, vrs):
        return self._get(vrs, int)

    def set_float64(self, vrs, values):
        if self._time_vr in vrs:
            raise CallError(f"value reference {self._time_vr} is time, the independent variable: a host cannot set it")
        self._put(vrs, values, float)

    def set_int32(self, vrs, values):
        self._put(vrs, values, int)

    def enter_initialization_mode(self, tolerance=None, start_time=0.0, stop_time=None):
        self._setup("fmi3EnterInitializationMode", start_time, stop_time)
        self._enter_initialization()

    def do_step(self, current_time, step_size):
        """A discarded step asks the master to stop (terminateSimulation): the slave cannot go on by itself."""
        if super().do_step(current_time, step_size):
            return Fmi3StepResult()
        return Fmi3StepResult(status=Fmi3Status.discard, terminateSimulation=True)
