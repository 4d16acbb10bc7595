"""What the build adds to pythonfmu's and pythonfmu3's modelDescription.xml so that `fmpy
validate` reports no problem: UnitDefinitions (an angle displayed in deg), TypeDefinitions (one
per quantity), each variable's declaredType and min/max, the outputs' direct feedthrough
dependencies, the initial unknowns and the co-simulation capabilities. One port table gives both
standards' files; they differ in form only (FMI 2.0 refers to variables by index, FMI 3.0 by
value reference; its types are Float64Type elements, its bounds attributes of the variable)."""

import math
from xml.etree import ElementTree as ET

from seacosim.fmi_slave import Port

# unit -> (quantity of its TypeDefinition, SI base-unit exponents, factor)
UNITS = {
    "m": ("Length", {"m": 1}, 1.0),
    "rad": ("Angle", {"rad": 1}, 1.0),
    "m/s": ("Velocity", {"m": 1, "s": -1}, 1.0),
    "rad/s": ("AngularVelocity", {"rad": 1, "s": -1}, 1.0),
    "s": ("Time", {"s": 1}, 1.0),
    "%": ("Command", {}, 0.01),
    "1": ("Dimensionless", {}, 1.0),
    "W": ("Power", {"kg": 1, "m": 2, "s": -3}, 1.0),
    "J": ("Energy", {"kg": 1, "m": 2, "s": -2}, 1.0),
    "A": ("ElectricCurrent", {"A": 1}, 1.0),
    "1/s": ("RotationalSpeed", {"s": -1}, 1.0),
    "kg": ("Mass", {"kg": 1}, 1.0),
    "kg/s": ("LinearDamping", {"kg": 1, "s": -1}, 1.0),
    "kg/m": ("QuadraticDamping", {"kg": 1, "m": -1}, 1.0),
    "kg.m2": ("MomentOfInertia", {"kg": 1, "m": 2}, 1.0),
    "kg.m2/s": ("RotationalDamping", {"kg": 1, "m": 2, "s": -1}, 1.0),
    "N": ("Force", {"kg": 1, "m": 1, "s": -2}, 1.0),
    "N.m.s": ("RotationalFriction", {"kg": 1, "m": 2, "s": -1}, 1.0),
    "Ohm": ("Resistance", {"kg": 1, "m": 2, "s": -3, "A": -2}, 1.0),
    "V.s": ("MagneticFlux", {"kg": 1, "m": 2, "s": -2, "A": -1}, 1.0),
    "N.m/A": ("TorqueConstant", {"kg": 1, "m": 2, "s": -2, "A": -1}, 1.0),
    "kg/m3": ("Density", {"kg": 1, "m": -3}, 1.0),
    "N.m": ("Torque", {"kg": 1, "m": 2, "s": -2}, 1.0),
    "N.m/rad": ("TorsionalStiffness", {"kg": 1, "m": 2, "s": -2, "rad": -1}, 1.0),
    "N.m.s/rad": ("RotationalDampingPerRadian", {"kg": 1, "m": 2, "s": -1, "rad": -1}, 1.0),
}

DISPLAY_UNITS = {"rad": ("deg", 180.0 / math.pi)}  # unit -> (display unit, factor: display = factor * unit)
# FMI 3.0 asks for exactly one independent variable; it takes the value reference after the ports'
# (fmi3_slave.Fmi3Slave answers it)
TIME = Port("time", "independent", "s", "simulation time")


