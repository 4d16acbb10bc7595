"""The FMI 3.0 terminals of the components: the connectors a tool joins as one, plant to
controller, as a Modelica bus would. A terminal lists port names; each side declares the same
terminal, so the member names are written once here and the causalities come from the ports
(an output on one side meets an input of the same member name on the other). The build writes
them into terminalsAndIcons/terminalsAndIcons.xml (matchingRule "plug": members match by name)."""

from typing import NamedTuple
from xml.etree import ElementTree as ET


class Terminal(NamedTuple):
    name: str
    kind: str  # terminalKind: the terminals a tool may connect are of one kind
    description: str
    members: tuple  # port names, each the terminal's member of the same name


MEDUSA_HOMING = Terminal("homing", "seacosim.medusa_homing", "MEDUSA pose to the homing law, thruster commands back",
                         ("x", "y", "psi", "a_port", "a_starboard"))
# the MPC predicts from the whole state: pose and body velocities out, the same commands back
MEDUSA_STATE_FEEDBACK = Terminal("state_feedback", "seacosim.medusa_state_feedback",
                                 "MEDUSA pose and body velocities to a state-feedback law, thruster commands back",
                                 ("x", "y", "psi", "u", "v", "r", "a_port", "a_starboard"))
TORTUGA_STEERING = Terminal("steering", "seacosim.tortuga_steering", "Tortuga's four steering angles",
                            ("alpha_1", "alpha_2", "alpha_3", "alpha_4"))


def terminals_xml(slave_class):
    """terminalsAndIcons.xml of a slave class's `terminals` (bytes), or None if it has none."""
    if not slave_class.terminals:
        return None
    names = {port.name for port in slave_class.ports}
    root = ET.Element("fmiTerminalsAndIcons", fmiVersion="3.0")
    element = ET.SubElement(root, "Terminals")
    for terminal in slave_class.terminals:
        missing = sorted(set(terminal.members) - names)
        if missing:
            raise ValueError(f"{slave_class.__name__}: terminal {terminal.name} names no port {', '.join(missing)}")
        node = ET.SubElement(element, "Terminal", name=terminal.name, matchingRule="plug", terminalKind=terminal.kind,
                             description=terminal.description)
        for member in terminal.members:
            ET.SubElement(node, "TerminalMemberVariable", variableName=member, memberName=member, variableKind="signal")
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")
