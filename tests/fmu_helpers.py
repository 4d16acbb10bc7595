"""Running one FMU instance through fmpy's FMI 2.0 API, with its log collected."""

from fmpy import read_model_description

from seacosim.orchestration.instance import Instance
from seacosim.orchestration.system import Component


def instance(fmu, name="instance", parameters=None):
    """An initialised Instance (orchestration.master) of `fmu`, parameters set in initialisation mode."""
    component = Component(name, fmu, dict(parameters or {}), read_model_description(str(fmu)))
    inst = Instance(component)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    if parameters:
        inst.set(list(parameters), list(parameters.values()))
    inst.fmu.exitInitializationMode()
    return inst
