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
- resources/requirements.txt says what the host needs (the Python packages, or for a
  self-contained build the system libraries); documentation/index.html the ports, parameters,
  equations and requirements (`component_docs.py`); resources/MANIFEST the CRC-32 of every file of
  resources/, which the binary checks before loading any;
- the kernels a component runs compiled, compiled ahead of time for one x86-64 level
  (`ahead_of_time.py`), so that no host waits for numba;
- with --self-contained, the interpreter and packages the slave needs (`runtime_bundle.py`).
- the modelDescription additions of `model_description.py`; an FMI 3.0 FMU also gets its
  terminals (terminalsAndIcons/terminalsAndIcons.xml, `terminals.py`).

The FMI 3.0 builds go beside the FMI 2.0 ones (`fmu_folders.py`: build/fmus3 for build/fmus).

Usage: seacosim build [--fmi 2|3|both] [--self-contained] [--cpu LEVEL] [--output build/fmus] [NAME ...]
"""

import argparse
import ast
import hashlib
import importlib.util
import json
import os
import re
import sys
import sysconfig
import tempfile
import zipfile
import zlib
from pathlib import Path
from xml.etree import ElementTree as ET

from seacosim import ahead_of_time, reference_results, runtime_bundle
from seacosim.components import COMPONENTS
from seacosim.fmu_folders import archive_member, built_fmu, fmi_version, output_folder

DEFAULT_OUTPUT = Path("build") / "fmus"
SYSTEMS_OUTPUT = Path("build") / "systems"
VERSIONS = (2, 3)
COMPILED_CACHE = ".compiled"  # in the FMI 2.0 output folder: the compiled kernels of earlier builds
# or this folder instead, shared by builds into any output folder (a test suite's, a CI's)
COMPILED_CACHE_ENV = "SEACOSIM_COMPILED_CACHE"
# per FMI version: the builder's package, and where the Linux binary goes in the FMU
PYTHONFMU = {2: "pythonfmu", 3: "pythonfmu3"}
PLATFORM = {2: "linux64", 3: "x86_64-linux"}

# the slave class is the component's class with its FMI version's binding (fmi_slave.py); the
# builders find it by its base class (pythonfmu3 by the text "class Name(... Fmi3Slave ...):")
SLAVE_SCRIPT = '''"""{name} FMU (FMI {fmi}.0): seacosim's {module}, bundled as the package {package}."""

import sys as _sys
import threading as _threading

# one FMU's first import at a time in the process: two threads importing numpy at once (two
# FMUs' first instances) can each meet the other's half-initialised modules
with _sys.__dict__.setdefault("_seacosim_fmu_import_lock", _threading.RLock()):
    from {package} import fmu_runtime as _runtime

    _runtime.prepare(__file__.rpartition("/")[0], "{name}", {requires!r})

    from {package}.{module} import {name} as _Component
    from {package}.fmi{fmi}_slave import Fmi{fmi}Slave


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
    todo, seen, files = [f"seacosim.{component.module}", f"seacosim.fmi{fmi}_slave", "seacosim.fmu_runtime"], set(), {}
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


def rebased(source, package):
    """Python source with its imports of seacosim (`from seacosim.x import y`) made imports of
    the bundle package `package`: the project's modules import absolutely, the bundle renames them."""
    lines = source.decode().splitlines(keepends=True)
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and not node.level and node.module.partition(".")[0] == "seacosim":
            line = lines[node.lineno - 1]
            lines[node.lineno - 1] = line[:node.col_offset] + re.sub(r"^from\s+seacosim\b", f"from {package}",
                                                                     line[node.col_offset:])
        elif isinstance(node, ast.Import) and any(alias.name.partition(".")[0] == "seacosim" for alias in node.names):
            raise ValueError(f"`import {node.names[0].name}` (line {node.lineno}): bundled modules import with `from`")
    return "".join(lines).encode()


def bundle_hash(name, files, fmi=2):
    """The build's name: a digest of what goes into the bundle (a compiled kernel by its
    description, which names its sources, not by its bytes)."""
    builder = importlib.import_module(PYTHONFMU[fmi])
    digest = hashlib.sha256(f"{name}\0{fmi}\0{builder.__version__}\0".encode() + SLAVE_SCRIPT.encode()
                            + native_binary(fmi).read_bytes())
    for rel in sorted(files):
        if not rel.endswith(sysconfig.get_config_var("EXT_SUFFIX")):
            digest.update(rel.encode() + b"\0" + files[rel] + b"\0")
    return digest.hexdigest()[:12]


