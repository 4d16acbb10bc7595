"""SSP system files: read with fmpy, checked before any FMU runs.

A system is a `.ssp` archive or a folder holding `SystemStructure.ssd` (and its `.ssv`
parameter sets). fmpy parses and schema-validates the SSD; this module adds what a master
needs and fmpy leaves out: the parameter values of ParameterBindings and `.ssv` files,
the DefaultExperiment, the step size, and the checks that refuse a broken system before the
run, each message naming the item.

An archive's members are extracted into a private temporary folder (each member path checked
to stay inside it, sizes bounded) and its FMU sources resolved there; `open_system` removes
the folder when the run ends, however it ends. A component source that is not found beside
the SSD is looked for by file name in `fmu_dir` (the shipped systems name `resources/X.fmu`).
"""

import atexit
import io
import math
import shutil
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description
from fmpy.ssp.ssd import read_ssd
from lxml import etree

from seacosim.orchestration import units, workdirs
from seacosim.fmu_folders import built_fmu

SSD_NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}


MAX_DESCRIPTION_BYTES = 64 << 20  # an SSD, SSV or SSM: the shipped ones are a few kB


class SystemFileError(ValueError):
    """A system file that cannot run; the message names the offending item."""


# FMI 3.0's value types as SSP (and FMI 2.0) name them, so that connectors and connections
# compare across the versions of a mixed system
_SSP_TYPES = {"Float64": "Real", "Float32": "Real", "Int32": "Integer", "Int64": "Integer", "Int16": "Integer",
              "Int8": "Integer", "UInt32": "Integer", "UInt16": "Integer", "UInt8": "Integer", "UInt64": "Integer"}


def value_type(variable):
    """An fmpy variable's type as SSP names it: Real, Integer, Boolean, String or Enumeration."""
    return _SSP_TYPES.get(variable.type, variable.type)


@dataclass
class Declared:
    """How a system file gives a parameter value: its SSV type, its unit and the units defined
    where it is (SSD and SSV), and the file."""

    type: str
    unit: str
    units: dict
    where: str


@dataclass
class Connector:
    """An SSD connector: its kind, its type (Real, ...: None if it names none) and unit."""

    kind: str
    type: str = None
    unit: str = None


@dataclass
class Component:
    name: str
    fmu: Path
    parameters: dict = field(default_factory=dict)  # variable name -> value (str from XML, or number)
    model: object = None  # fmpy ModelDescription, once loaded
    connectors: dict = field(default_factory=dict)  # the SSD's connector name -> Connector
    declared: dict = field(default_factory=dict)  # parameter name -> Declared, for the system file's values
    units: dict = field(default_factory=dict)  # variable name -> its units.Unit (or None), once loaded
    warnings: list = field(default_factory=list)


@dataclass
class Connection:
    source: str  # component name
    output: str
    target: str
    input: str
    convert: units.Conversion = units.IDENTITY  # from the output's unit to the input's
    transformation: units.Conversion = None  # the SSD's LinearTransformation, which replaces `convert`


@dataclass
class System:
    name: str
    path: Path
    components: dict
    connections: list
    start_time: float
    stop_time: float
    step_size: float
    warnings: list = field(default_factory=list)
    workdir: str = None  # the private folder an archive was extracted to
    fmu_dir: Path = None  # where component sources not found beside the SSD were looked for
    units: dict = field(default_factory=dict)  # the SSD's ssc:Units: name -> units.Unit

    def sources(self):
        """Every file a run of this system reads: the archive or the folder's SSD, SSV and SSM
        files, and the components' FMUs (resolved paths)."""
        if self.path.is_dir() or self.path.name == "SystemStructure.ssd":
            folder = self.path if self.path.is_dir() else self.path.parent
            files = [f for f in folder.rglob("*") if f.is_file() and f.suffix in (".ssd", ".ssv", ".ssm")]
        else:
            files = [self.path]
        return {Path(f).resolve() for f in [*files, *(c.fmu for c in self.components.values())]}

    def close(self):
        if self.workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)
            _WORKDIRS.discard(self.workdir)
            self.workdir = None