def _units_and_types(ports, fmi):
    """UnitDefinitions and TypeDefinitions of the ports' units, in FMI `fmi`'s form."""
    unit_defs, type_defs = ET.Element("UnitDefinitions"), ET.Element("TypeDefinitions")
    for unit in sorted({port.unit for port in ports if not (port.integer or port.text)}):
        quantity, exponents, factor = UNITS[unit]
        element = ET.SubElement(unit_defs, "Unit", name=unit)
        base = {k: str(v) for k, v in exponents.items()}
        if factor != 1.0:
            base["factor"] = repr(factor)
        ET.SubElement(element, "BaseUnit", base)
        display = {}
        if unit in DISPLAY_UNITS:
            display_name, display_factor = DISPLAY_UNITS[unit]
            ET.SubElement(element, "DisplayUnit", name=display_name, factor=repr(display_factor))
            display = {"displayUnit": display_name}
        if fmi == 2:
            ET.SubElement(ET.SubElement(type_defs, "SimpleType", name=quantity), "Real", quantity=quantity, unit=unit,
                          **display)
        else:
            ET.SubElement(type_defs, "Float64Type", name=quantity, quantity=quantity, unit=unit, **display)
    return unit_defs, type_defs


def _typed(port, element):
    """The port's declaredType and bounds on `element` (FMI 2.0: the variable's type child)."""
    if not (port.integer or port.text):
        element.set("declaredType", UNITS[port.unit][0])
    for bound in ("min", "max"):
        value = getattr(port, bound)
        if value is not None:
            element.set(bound, str(int(value)) if port.integer else repr(float(value)))


def complete_model_description(root, ports, digest, fmi=2):
    """Add what pythonfmu (fmi 2) or pythonfmu3 (fmi 3) leaves out (see the module docstring)
    to a parsed modelDescription."""
    from seacosim import __version__

    root.set("version", f"{__version__}+{digest}")
    cosimulation = root.find("CoSimulation")
    cosimulation.set("needsExecutionTool", "false")
    position = list(root).index(cosimulation) + 1
    for element in ("UnitDefinitions", "TypeDefinitions"):  # pythonfmu3 writes empty ones for none registered
        for old in root.findall(element):
            root.remove(old)
    for offset, element in enumerate(_units_and_types(list(ports) + ([] if fmi == 2 else [TIME]), fmi)):
        root.insert(position + offset, element)
    (_complete_fmi2 if fmi == 2 else _complete_fmi3)(root, {port.name: port for port in ports})


def _dependencies(unknown, port, reference):
    """An output's direct feedthrough, by `reference` (name -> index or value reference)."""
    unknown.set("dependencies", " ".join(str(reference[name]) for name in port.depends_on))
    if port.depends_on:
        unknown.set("dependenciesKind", " ".join("dependent" for _ in port.depends_on))


def _complete_fmi2(root, by_name):
    index, names = {}, {}
    for i, variable in enumerate(root.find("ModelVariables"), start=1):
        port = by_name[variable.get("name")]
        index[port.name], names[i] = i, port.name
        _typed(port, variable[0])
    structure = root.find("ModelStructure")
    for unknown in structure.find("Outputs"):
        _dependencies(unknown, by_name[names[int(unknown.get("index"))]], index)
    initial = ET.SubElement(structure, "InitialUnknowns")
    for unknown in structure.find("Outputs"):
        ET.SubElement(initial, "Unknown", index=unknown.get("index"))


def _complete_fmi3(root, by_name):
    # the capabilities pythonfmu3 sets from a leftover loop variable, set as they are
    root.find("CoSimulation").attrib.update(
        canHandleVariableCommunicationStepSize="true", hasEventMode="false", providesIntermediateUpdate="false",
        canReturnEarlyAfterIntermediateUpdate="false", canBeInstantiatedOnlyOncePerProcess="false")
    variables = root.find("ModelVariables")
    reference = {variable.get("name"): variable.get("valueReference") for variable in variables}
    for variable in variables:
        _typed(by_name[variable.get("name")], variable)
    variables.insert(0, ET.Element("Float64", name=TIME.name, valueReference=str(len(by_name)), causality=TIME.kind,
                                   variability="continuous", description=TIME.description,
                                   declaredType=UNITS[TIME.unit][0]))
    name_of = {vr: name for name, vr in reference.items()}
    for unknown in root.find("ModelStructure").iterfind("Output"):
        _dependencies(unknown, by_name[name_of[unknown.get("valueReference")]], reference)
