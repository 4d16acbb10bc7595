"""What the build adds to pythonfmu's modelDescription.xml so that `fmpy validate` reports no
problem: UnitDefinitions, TypeDefinitions (one per quantity), each variable's declaredType and
min/max, ModelStructure/InitialUnknowns, the outputs' direct feedthrough dependencies and
needsExecutionTool="false"."""

from xml.etree import ElementTree as ET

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

def complete_model_description(root, ports, digest):
    """Add what pythonfmu leaves out (see the module docstring) to a parsed modelDescription."""
    from . import __version__

    root.set("version", f"{__version__}+{digest}")
    root.find("CoSimulation").set("needsExecutionTool", "false")
    by_name = {port.name: port for port in ports}
    units = sorted({port.unit for port in ports if not (port.integer or port.text)})
    children = list(root)
    position = children.index(root.find("CoSimulation")) + 1
    unit_defs = ET.Element("UnitDefinitions")
    type_defs = ET.Element("TypeDefinitions")
    for unit in units:
        quantity, exponents, factor = UNITS[unit]
        element = ET.SubElement(unit_defs, "Unit", name=unit)
        base = {k: str(v) for k, v in exponents.items()}
        if factor != 1.0:
            base["factor"] = repr(factor)
        ET.SubElement(element, "BaseUnit", base)
        simple = ET.SubElement(type_defs, "SimpleType", name=quantity)
        ET.SubElement(simple, "Real", quantity=quantity, unit=unit)
    root.insert(position, unit_defs)
    root.insert(position + 1, type_defs)

    index, names = {}, {}
    for i, variable in enumerate(root.find("ModelVariables"), start=1):
        port = by_name[variable.get("name")]
        index[port.name], names[i] = i, port.name
        typed = variable[0]
        if not (port.integer or port.text):
            typed.set("declaredType", UNITS[port.unit][0])
        for bound in ("min", "max"):
            value = getattr(port, bound)
            if value is not None:
                typed.set(bound, str(int(value)) if port.integer else repr(float(value)))
    structure = root.find("ModelStructure")
    for unknown in structure.find("Outputs"):
        port = by_name[names[int(unknown.get("index"))]]
        unknown.set("dependencies", " ".join(str(index[name]) for name in port.depends_on))
        if port.depends_on:
            unknown.set("dependenciesKind", " ".join("dependent" for _ in port.depends_on))
    initial = ET.SubElement(structure, "InitialUnknowns")
    for unknown in structure.find("Outputs"):
        ET.SubElement(initial, "Unknown", index=unknown.get("index"))
