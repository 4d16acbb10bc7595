"""The FMI 2.0 binding of `fmi_slave.CheckedSlave`: pythonfmu's Fmi2Slave behind the guards.

The build writes each FMU's slave class as `class Name(Component, Fmi2Slave)`, which pythonfmu's
builder finds (a subclass of its Fmi2Slave) and the project's FMI 2.0 binary
(`native/fmi2_python.c`) calls by pythonfmu's method names."""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, Integer, Real, String
from pythonfmu import Fmi2Slave as _Pythonfmu
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from seacosim.fmi_slave import CheckedSlave


class Fmi2Slave(CheckedSlave, _Pythonfmu):
    FMI = "fmi2"
    VARIABLES = {float: Real, int: Integer, bool: Boolean, str: String}
    CAUSALITY, VARIABILITY, INITIAL, STATUS = Fmi2Causality, Fmi2Variability, Fmi2Initial, Fmi2Status

    def get_real(self, vrs):
        return self._get(vrs, float)

    def get_integer(self, vrs):
        return self._get(vrs, int)

    def set_real(self, vrs, values):
        self._put(vrs, values, float)

    def set_integer(self, vrs, values):
        self._put(vrs, values, int)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._setup("fmi2SetupExperiment", start_time, stop_time)

    def enter_initialization_mode(self):
        self._enter_initialization()


def bound(component):
    """`component` (a CheckedSlave subclass) as an FMI 2.0 slave class, for use in Python (tests, benches)."""
    return type(component.__name__, (component, Fmi2Slave), {"__module__": component.__module__})