# the extraction folders not yet removed: removed at exit too, should a caller forget close()
_WORKDIRS = set()
atexit.register(lambda: [shutil.rmtree(d, ignore_errors=True) for d in list(_WORKDIRS)])


@contextmanager
def open_system(path, fmu_dir=None, check=True):
    """`load_system` whose extraction folder is removed when the block ends."""
    system = load_system(path, fmu_dir, check)
    try:
        yield system
    finally:
        system.close()


def load_system(path, fmu_dir=None, check=True):
    """Read an SSP system and, with `check`, refuse it (SystemFileError) if it cannot run.
    An archive is extracted into a private folder: call `close()`, or use `open_system`."""
    path = Path(path)
    if not path.exists():
        raise SystemFileError(f"system file not found: {path}")
    workdir = None
    workdirs.remove_stale()  # what killed runs left behind
    if path.is_file() and path.name != "SystemStructure.ssd":
        workdir = _extract(path)
    try:
        return _load(path, Path(workdir) if workdir else path, fmu_dir, check, workdir)
    except BaseException:
        if workdir:
            shutil.rmtree(workdir, ignore_errors=True)
            _WORKDIRS.discard(workdir)
        raise


def _extract(archive):
    """Extract an .ssp into a new private folder (`workdirs.extract`)."""
    workdir = workdirs.extract(archive, "ssp", SystemFileError, "SSP archive")
    _WORKDIRS.add(workdir)
    return workdir


def _load(path, folder, fmu_dir, check, workdir):
    archive, base = _as_archive(folder)
    try:
        ssd = read_ssd(archive)
    except Exception as error:  # fmpy raises plain Exception for schema problems
        raise SystemFileError(f"{path}: {error}") from None
    archive.seek(0)
    opened = zipfile.ZipFile(archive)
    root = etree.parse(opened.open("SystemStructure.ssd")).getroot()
    start, stop = _default_experiment(root)
    ssd_units = units.units_in(root, f"{path}", SystemFileError)
    connectors = _connectors(root)
    components = {}
    for element in ssd.system.elements:
        if element.name in components:
            raise SystemFileError(f"{path}: two components are named {element.name!r}")
        component = Component(element.name, _source(base, element.source, fmu_dir),
                              connectors=connectors.get(element.name, {}))
        for binding in element.parameterBindings:
            where = binding.source or f"{path} (a ParameterBinding of {element.name})"
            known = {**ssd_units, **_ssv_units(opened, binding.source, where)}
            prefix = binding.prefix or ""
            for parameter_set in binding.parameterValues:
                given = set()
                for parameter in parameter_set.parameters:
                    if not parameter.name.startswith(prefix):  # SSP: the binding takes the prefixed names
                        component.warnings.append(f"component {element.name}: parameter {parameter.name} of {where} "
                                                  f"does not begin with the binding's prefix {prefix!r}; not applied")
                        continue
                    name = parameter.name[len(prefix):]
                    if name in given:
                        raise SystemFileError(f"component {element.name}: parameter {name} is given twice in {where}")
                    given.add(name)
                    if name in component.parameters:  # SSP: a later binding overrides an earlier one
                        previous = component.declared[name].where
                        component.warnings.append(f"component {element.name}: parameter {name} of {previous} is "
                                                  f"overridden by {where}")
                    component.parameters[name] = parameter.value
                    component.declared[name] = Declared(parameter.type, parameter.unit, known, where)
        components[element.name] = component
    connections = _connections(root)
    system = System(ssd.name or path.stem, path, components, connections, start, stop, _step_size(root),
                    workdir=workdir, fmu_dir=fmu_dir, units=ssd_units)
    for component in components.values():
        system.warnings.extend(component.warnings)
    if check:
        check_system(system)
    return system


