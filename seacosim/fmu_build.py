"""Build the project's FMI 2.0 co-simulation FMUs with pythonfmu into build/fmus/, and the
shipped systems as self-contained .ssp archives into build/systems/.

What the build adds to pythonfmu's output:
- the component's Python code is bundled under a package named after a hash of its sources
  (seacosim_<hash>), and the slave module too, so FMUs of different builds loaded into one
  process cannot shadow each other's modules (pythonfmu FMUs share one interpreter);
- modelDescription.xml gets UnitDefinitions, TypeDefinitions (one per quantity), each
  variable's declaredType and min/max, ModelStructure/InitialUnknowns, the outputs' direct
  feedthrough dependencies, and needsExecutionTool="false", so that `fmpy validate` finds no
  problem; the DefaultExperiment (0 to 1600 s, step 0.1 s) comes from the slave class.

Usage: python build/build_fmus.py [--output build/fmus] [NAME ...]  (or `seacosim build`, `make fmus`)
"""

import argparse
import hashlib
import re
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUTPUT = ROOT / "build" / "fmus"
# FMU name -> its slave script
COMPONENTS = {
    "MedusaPlant": "fmus/medusa_plant/fmu.py",
    "ThrusterPower": "fmus/thruster_power/fmu.py",
    "SwitchingHoming": "controllers/switching_homing/fmu.py",
    "FourierHoming": "controllers/fourier_homing/fmu.py",
    "TortugaPlant": "fmus/tortuga_plant/fmu.py",
    "TortugaAllocation": "fmus/tortuga_allocation/fmu.py",
    "TortugaSteering": "controllers/tortuga_steering/fmu.py",
    "TortugaVelocity": "controllers/tortuga_velocity/fmu.py",
    "MpcHoming": "controllers/mpc_homing/fmu.py",
}
# the packages an FMU bundles (only their .py and .csv files)
BUNDLED = ("seacosim", "fmus", "controllers")
BUNDLED_SEACOSIM = ("__init__.py", "jit.py", "fmi_slave.py")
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
_IMPORT = re.compile(r"^(\s*)(from|import)\s+(" + "|".join(BUNDLED) + r")(\.|\s)", re.MULTILINE)


def bundled_sources(root=ROOT):
    """{relative path: text} of everything an FMU bundles."""
    files = {f"seacosim/{name}": (root / "seacosim" / name) for name in BUNDLED_SEACOSIM}
    for package in ("fmus", "controllers"):
        for path in sorted((root / package).rglob("*")):
            if path.suffix in (".py", ".csv", ".npz") and "__pycache__" not in path.parts:
                files[str(path.relative_to(root))] = path
    return {rel: path.read_bytes() for rel, path in files.items()}


def build_hash(sources):
    digest = hashlib.sha256()
    for rel in sorted(sources):
        digest.update(rel.encode() + b"\0" + sources[rel] + b"\0")
    return digest.hexdigest()[:12]


def private(text, prefix):
    """Point the bundled packages' imports at their private copies under `prefix`."""
    return _IMPORT.sub(lambda m: f"{m.group(1)}{m.group(2)} {prefix}.{m.group(3)}{m.group(4)}", text)


def build_fmu(name, output=DEFAULT_OUTPUT, root=ROOT):
    """Build one FMU; returns its path."""
    from pythonfmu.builder import FmuBuilder

    sources = bundled_sources(root)
    digest = build_hash(sources)
    prefix = f"seacosim_{digest}"
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"build_{name}_") as tmp:
        tmp = Path(tmp)
        package = tmp / prefix
        for rel, data in sources.items():
            target = package / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(private(data.decode(), prefix).encode() if rel.endswith(".py") else data)
        (package / "__init__.py").write_text('"""Private copy of seacosim\'s component code for one FMU build."""\n')
        script = tmp / f"{name.lower()}_{digest}.py"
        script.write_text(private(sources[COMPONENTS[name]].decode(), prefix))
        sys.path.insert(0, str(tmp))
        try:
            fmu = FmuBuilder.build_FMU(
                script,
                dest=output,
                project_files=[package],
                needsExecutionTool=False,
                canGetAndSetFMUstate=True,
                canSerializeFMUstate=True,
            )
            slave_class = getattr(sys.modules[script.stem], name)
            _finish_model_description(fmu, slave_class, digest)
        finally:
            sys.path.remove(str(tmp))
            for module in [m for m in sys.modules if m == script.stem or m.startswith(prefix)]:
                del sys.modules[module]
    return fmu


def _finish_model_description(fmu, slave_class, digest):
    with zipfile.ZipFile(fmu) as archive:
        members = {info.filename: archive.read(info) for info in archive.infolist()}
    root = ET.fromstring(members["modelDescription.xml"])
    complete_model_description(root, slave_class.ports, digest)
    ET.indent(root)
    members["modelDescription.xml"] = b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for filename, data in members.items():
            archive.writestr(filename, data)


def complete_model_description(root, ports, digest):
    """Add what pythonfmu leaves out (see the module docstring) to a parsed modelDescription."""
    from seacosim import __version__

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


def pack_system(folder, fmu_dir=DEFAULT_OUTPUT, output=None):
    """A self-contained .ssp of a system folder: its SSD and .ssv files with the FMUs under
    resources/, for tools that take one archive (fmpy's simulate_ssp, OMSimulator, ...)."""
    folder = Path(folder)
    output = Path(output or ROOT / "build" / "systems" / f"{folder.name}.ssp")
    output.parent.mkdir(parents=True, exist_ok=True)
    ssd = (folder / "SystemStructure.ssd").read_text()
    sources = sorted(set(re.findall(r'source="([^"]+\.fmu)"', ssd)))
    with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as archive:
        for source in sources:
            fmu = Path(fmu_dir) / Path(source).name
            if not fmu.is_file():
                raise FileNotFoundError(f"{folder.name}: {fmu} is not built (make fmus)")
            ssd = ssd.replace(f'source="{source}"', f'source="resources/{fmu.name}"')
            archive.write(fmu, f"resources/{fmu.name}")
        archive.writestr("SystemStructure.ssd", ssd)
        for parameter_set in sorted(folder.glob("*.ssv")):
            archive.write(parameter_set, parameter_set.name)
    return output


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help=f"FMUs to build, of {', '.join(COMPONENTS)} (default: all)")
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT, help="folder for the .fmu files")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.names) - set(COMPONENTS))
    if unknown:
        parser.error(f"unknown FMU {', '.join(unknown)}; known: {', '.join(COMPONENTS)}")
    for name in args.names or COMPONENTS:
        print(build_fmu(name, args.output))
    if not args.names:
        for folder in sorted((ROOT / "orchestration" / "systems").iterdir()):
            print(pack_system(folder, args.output))


if __name__ == "__main__":
    main()
