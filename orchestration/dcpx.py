"""DCP slave descriptions (`.dcpx`, DCP 1.0 section 4): written for a served FMU from its
modelDescription, and read for any slave a master drives.

A served component's variables keep their FMI names and value references; its Real inputs
and outputs become Float64 Inputs and Outputs, its parameters Parameters of their type. The
slave takes any time resolution (one `Resolution` with fixed="false": the master picks the one
that makes a communication step one step) and all three operating modes, on one UDP port for
control and data.
"""

import math
import uuid as uuidlib
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import NamedTuple

from seacosim.orchestration.dcp import MAJOR_VERSION, MINOR_VERSION, OpMode
from seacosim.orchestration.system import value_type

MAX_PDU_SIZE = 65507  # a UDP datagram over IPv4
MAX_STEPS = 1000  # of one STC_do_step: a slave's work between two looks at its socket
_TYPES = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Int32", "Boolean": "Uint8", "String": "String"}
_MODES = {"HardRealTime": OpMode.HRT, "SoftRealTime": OpMode.SRT, "NonRealTime": OpMode.NRT}


class DescriptionError(ValueError):
    """A slave description that cannot be read, or does not fit the component it stands for."""


class Variable(NamedTuple):
    name: str
    value_reference: int
    causality: str  # Input, Output, Parameter or StructuralParameter
    type: str  # Float64, Int32, ...
    start: str | None
    variability: str = "continuous"  # fixed or tunable for a parameter


class Resolution(NamedTuple):
    numerator: int
    denominator: int
    fixed: bool


class SlaveDescription(NamedTuple):
    name: str
    uuid: uuidlib.UUID
    op_modes: frozenset  # of OpMode
    resolutions: tuple  # of Resolution; empty: any
    control: tuple | None  # (host, port) from the UDP_IPv4 Control element
    variables: tuple  # of Variable
    max_steps: int | None = None  # of one STC_do_step (NonRealTime maxSteps)

    def by_name(self, causality):
        return {v.name: v for v in self.variables if v.causality == causality}


def slave_uuid(model):
    """The DCP uuid of an FMU: its guid where that is a UUID (FMI 2.0 guid, 3.0 instantiationToken),
    else a name-based UUID of it."""
    token = model.guid.strip("{}")
    try:
        return uuidlib.UUID(token)
    except ValueError:
        return uuidlib.uuid5(uuidlib.NAMESPACE_URL, token)


def describe(model, name, host, port):
    """The slave description (XML text) of an FMU served as `name` on host:port."""
    root = ET.Element("dcpSlaveDescription", dcpMajorVersion=str(MAJOR_VERSION), dcpMinorVersion=str(MINOR_VERSION),
                      dcpSlaveName=name, uuid=str(slave_uuid(model)), description=model.description or "",
                      generationTool="seacosim serve --describe", variableNamingConvention="structured")
    modes = ET.SubElement(root, "OpMode")
    ET.SubElement(modes, "HardRealTime")
    ET.SubElement(modes, "SoftRealTime")
    ET.SubElement(modes, "NonRealTime", defaultSteps="1", fixedSteps="false", minSteps="1", maxSteps=str(MAX_STEPS))
    ET.SubElement(ET.SubElement(root, "TimeRes"), "Resolution", numerator="1", denominator="10", fixed="false",
                  recommended="true")
    udp = ET.SubElement(ET.SubElement(root, "TransportProtocols"), "UDP_IPv4", maxPduSize=str(MAX_PDU_SIZE))
    ET.SubElement(udp, "Control", host=host, port=str(port))
    for kind in ("DAT_input_output", "DAT_parameter"):
        ET.SubElement(ET.SubElement(udp, kind, host=host), "AvailablePort", port=str(port))
    ET.SubElement(root, "CapabilityFlags", canAcceptConfigPdus="true", canHandleReset="true",
                  canHandleVariableSteps="true", canMonitorHeartbeat="false", canProvideLogOnRequest="false",
                  canProvideLogOnNotification="false")
    variables = ET.SubElement(root, "Variables")
    for v in served_variables(model):
        element = ET.SubElement(variables, "Variable", name=v.name, valueReference=str(v.value_reference))
        if v.causality == "Parameter":  # the schema's default, continuous, is no parameter's
            element.set("variability", v.variability)
        typed = ET.SubElement(ET.SubElement(element, v.causality), v.type)
        if v.start is not None:
            typed.set("start", v.start)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def served_variables(model):
    """The DCP variables of an FMU: Real inputs and outputs, parameters of any FMI type."""
    served, seen = [], {}
    for v in model.modelVariables:
        kind = value_type(v)
        if v.causality in ("input", "output") and kind == "Real":
            causality = v.causality.capitalize()
        elif v.causality == "parameter" and kind in _TYPES:
            causality = "Parameter"
        else:
            continue
        if v.valueReference in seen:  # DCP value references are unique
            raise DescriptionError(f"{model.modelName}: {v.name} and {seen[v.valueReference]} share value "
                                   f"reference {v.valueReference}")
        seen[v.valueReference] = v.name
        start = None if v.start is None else str(v.start)
        if kind == "Boolean" and start is not None:  # a Uint8 of the schema: digits
            start = "1" if start.lower() in ("1", "true") else "0"
        if start is None and causality != "Output":
            start = "0"  # DCP requires a start for inputs and parameters
        served.append(Variable(v.name, v.valueReference, causality, _TYPES[kind], start,
                               "tunable" if v.variability == "tunable" else "fixed" if causality == "Parameter"
                               else "continuous"))
    return served