def _connections(root):
    """The system's connections; one with an ssc:LinearTransformation converts by it (target =
    factor * source + offset, in place of the unit conversion, as libcosim applies it)."""
    connections = []
    for element in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", SSD_NS):
        c = Connection(element.get("startElement"), element.get("startConnector"), element.get("endElement"),
                       element.get("endConnector"))
        where = f"connection {c.source}.{c.output} -> {c.target}.{c.input}"
        for child in element:
            kind = etree.QName(child).localname if isinstance(child.tag, str) else None
            if kind == "LinearTransformation":
                c.transformation = units.Conversion(_finite(child.get("factor", 1.0), f"{where}: factor"),
                                                    _finite(child.get("offset", 0.0), f"{where}: offset"))
            elif kind and kind.endswith("Transformation"):
                raise SystemFileError(f"{where}: an ssc:{kind} is not supported (a LinearTransformation is)")
        connections.append(c)
    return connections


def _ssv_units(archive, source, where):
    """{name: Unit} an SSV file of the archive defines ({} for none, or an SSV fmpy has read
    already and found wanting)."""
    if not source or source not in archive.namelist():
        return {}
    return units.units_in(etree.parse(archive.open(source)).getroot(), where, SystemFileError)


def _source(base, source, fmu_dir):
    fmu = (base / source).resolve()
    if not fmu.is_file() and fmu_dir is not None:
        built = built_fmu(source, fmu_dir)
        if built.is_file():
            return built.resolve()
    return fmu


def _as_archive(path):
    """fmpy reads SSDs from an archive: a folder is packed in memory. Returns (archive, base folder)."""
    if path.is_dir():
        if not (path / "SystemStructure.ssd").is_file():
            raise SystemFileError(f"{path} holds no SystemStructure.ssd")
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w") as archive:
            for file in path.rglob("*"):
                if file.is_file() and file.suffix in (".ssd", ".ssv", ".ssm"):
                    if file.stat().st_size > MAX_DESCRIPTION_BYTES:  # read whole by the XML parsers
                        raise SystemFileError(f"{file}: {file.stat().st_size} bytes, more than the "
                                              f"{MAX_DESCRIPTION_BYTES >> 20} MiB a system description may have")
                    archive.write(file, file.relative_to(path))
        buffer.seek(0)
        return buffer, path
    return _as_archive(path.parent)  # the SystemStructure.ssd itself


def _connectors(root):
    """{component: {connector: Connector}} from the SSD (fmpy reads no connector types)."""
    result = {}
    for element in root.iterfind(".//ssd:Component", SSD_NS):
        found = result.setdefault(element.get("name"), {})
        for connector in element.iterfind("ssd:Connectors/ssd:Connector", SSD_NS):
            name = connector.get("name")
            if name in found:
                raise SystemFileError(f"component {element.get('name')}: two SSD connectors are named {name!r}")
            types = [child for child in connector if isinstance(child.tag, str)
                     and etree.QName(child).localname in ("Real", "Integer", "Boolean", "String", "Enumeration",
                                                          "Binary")]
            found[name] = Connector(connector.get("kind"), etree.QName(types[0]).localname if types else None,
                                    types[0].get("unit") if types else None)
    return result


def _finite(value, where):
    """float(value); SystemFileError '<where> is not a number' or '... is not finite' otherwise."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise SystemFileError(f"{where} is not a number") from None
    if not math.isfinite(number):
        raise SystemFileError(f"{where} is not finite")
    return number


def _time(text, what):
    """A finite time from the SSD."""
    return _finite(text, f"{what} = {text!r}")


def _default_experiment(root):
    experiment = root.find("ssd:DefaultExperiment", SSD_NS)
    if experiment is None:
        return 0.0, None
    stop = experiment.get("stopTime")
    return (_time(experiment.get("startTime", 0.0), "DefaultExperiment startTime"),
            _time(stop, "DefaultExperiment stopTime") if stop is not None else None)


def _step_size(root):
    """The OSP annotation's baseStepSize, which libcosim reads too; None if absent."""
    algorithm = root.find(".//osp:FixedStepAlgorithm", SSD_NS)
    return _time(algorithm.get("baseStepSize"), "baseStepSize") if algorithm is not None else None


def check_system(system):
    """Refuse what cannot run, naming it; collect warnings for unconnected inputs."""
    load_models(system)
    check_connections(system)


