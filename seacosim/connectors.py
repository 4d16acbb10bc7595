"""The connectors at the FMI boundary: each signal that passes between components is declared
here once, with its unit, range and description. The side that gives a signal takes its output
port from here (`outputs`), the side that takes it its input port (`inputs`), so the two ends of
a connection cannot disagree; the FMI 3.0 terminals are built from the same tuples.

A terminal is a connector a tool joins as one, plant to controller, as a Modelica bus would; the
build writes it into terminalsAndIcons/terminalsAndIcons.xml (matchingRule "plug": members match
by name, an output on one side meeting the input of the same name on the other)."""

from typing import NamedTuple, Optional
from xml.etree import ElementTree as ET

from seacosim.fmi_slave import INPUT, OUTPUT, Port


class Signal(NamedTuple):
    name: str
    unit: str
    description: str
    min: Optional[float] = None
    max: Optional[float] = None


def inputs(signals, start=None):
    """The input ports of `signals`; `start`: {name: start value} (default 0)."""
    start = start or {}
    return tuple(Port(s.name, INPUT, s.unit, s.description, start.get(s.name, 0.0), min=s.min, max=s.max)
                 for s in signals)


def outputs(signals, depends_on=()):
    """The output ports of `signals`, with direct feedthrough from the inputs `depends_on`."""
    return tuple(Port(s.name, OUTPUT, s.unit, s.description, depends_on=tuple(depends_on)) for s in signals)


def names(signals):
    return tuple(s.name for s in signals)


# a vehicle plant's outputs: pose in {I}, velocities in {B} (SNAME)
POSITION = (
    Signal("x", "m", "position along the inertial x axis"),
    Signal("y", "m", "position along the inertial y axis"),
    Signal("psi", "rad", "heading, angle of the body x axis to the inertial x axis"),
)
VELOCITY = (
    Signal("u", "m/s", "surge speed in the body frame"),
    Signal("v", "m/s", "sway speed in the body frame"),
    Signal("r", "rad/s", "yaw rate"),
)
# every vehicle plant's inputs besides its actuation
CURRENT = (
    Signal("current_x", "m/s", "constant ocean current along the inertial x axis"),
    Signal("current_y", "m/s", "constant ocean current along the inertial y axis"),
)
# MEDUSA's stern thrusters, a homing law to the plant
THRUSTER_COMMANDS = (
    Signal("a_port", "%", "portside thruster command, percent of n_max"),
    Signal("a_starboard", "%", "starboard thruster command, percent of n_max"),
)
# what the plant's thrusters act on, to a power model: a failed thruster's is 0
APPLIED_COMMANDS = (
    Signal("a_port_applied", "%", "portside command the thruster acts on: saturated to [a_min, a_max], 0 once failed"),
    Signal("a_starboard_applied", "%", "starboard command the thruster acts on: saturated, 0 once failed"),
)
# Tortuga: the velocity controller's demand to the allocation, the allocation's realised force
# to the plant, the steering's angles to the allocation
DEMANDED_FORCE = (
    Signal("tau_x", "N", "demanded surge force"),
    Signal("tau_y", "N", "demanded sway force"),
    Signal("tau_n", "N.m", "demanded yaw moment"),
)
BODY_FORCE = (
    Signal("F_x", "N", "surge force in the body frame (realised, attenuated)"),
    Signal("F_y", "N", "sway force in the body frame (realised, attenuated)"),
    Signal("N_z", "N.m", "yaw moment (realised, attenuated)"),
)
STEERING = tuple(Signal(f"alpha_{i}", "rad", f"steering angle of thruster T{i}") for i in range(1, 5))


class Terminal(NamedTuple):
    name: str
    kind: str  # terminalKind: the terminals a tool may connect are of one kind
    description: str
    members: tuple  # port names, each the terminal's member of the same name


MEDUSA_HOMING = Terminal("homing", "seacosim.medusa_homing", "MEDUSA pose to the homing law, thruster commands back",
                         names(POSITION + THRUSTER_COMMANDS))
# the MPC predicts from the whole state: pose and body velocities out, the same commands back
MEDUSA_STATE_FEEDBACK = Terminal("state_feedback", "seacosim.medusa_state_feedback",
                                 "MEDUSA pose and body velocities to a state-feedback law, thruster commands back",
                                 names(POSITION + VELOCITY + THRUSTER_COMMANDS))
TORTUGA_STEERING = Terminal("steering", "seacosim.tortuga_steering", "Tortuga's four steering angles", names(STEERING))


def terminals_xml(slave_class):
    """terminalsAndIcons.xml of a slave class's `terminals` (bytes), or None if it has none."""
    if not slave_class.terminals:
        return None
    present = {port.name for port in slave_class.ports}
    root = ET.Element("fmiTerminalsAndIcons", fmiVersion="3.0")
    element = ET.SubElement(root, "Terminals")
    for terminal in slave_class.terminals:
        missing = sorted(set(terminal.members) - present)
        if missing:
            raise ValueError(f"{slave_class.__name__}: terminal {terminal.name} names no port {', '.join(missing)}")
        node = ET.SubElement(element, "Terminal", name=terminal.name, matchingRule="plug", terminalKind=terminal.kind,
                             description=terminal.description)
        for member in terminal.members:
            ET.SubElement(node, "TerminalMemberVariable", variableName=member, memberName=member, variableKind="signal")
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")
