"""Build the project's co-simulation FMUs, FMI 2.0 with pythonfmu and FMI 3.0 with pythonfmu3,
from the same wrapper class and port table, and the shipped systems as self-contained .ssp
archives.

What the build adds to pythonfmu's and pythonfmu3's output:
- each FMU carries only its own code: the modules its slave imports (followed through the
  seacosim package, with the binding of its FMI version) and its data files, under a package
  name of its own (seacosim_<name>_<hash of those files>), so FMUs cannot shadow or break each
  other in one host process, however the host manages their folders;
- its Linux binary is the project's own library (`native/fmi2_python.c`, `native/fmi3_python.c`)
  instead of the export library: every resource path form, NULL instead of a crash for a missing
  bundle or a wrong GUID, Error never Fatal, no leak per instance, libpython found without
  LD_PRELOAD (resources/loader.txt records the slave, the GUID and the interpreter);
- resources/requirements.txt lists the Python packages the host needs;
- the modelDescription additions of `model_description.py`; an FMI 3.0 FMU also gets its
  terminals (terminalsAndIcons/terminalsAndIcons.xml, `terminals.py`).

The FMI 3.0 builds go beside the FMI 2.0 ones (`fmu_folders.py`: build/fmus3 for build/fmus).

Usage: seacosim build [--fmi 2|3|both] [--output build/fmus] [NAME ...]
"""

import argparse
import ast
import hashlib
import importlib.util
import re
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from .components import COMPONENTS
from .fmu_folders import archive_member, built_fmu, fmi_version, output_folder
from .model_description import complete_model_description
from .terminals import terminals_xml

DEFAULT_OUTPUT = Path("build") / "fmus"
SYSTEMS_OUTPUT = Path("build") / "systems"
VERSIONS = (2, 3)
# per FMI version: the builder's package, and where the Linux binary goes in the FMU
PYTHONFMU = {2: "pythonfmu", 3: "pythonfmu3"}
PLATFORM = {2: "linux64", 3: "x86_64-linux"}

# the slave class is the component's class with its FMI version's binding (fmi_slave.py); the
# builders find it by its base class (pythonfmu3 by the text "class Name(... Fmi3Slave ...):")
SLAVE_SCRIPT = '''"""{name} FMU (FMI {fmi}.0): seacosim's {module}, bundled as the package {package}."""

import importlib.util as _util

_missing = [_name for _name in {requires!r} if _util.find_spec(_name) is None]
if _missing:
    raise ImportError("{name} needs the Python packages {requires_text} in the host's Python; missing: "
                      + ", ".join(_missing))

from {package}.{module} import {name} as _Component  # noqa: E402
from {package}.fmi{fmi}_slave import Fmi{fmi}Slave  # noqa: E402


class {name}(_Component, Fmi{fmi}Slave):
    """{name} as an FMI {fmi}.0 co-simulation slave."""
'''


def _spec(name):
    """The import spec of a seacosim module or package, or None for an attribute (`from .m import f`)."""
    parent = name.rpartition(".")[0]
    if parent:
        parent_spec = _spec(parent)
        if parent_spec is None or parent_spec.submodule_search_locations is None:
            return None
    return importlib.util.find_spec(name)