def load_models(system):
    """Read each component's modelDescription and check its parameter bindings."""
    for component in system.components.values():
        if not component.fmu.is_file():
            where = f" nor in {built_fmu(component.fmu, system.fmu_dir).parent.resolve()}" \
                if system.fmu_dir is not None else ""
            raise SystemFileError(f"component {component.name}: FMU file not found: {component.fmu}{where} "
                                  "(build the FMUs with `seacosim build`, or give their folder with --fmus)")
        workdirs.check_archive(component.fmu, SystemFileError, "FMU")  # what extracting it at the run would refuse
        try:
            component.model = read_model_description(str(component.fmu))
        except Exception as error:
            raise SystemFileError(f"component {component.name}: cannot read {component.fmu.name}: {error}") from None
        variables = _variables(component)
        defined = {**system.units, **units.of_model(component.model)}  # the FMU's own definitions first
        component.units = {name: _unit_of(component, v, defined) for name, v in variables.items()}
        for name, value in component.parameters.items():
            variable = variables.get(name)
            if variable is None:
                raise SystemFileError(f"component {component.name}: parameter binding names unknown variable {name!r}")
            if variable.causality not in ("parameter", "input") and variable.variability != "tunable":
                raise SystemFileError(f"component {component.name}: {name} is a {variable.causality}, it cannot be set")
            component.parameters[name] = _bound_value(component, variable, value)
        for name, connector in component.connectors.items():
            variable = variables.get(name)
            where = f"component {component.name}: SSD connector {name!r}"
            if variable is None:
                raise SystemFileError(f"{where}: {component.fmu.name} has no such variable")
            if connector.kind in ("input", "output", "parameter") and connector.kind != variable.causality:
                raise SystemFileError(f"{where} is declared {connector.kind}, the FMU's variable is a "
                                      f"{variable.causality}")
            if connector.type is not None and connector.type != value_type(variable):
                raise SystemFileError(f"{where} is declared {connector.type}, the FMU's variable is {variable.type}")
            declared = units.lookup(connector.unit, defined, f"{where} (unit {connector.unit!r})", SystemFileError)
            own = component.units[name]
            if declared is not None and own is not None and declared.exponents + (declared.factor, declared.offset) \
                    != own.exponents + (own.factor, own.offset):  # a connector cannot contradict its FMU
                raise SystemFileError(f"{where} is declared in {declared.name}, the FMU's variable is in {own.name}")
            component.units[name] = own or declared


def _unit_of(component, variable, defined):
    """The Unit of an FMU variable (None for none); refused if the FMU names it without a
    definition and the system defines none either."""
    name = units.variable_unit(variable)
    return units.lookup(name, defined, f"component {component.name}: variable {variable.name}", SystemFileError)


def _bound_value(component, variable, value):
    """A parameter value of the system file, of the variable's type (an ssv:String is no Real)
    and converted from its declared unit to the variable's, then checked (`checked_value`)."""
    declared = component.declared.get(variable.name)
    if declared is not None:
        where = f"component {component.name}: parameter {variable.name} ({declared.where})"
        if declared.type not in (None, value_type(variable)):
            raise SystemFileError(f"{where} is given as ssv:{declared.type}; the FMU's variable is "
                                  f"{value_type(variable)}")
        target = component.units.get(variable.name)
        if declared.unit and declared.unit != getattr(target, "name", None):  # one name: one unit
            if target is None:
                raise SystemFileError(f"{where} is given in {declared.unit}; the FMU's variable has no unit")
            source = units.lookup(declared.unit, declared.units, where, SystemFileError)
            value = units.conversion(source, target, where, SystemFileError)(_finite(value, where))
    return checked_value(component.name, variable, value)