def compiled_files(name, *, level=ahead_of_time.DEFAULT_LEVEL, cache=None):
    """{path in the bundle: bytes} of the kernels FMU `name` carries compiled for `level`
    (compiled once into the folder `cache`)."""
    component = COMPONENTS[name]
    if not component.compiled:
        return {}
    module = importlib.import_module(f"{component.package}.{component.compiled}")
    exports, what, slowdown, sources = module.ahead_of_time_exports()
    # by content, in no order of paths: a checkout and an installed package lay the files out differently
    digest = hashlib.sha256(b"".join(sorted(hashlib.sha256(Path(source).read_bytes()).digest()
                                            for source in sources))).hexdigest()
    built = ahead_of_time.compile_kernel(module.AHEAD_OF_TIME, exports=exports, what=what, numpy_slowdown=slowdown,
                                         digest=digest, level=level, cache=cache)
    return {f"{ahead_of_time.FOLDER}/{file}": data for file, data in built.items()}


def native_binary(fmi=2):
    """The compiled FMI library of version `fmi` (built with the package: setup.py's ext_modules)."""
    spec = importlib.util.find_spec(f"seacosim._fmi{fmi}_python")
    if spec is None or not spec.origin:
        raise RuntimeError("seacosim's FMI library is not built; reinstall seacosim (pip install .)")
    return Path(spec.origin)


def _libpython():
    """The shared libpython of this interpreter, which a C host loads; '' for a static build."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return ""
    return str(Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME"))


def build_fmu(name, *, output=DEFAULT_OUTPUT, fmi=2, self_contained=False, level=ahead_of_time.DEFAULT_LEVEL):
    """Build one FMU of FMI version `fmi` into `output` (the FMI 2.0 folder: an FMI 3.0 FMU goes
    to `fmu_folders.fmi3_folder(output)`); returns its path. `self_contained`: the FMU carries
    its interpreter and packages (`runtime_bundle.py`); `level`: the x86-64 level of its
    compiled kernels."""
    FmuBuilder = importlib.import_module(f"{PYTHONFMU[fmi]}.builder").FmuBuilder

    component = COMPONENTS[name]
    cache = Path(os.environ.get(COMPILED_CACHE_ENV) or Path(output) / COMPILED_CACHE)
    files = {**bundle_files(name, fmi), **compiled_files(name, level=level, cache=cache)}
    digest = bundle_hash(name, files, fmi)
    package = f"seacosim_{name.lower()}_{digest}"
    output = output_folder(output, fmi)
    output.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"build_{name}_") as tmp:
        tmp = Path(tmp)
        for rel, data in files.items():
            target = tmp / package / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(rebased(data, package) if rel.endswith(".py") else data)
        script = tmp / f"{name.lower()}_{digest}.py"
        script.write_text(SLAVE_SCRIPT.format(name=name, module=component.module, package=package, fmi=fmi,
                                              requires=component.requires))
        # what the slave imports, seen before anything of this process could be imported beside it
        runtime = runtime_bundle.runtime_files(runtime_bundle.trace(tmp, script.stem, name, fmi)) \
            if self_contained else None
        sys.path.insert(0, str(tmp))
        try:
            # the state options are spelled FMUstate in pythonfmu, FMUState in pythonfmu3
            state = "FMUstate" if fmi == 2 else "FMUState"
            fmu = FmuBuilder.build_FMU(script, dest=output, project_files=[tmp / package], needsExecutionTool=False,
                                       **{f"canGetAndSet{state}": True, f"canSerialize{state}": True})
            slave_class = getattr(importlib.import_module(script.stem), name)
            _finish(fmu, slave_class, digest, component, script.stem, fmi, runtime)
        finally:
            sys.path.remove(str(tmp))
            for module in [m for m in sys.modules if m == script.stem or m.startswith(package)]:
                del sys.modules[module]
    return fmu


def _requirements(component, runtime):
    """resources/requirements.txt: what a host needs to run the FMU."""
    if runtime is None:
        return ("# Python packages the host's Python (3.11 or newer) must provide; a host without Python loads the\n"
                "# libpython recorded in loader.txt (or $SEACOSIM_LIBPYTHON)\n" + "\n".join(component.requires) + "\n")
    described = json.loads(runtime[runtime_bundle.DESCRIPTION])
    glibc, libraries = runtime_bundle.system_needs(runtime)
    packages = ", ".join(f"{name} {version}" for name, version in sorted(described["packages"].items()))
    return (f"# Self-contained: this FMU carries Python {described['python']} (libpython and the standard-library "
            f"modules its slave imports)\n# and the packages {packages}.\n"
            f"# A host needs Linux x86-64 with glibc {glibc} or newer and these system libraries:\n"
            + "".join(f"{library}\n" for library in libraries)
            + f"# A host that runs Python {sys.version_info.major}.{sys.version_info.minor} uses its own interpreter and "
            "packages, and takes from the FMU what it lacks;\n# another Python must provide "
            + ", ".join(component.requires) + " itself.\n")


def _finish(fmu, slave_class, digest, component, slave_module, fmi, runtime=None):
    """Complete the modelDescription, replace the builder's Linux binary by the project's, add
    the runtime (self-contained), and write resources/loader.txt, requirements.txt, MANIFEST,
    documentation/index.html and (FMI 3.0) the terminals."""
    # here, not at the top: the CLI reads this module's options at every start, and these import numpy
    from seacosim.model_description import complete_model_description
    from seacosim.connectors import terminals_xml
    from seacosim.component_docs import fmu_index_html

    with zipfile.ZipFile(fmu) as archive:
        members = {info.filename: archive.read(info) for info in archive.infolist()}
    root = ET.fromstring(members["modelDescription.xml"])
    complete_model_description(root, slave_class.ports, digest, fmi)
    ET.indent(root)
    members["modelDescription.xml"] = b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")
    identifier = root.find("CoSimulation").get("modelIdentifier")
    members[f"binaries/{PLATFORM[fmi]}/{identifier}.so"] = native_binary(fmi).read_bytes()
    token = root.get("guid" if fmi == 2 else "instantiationToken")
    if runtime is None:
        interpreter = f"python={sys.executable}\nlibpython={_libpython()}\n"
    else:  # the libpython under the FMU's own runtime folder
        libpython = json.loads(runtime[runtime_bundle.DESCRIPTION])["libpython"]
        interpreter = f"runtime={runtime_bundle.RUNTIME}\nlibpython={libpython}\n"
        members.update({f"resources/{runtime_bundle.RUNTIME}/{place}": data for place, data in runtime.items()})
    members["resources/loader.txt"] = f"slave={slave_module}:{slave_class.__name__}\nguid={token}\n{interpreter}".encode()
    terminals = terminals_xml(slave_class) if fmi == 3 else None
    if terminals:  # pythonfmu3's own option packs the wrong file (0.3.4), so it is written here
        members["terminalsAndIcons/terminalsAndIcons.xml"] = terminals
    requirements = _requirements(component, runtime)
    members["resources/requirements.txt"] = requirements.encode()
    members["documentation/index.html"] = fmu_index_html(component.name, fmi, requirements).encode()
    reference = reference_results.path(component.name)
    if reference.is_file():  # the file the page names
        members[f"documentation/{reference.name}"] = reference.read_bytes()
    members["resources/MANIFEST"] = "".join(
        f"{zlib.crc32(data):08x} {len(data)} {filename[len('resources/'):]}\n"
        for filename, data in sorted(members.items()) if filename.startswith("resources/")).encode()
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for filename, data in members.items():
            info = zipfile.ZipInfo(filename, date_time=(2024, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            if ".so" in filename.rpartition("/")[2]:
                info.external_attr = 0o755 << 16
            archive.writestr(info, data)


def system_sources(folder):
    """The FMU sources a system folder's SSD names."""
    return sorted(set(re.findall(r'source="([^"]+\.fmu)"', (Path(folder) / "SystemStructure.ssd").read_text())))