def from_model(model, name, host="127.0.0.1", port=0):
    """The description a served FMU gives itself, read back as a SlaveDescription."""
    return parse(describe(model, name, host, port), f"{name} (from its modelDescription)")


def read(path):
    path = Path(path)
    if not path.is_file():
        raise DescriptionError(f"slave description not found: {path}")
    return parse(path.read_text(encoding="utf-8"), str(path))


def parse(text, where):
    """A SlaveDescription of .dcpx text; DescriptionError naming `where` and the fault otherwise."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise DescriptionError(f"{where}: not XML ({error})") from None
    if root.tag != "dcpSlaveDescription":
        raise DescriptionError(f"{where}: the root element is <{root.tag}>, not <dcpSlaveDescription>")
    if root.get("dcpMajorVersion") != str(MAJOR_VERSION):
        raise DescriptionError(f"{where}: DCP version {root.get('dcpMajorVersion')}.{root.get('dcpMinorVersion')}, "
                               f"this master speaks {MAJOR_VERSION}.{MINOR_VERSION}")
    try:
        identity = uuidlib.UUID(root.get("uuid", ""))
    except ValueError:
        raise DescriptionError(f"{where}: uuid {root.get('uuid')!r} is not a UUID") from None
    modes = frozenset(mode for tag, mode in _MODES.items() if root.find(f"OpMode/{tag}") is not None)
    if not modes:
        raise DescriptionError(f"{where}: <OpMode> names no operating mode")
    try:
        resolutions = tuple(Resolution(int(r.get("numerator", "1")), int(r.get("denominator", "1000")),
                                       r.get("fixed", "true") == "true") for r in root.iterfind("TimeRes/Resolution"))
        control = root.find("TransportProtocols/UDP_IPv4/Control")
        control = (control.get("host"), int(control.get("port"))) if control is not None else None
        variables = []
        for element in root.iterfind("Variables/Variable"):
            (causality,) = [c for c in element if c.tag in ("Input", "Output", "Parameter", "StructuralParameter")]
            (typed,) = list(causality)
            start = typed.get("start")
            if typed.tag == "Float64" and start is not None and not _finite(start):  # a master sends it
                raise ValueError(f"variable {element.get('name')}: start {start!r} is not a finite number")
            variables.append(Variable(element.get("name"), int(element.get("valueReference")), causality.tag,
                                      typed.tag, start, element.get("variability", "continuous")))
        nrt = root.find("OpMode/NonRealTime")
        steps = None if nrt is None or nrt.get("maxSteps") is None else int(nrt.get("maxSteps"))
    except (TypeError, ValueError) as error:
        raise DescriptionError(f"{where}: {error}") from None
    return SlaveDescription(root.get("dcpSlaveName", ""), identity, modes, resolutions, control, tuple(variables),
                            steps)


def _finite(text):
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False