def check_connections(system):
    """Connections between existing outputs and inputs of one type; warnings for loose inputs."""
    for c in system.connections:
        where = f"connection {c.source}.{c.output} -> {c.target}.{c.input}"
        source = _variable_of(system, c.source, c.output, where)
        target = _variable_of(system, c.target, c.input, where)
        if source.causality != "output":
            raise SystemFileError(f"{where}: {c.source}.{c.output} is a {source.causality}, not an output")
        if target.causality != "input":
            raise SystemFileError(f"{where}: {c.target}.{c.input} is a {target.causality}, not an input")
        if value_type(source) != value_type(target):
            raise SystemFileError(f"{where}: type {source.type} does not match {target.type}")
        c.convert = c.transformation or units.conversion(system.components[c.source].units.get(c.output),
                                                         system.components[c.target].units.get(c.input), where,
                                                         SystemFileError)
    driven = {}
    for c in system.connections:
        other = driven.setdefault((c.target, c.input), c)
        if other is not c:
            raise SystemFileError(f"input {c.target}.{c.input} has two connections, from {other.source}.{other.output} "
                                  f"and from {c.source}.{c.output}")
    for component in system.components.values():
        for variable in component.model.modelVariables:
            if variable.causality == "input" and (component.name, variable.name) not in driven \
                    and variable.name not in component.parameters:
                system.warnings.append(f"input {component.name}.{variable.name} is not connected; "
                                       f"it keeps its start value {variable.start}")
    if system.step_size is not None and not system.step_size > 0:
        raise SystemFileError(f"step size {system.step_size} must be > 0")


def _variables(component):
    return {v.name: v for v in component.model.modelVariables}


def _variable_of(system, component_name, variable_name, where):
    component = system.components.get(component_name)
    if component is None:
        raise SystemFileError(f"{where}: unknown component {component_name!r}")
    variable = _variables(component).get(variable_name)
    if variable is None:
        raise SystemFileError(f"{where}: component {component_name} has no variable {variable_name!r}")
    return variable


INT32 = (-(2**31), 2**31 - 1)  # fmi2Integer
BOOLEANS = {"true": True, "1": True, "false": False, "0": False}


def checked_value(component, variable, value):
    """The value to set, of the variable's type and within its declared range; SystemFileError
    naming the parameter otherwise (a Real is refused if not finite, an Integer if not integral
    or beyond 32 bits: fmpy would truncate 1.99 to 1 and wrap 4294967298 to 2)."""
    name, kind = variable.name, value_type(variable)
    where = f"component {component}: parameter {name} = {value!r}"
    if kind == "String":
        return str(value)
    if kind == "Boolean":
        if isinstance(value, bool):
            return value
        if str(value).strip().lower() not in BOOLEANS:
            raise SystemFileError(f"{where} is not a Boolean (true, false, 1 or 0)")
        return BOOLEANS[str(value).strip().lower()]
    number = _finite(value, where)
    if kind in ("Integer", "Enumeration"):
        if number != int(number) or not INT32[0] <= number <= INT32[1]:
            raise SystemFileError(f"{where} is not a 32-bit integer")
        number = int(number)
    low, high = (None if bound is None else float(bound) for bound in (variable.min, variable.max))
    if (low is not None and number < low) or (high is not None and number > high):
        raise SystemFileError(f"{where} is outside [{'-inf' if low is None else f'{low:g}'}, "
                              f"{'inf' if high is None else f'{high:g}'}]")
    return number


def apply_overrides(system, assignments):
    """--set component.parameter=value overrides, checked like the bindings."""
    for assignment in assignments:
        target, sep, value = assignment.partition("=")
        component_name, dot, name = target.partition(".")
        if not sep or not dot:
            raise SystemFileError(f"--set {assignment!r}: expected component.parameter=value")
        component = system.components.get(component_name)
        if component is None:
            raise SystemFileError(f"--set {assignment!r}: unknown component {component_name!r}")
        variable = _variables(component).get(name)
        if variable is None or variable.causality not in ("parameter", "input"):
            raise SystemFileError(f"--set {assignment!r}: {component_name} has no parameter {name!r}")
        driver = next((c for c in system.connections if (c.target, c.input) == (component_name, name)), None)
        if driver is not None:  # the connection would overwrite the value at the first step
            raise SystemFileError(f"--set {assignment!r}: {component_name}.{name} is connected to "
                                  f"{driver.source}.{driver.output}")
        component.parameters[name] = checked_value(component_name, variable, value)