def pack_system(folder, *, fmu_dir=DEFAULT_OUTPUT, output=None):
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


def add_arguments(parser):
    """The options of `seacosim build` (this module's main and the CLI's subcommand)."""
    parser.add_argument("names", nargs="*", help=f"FMUs to build, of {', '.join(COMPONENTS)} (default: all, and the "
                                                 "systems as .ssp)")
    parser.add_argument("--fmi", choices=("2", "3", "both"), default="both",
                        help="FMI version of the builds (default both; FMI 3.0 into the --output folder's name + 3)")
    parser.add_argument("--self-contained", action="store_true",
                        help="each FMU carries its Python interpreter and packages (tens of MB), for hosts and "
                             "machines without this Python; default: the FMUs use the host's Python (kB)")
    parser.add_argument("--cpu", choices=sorted(ahead_of_time.LEVELS), default=ahead_of_time.DEFAULT_LEVEL,
                        help=f"x86-64 level of the compiled kernels FMUs carry (default {ahead_of_time.DEFAULT_LEVEL}: "
                             "AVX2 and FMA; a CPU without them runs the numpy path)")
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT,
                        help="folder for the FMI 2.0 .fmu files (default build/fmus)")
    parser.add_argument("--systems", type=Path, default=SYSTEMS_OUTPUT, help="folder for the packed .ssp systems")


def run(args, parser):
    """Build what `args` (add_arguments' options) ask for, printing each path."""
    from seacosim.orchestration.shipped import SYSTEMS

    unknown = sorted(set(args.names) - set(COMPONENTS))
    if unknown:
        parser.error(f"unknown FMU {', '.join(unknown)}; known: {', '.join(COMPONENTS)}")
    versions = VERSIONS if args.fmi == "both" else (int(args.fmi),)
    for fmi in versions:
        for name in args.names or COMPONENTS:
            print(build_fmu(name, output=args.output, fmi=fmi, self_contained=args.self_contained, level=args.cpu),
                  flush=True)
    if not args.names:  # every system whose FMUs were all built now
        for name, folder in SYSTEMS.items():
            if {fmi_version(source) for source in system_sources(folder)} <= set(versions):
                print(pack_system(folder, fmu_dir=args.output, output=args.systems / f"{name}.ssp"))


def main(argv=None):
    parser = argparse.ArgumentParser(prog="seacosim build", description=__doc__.splitlines()[0])
    add_arguments(parser)
    run(parser.parse_args(argv), parser)
