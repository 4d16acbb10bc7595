"""The calls of every communication step (read the outputs, set the inputs, doStep) with what
they need worked out once per instance. For an FMI 2.0 FMU whose outputs and connected inputs
are all Reals, they go straight to the fmi2GetReal, fmi2SetReal and fmi2DoStep of the library
fmpy loaded, on buffers allocated once: fmpy's wrappers build the ctypes arrays and check the
status in Python at each call, about 3.7 us of the 5-9 us a call costs here (bench_master).
Any other instance (FMI 3.0, a remote DCP slave, Integer ports) takes its own calls.

A status above fmi2Warning raises fmpy's FMICallException, as fmpy's own calls do, so the
master reports every failure the same way (`instance.call`)."""

from ctypes import CFUNCTYPE, POINTER, c_double, c_int, c_size_t, c_uint, c_void_p

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from seacosim.orchestration.system import value_type

WARNING = 1  # fmi2Warning: the last status that is not a failure

_GET_SET = CFUNCTYPE(c_int, c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double))
_DO_STEP = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)


def step_calls(instance, input_names):
    """The step's calls of `instance` (`instance.Instance` or `remote.RemoteInstance`) with
    `input_names` as the inputs it is given, in that order."""
    if type(getattr(instance, "fmu", None)) is FMU2Slave and all(
            value_type(instance.variables[name]) == "Real" for name in [*(v.name for v in instance.outputs), *input_names]):
        return DirectCalls(instance, input_names)
    return InstanceCalls(instance, input_names)


class DirectCalls:
    def __init__(self, instance, input_names):
        fmu = instance.fmu
        self._component = fmu.component
        library = fmu.dll  # loaded by fmpy; these are new function objects of it, fmpy's own untouched
        self._get_real = _GET_SET(("fmi2GetReal", library))
        self._set_real = _GET_SET(("fmi2SetReal", library))
        self._do_step = _DO_STEP(("fmi2DoStep", library))
        outputs = [v.valueReference for v in instance.outputs]
        inputs = [instance.variables[name].valueReference for name in input_names]
        self._out_vrs, self._n_out = (c_uint * len(outputs))(*outputs), len(outputs)
        self._out_values = (c_double * len(outputs))()
        self._in_vrs, self._n_in = (c_uint * len(inputs))(*inputs), len(inputs)
        self._in_values = (c_double * len(inputs))()

    def get(self):
        """The outputs' values, in `instance.outputs`' order."""
        status = self._get_real(self._component, self._out_vrs, self._n_out, self._out_values)
        if status > WARNING:
            raise FMICallException(function="fmi2GetReal", status=status)
        return self._out_values[:]

    def set(self, values):
        self._in_values[:] = values
        status = self._set_real(self._component, self._in_vrs, self._n_in, self._in_values)
        if status > WARNING:
            raise FMICallException(function="fmi2SetReal", status=status)

    def do_step(self, t, h):
        status = self._do_step(self._component, t, h, 1)  # noSetFMUStatePriorToCurrentPoint: fmi2True
        if status > WARNING:
            raise FMICallException(function="fmi2DoStep", status=status)


class InstanceCalls:
    def __init__(self, instance, input_names):
        self._instance, self._input_names = instance, list(input_names)
        self._output_names = [v.name for v in instance.outputs]

    def get(self):
        values = self._instance.get_outputs()
        return [values[name] for name in self._output_names]

    def set(self, values):
        self._instance.set(self._input_names, values)

    def do_step(self, t, h):
        self._instance.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