def _imported(name, spec):
    """Names of the seacosim modules (or attributes) that module `name` imports."""
    package = name if spec.submodule_search_locations is not None else name.rpartition(".")[0]
    tree = ast.parse(Path(spec.origin).read_text(), spec.origin)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = importlib.util.resolve_name("." * node.level + (node.module or ""), package) if node.level \
                else node.module
            if base == "seacosim" or base.startswith("seacosim."):
                yield base
                yield from (f"{base}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names if alias.name.startswith("seacosim."))


def bundle_files(name, fmi=2):
    """{path inside the bundle: bytes} of FMU `name` for FMI version `fmi`: the closure of the
    imports of its slave module and its binding within seacosim, every package __init__ on the
    way, and its data files."""
    component = COMPONENTS[name]
    todo, seen, files = [f"seacosim.{component.module}", f"seacosim.fmi{fmi}_slave"], set(), {}
    while todo:
        module = todo.pop()
        if module in seen:
            continue
        seen.add(module)
        spec = _spec(module)
        if spec is None:
            continue
        parts = module.split(".")[1:]
        is_package = spec.submodule_search_locations is not None
        files["/".join(parts + ["__init__.py"] if is_package else parts[:-1] + [parts[-1] + ".py"])] = \
            Path(spec.origin).read_bytes()
        todo.extend(".".join(["seacosim", *parts[:k]]) for k in range(len(parts)))  # the packages above
        todo.extend(_imported(module, spec))
    folder = Path(importlib.util.find_spec(f"seacosim.{component.module}").origin).parent
    prefix = "/".join(component.module.split(".")[:-1])
    for data in component.data:
        files[f"{prefix}/{data}"] = (folder / data).read_bytes()
    return files


def bundle_hash(name, files, fmi=2):
    builder = importlib.import_module(PYTHONFMU[fmi])
    digest = hashlib.sha256(f"{name}\0{fmi}\0{builder.__version__}\0".encode() + SLAVE_SCRIPT.encode()
                            + native_binary(fmi).read_bytes())
    for rel in sorted(files):
        digest.update(rel.encode() + b"\0" + files[rel] + b"\0")
    return digest.hexdigest()[:12]


def native_binary(fmi=2):
    """The compiled FMI library of version `fmi` (built with the package: pyproject's ext-modules)."""
    spec = importlib.util.find_spec(f"seacosim._fmi{fmi}_python")
    if spec is None or not spec.origin:
        raise RuntimeError("seacosim's FMI library is not built; reinstall seacosim (pip install .)")
    return Path(spec.origin)


def _libpython():
    """The shared libpython of this interpreter, which a C host loads; '' for a static build."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return ""
    return str(Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME"))


def build_fmu(name, output=DEFAULT_OUTPUT, fmi=2):
    """Build one FMU of FMI version `fmi` into `output` (the FMI 2.0 folder: an FMI 3.0 FMU goes
    to `fmu_folders.fmi3_folder(output)`); returns its path."""
    FmuBuilder = importlib.import_module(f"{PYTHONFMU[fmi]}.builder").FmuBuilder

    component = COMPONENTS[name]
    files = bundle_files(name, fmi)
    digest = bundle_hash(name, files, fmi)
    package = f"seacosim_{name.lower()}_{digest}"
    output = output_folder(output, fmi)
    output.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"build_{name}_") as tmp:
        tmp = Path(tmp)
        for rel, data in files.items():
            target = tmp / package / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        script = tmp / f"{name.lower()}_{digest}.py"
        script.write_text(SLAVE_SCRIPT.format(name=name, module=component.module, package=package, fmi=fmi,
                                              requires=component.requires,
                                              requires_text=", ".join(component.requires)))
        sys.path.insert(0, str(tmp))
        try:
            # the state options are spelled FMUstate in pythonfmu, FMUState in pythonfmu3
            state = "FMUstate" if fmi == 2 else "FMUState"
            fmu = FmuBuilder.build_FMU(script, dest=output, project_files=[tmp / package], needsExecutionTool=False,
                                       **{f"canGetAndSet{state}": True, f"canSerialize{state}": True})
            slave_class = getattr(importlib.import_module(script.stem), name)
            _finish(fmu, slave_class, digest, component, script.stem, fmi)
        finally:
            sys.path.remove(str(tmp))
            for module in [m for m in sys.modules if m == script.stem or m.startswith(package)]:
                del sys.modules[module]
    return fmu


def _finish(fmu, slave_class, digest, component, slave_module, fmi):
    """Complete the modelDescription, replace the builder's Linux binary by the project's, and
    write resources/loader.txt, resources/requirements.txt and (FMI 3.0) the terminals."""
    with zipfile.ZipFile(fmu) as archive:
        members = {info.filename: archive.read(info) for info in archive.infolist()}
    root = ET.fromstring(members["modelDescription.xml"])
    complete_model_description(root, slave_class.ports, digest, fmi)
    ET.indent(root)
    members["modelDescription.xml"] = b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")
    identifier = root.find("CoSimulation").get("modelIdentifier")
    members[f"binaries/{PLATFORM[fmi]}/{identifier}.so"] = native_binary(fmi).read_bytes()
    token = root.get("guid" if fmi == 2 else "instantiationToken")
    members["resources/loader.txt"] = (f"slave={slave_module}:{slave_class.__name__}\nguid={token}\n"
                                       f"python={sys.executable}\nlibpython={_libpython()}\n").encode()
    terminals = terminals_xml(slave_class) if fmi == 3 else None
    if terminals:  # pythonfmu3's own option packs the wrong file (0.3.4), so it is written here
        members["terminalsAndIcons/terminalsAndIcons.xml"] = terminals
    requirements = [*component.requires, *(f"{name}  # optional" for name in component.optional)]
    members["resources/requirements.txt"] = ("\n".join(requirements) + "\n").encode()
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for filename, data in members.items():
            info = zipfile.ZipInfo(filename, date_time=(2024, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            if filename.endswith(".so"):
                info.external_attr = 0o755 << 16
            archive.writestr(info, data)


def system_sources(folder):
    """The FMU sources a system folder's SSD names."""
    return sorted(set(re.findall(r'source="([^"]+\.fmu)"', (Path(folder) / "SystemStructure.ssd").read_text())))


def pack_system(folder, fmu_dir=DEFAULT_OUTPUT, output=None):
    """A self-contained .ssp of a system folder: its SSD and .ssv files with the FMUs under
    resources/ (FMI 3.0 ones under resources/fmi3/), for tools that take one archive (libcosim,
    fmpy's simulate_ssp, OMSimulator, ...)."""
    folder = Path(folder)
    output = Path(output or SYSTEMS_OUTPUT / f"{folder.name}.ssp")
    output.parent.mkdir(parents=True, exist_ok=True)
    ssd = (folder / "SystemStructure.ssd").read_text()
    with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as archive:
        for source in system_sources(folder):
            fmu = built_fmu(source, fmu_dir)
            if not fmu.is_file():
                raise FileNotFoundError(f"{folder.name}: {fmu} is not built (seacosim build)")
            member = archive_member(source)
            ssd = ssd.replace(f'source="{source}"', f'source="{member}"')
            archive.write(fmu, member)
        archive.writestr("SystemStructure.ssd", ssd)
        for parameter_set in sorted(folder.glob("*.ssv")):
            archive.write(parameter_set, parameter_set.name)
    return output


def main(argv=None):
    from .orchestration.shipped import SYSTEMS

    parser = argparse.ArgumentParser(prog="seacosim build", description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help=f"FMUs to build, of {', '.join(COMPONENTS)} (default: all)")
    parser.add_argument("--fmi", choices=("2", "3", "both"), default="both",
                        help="FMI version of the builds (default both; FMI 3.0 into the --output folder's name + 3)")
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT, help="folder for the FMI 2.0 .fmu files")
    parser.add_argument("--systems", type=Path, default=SYSTEMS_OUTPUT, help="folder for the packed .ssp systems")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.names) - set(COMPONENTS))
    if unknown:
        parser.error(f"unknown FMU {', '.join(unknown)}; known: {', '.join(COMPONENTS)}")
    versions = VERSIONS if args.fmi == "both" else (int(args.fmi),)
    for fmi in versions:
        for name in args.names or COMPONENTS:
            print(build_fmu(name, args.output, fmi))
    if not args.names:  # every system whose FMUs were all built now
        for name, folder in SYSTEMS.items():
            if {fmi_version(source) for source in system_sources(folder)} <= set(versions):
                print(pack_system(folder, args.output, args.systems / f"{name}.ssp"))
