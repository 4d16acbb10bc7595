"""The interpreter and packages a self-contained FMU carries (`seacosim build --self-contained`),
so that it runs on a Linux x86-64 machine with no Python at all.

The build runs the FMU's slave in an isolated interpreter without site, as the FMU's binary
starts its own (`runtime_trace.py`), and carries, under resources/runtime/:
- lib/libpython3.X.so.1.0: the build's libpython, stripped of its symbols for debuggers;
- lib/python3.X/: the standard-library modules the interpreter's start and the slave imported
  (and the whole encodings package, since which codec a start needs depends on the host's
  locale), compiled to sourceless .pyc (nothing is compiled or written at run time, so a
  read-only folder is fine), and the lib-dynload extension modules among them;
- lib/python3.X/site-packages/: the same for numpy, scipy, nlopt, pythonfmu, ..., with each
  package's bundled shared libraries (numpy.libs/, ...) and its licence files;
- RUNTIME.json: the Python version and ABI, the folders for sys.path, the modules to import at
  the first instantiation (`fmu_runtime.py`) and the packages' versions.

Nothing is shared between FMUs: each carries its own copy. `system_needs` says what the host
must still have (glibc and the system libraries the carried binaries link to).
"""

import importlib.metadata
import importlib.util
import json
import marshal
import re
import shutil
import site
import subprocess
import sys
import sysconfig
import tempfile
from functools import lru_cache
from pathlib import Path

from seacosim.fmu_runtime import DESCRIPTION, RUNTIME

VERSION_DIR = f"lib/python{sys.version_info.major}.{sys.version_info.minor}"
SITE_DIR = f"{VERSION_DIR}/site-packages"
WHOLE = ("encodings",)  # standard-library packages carried whole
LICENCE = re.compile(r"(LICEN[CS]E|COPYING|NOTICE|AUTHORS)", re.IGNORECASE)


def _site_folders():
    return [Path(folder) for folder in site.getsitepackages()]


def _roots():
    """(folder of this interpreter, folder in the runtime) for every place a carried file comes
    from, the innermost first (lib-dynload lies in the standard library's folder)."""
    return [(folder, SITE_DIR) for folder in _site_folders()] + [
        (Path(sysconfig.get_config_var("DESTSHARED")), f"{VERSION_DIR}/lib-dynload"),
        (Path(sysconfig.get_paths()["stdlib"]), VERSION_DIR)]


def _place(path):
    """Where the file `path` of this interpreter goes in the runtime, or None (not carried)."""
    path = Path(path)
    for root, target in _roots():
        if path.is_relative_to(root):
            return f"{target}/{path.relative_to(root).as_posix()}"
    return None


def trace(resources, module, class_name, fmi):
    """What the slave `module:class_name` in the folder `resources` imports and opens when run."""
    script = Path(__file__).with_name("runtime_trace.py")
    done = subprocess.run([sys.executable, "-I", "-S", str(script), str(resources), module, class_name, str(fmi),
                           *map(str, _site_folders())], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"running {class_name}'s slave to see what it imports failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


@lru_cache(maxsize=None)
def _pyc(source, display):
    """The sourceless, unchecked-hash .pyc of `source` (PEP 552), its tracebacks naming `display`."""
    data = Path(source).read_bytes()
    code = compile(data, display, "exec", dont_inherit=True)
    return (importlib.util.MAGIC_NUMBER + (1).to_bytes(4, "little") + importlib.util.source_hash(data)
            + marshal.dumps(code))


@lru_cache(maxsize=None)
def _binary(path, strip):
    """The bytes of a shared library, stripped of its debugging symbols where `strip` and the tool are there."""
    tool = shutil.which("strip") if strip else None
    if tool:
        with tempfile.TemporaryDirectory() as tmp:
            target = Path(tmp) / Path(path).name
            if subprocess.run([tool, "--strip-unneeded", "-o", str(target), str(path)], capture_output=True).returncode == 0:
                return target.read_bytes()
    return Path(path).read_bytes()


def _carry(files, path):
    """Put this interpreter's file `path` into `files` at its runtime place ({place: bytes})."""
    place, path = _place(path), Path(path)
    if place is None or path.suffix == ".pyc" or "__pycache__" in path.parts:
        return
    if path.suffix == ".py":
        if place + "c" not in files:
            files[place + "c"] = _pyc(path, place.partition("site-packages/")[2]
                                      or place.partition(f"{VERSION_DIR}/")[2])
    elif place not in files:
        # the interpreter's own binaries carry debugging symbols (pyenv: 23 MB of libpython); wheels' do not
        files[place] = _binary(path, not place.startswith(SITE_DIR))


def _packages(files):
    """{distribution: version} of the site-packages carried, and their licence files added to `files`."""
    tops = {place[len(SITE_DIR) + 1:].split("/")[0].split(".")[0] for place in files if place.startswith(SITE_DIR)}
    names = importlib.metadata.packages_distributions()
    versions = {}
    for top in sorted(tops):
        for name in names.get(top, ()):
            dist = importlib.metadata.distribution(name)
            versions[dist.metadata["Name"]] = dist.version
            for entry in dist.files or ():
                if LICENCE.search(entry.name) and ".dist-info" in str(entry):
                    _carry(files, entry.locate())
    return versions


def runtime_files(traced):
    """{path under resources/runtime: bytes} of a self-contained FMU whose slave ran as `traced`."""
    files = {}
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    files[f"lib/{libpython.name}"] = _binary(libpython, True)
    for path in traced["startup"]:
        _carry(files, path)
    stdlib = Path(sysconfig.get_paths()["stdlib"])
    for package in WHOLE:
        for path in sorted((stdlib / package).rglob("*.py")):
            _carry(files, path)
    for _, path in traced["modules"]:
        if path:
            _carry(files, path)
    for path in traced["opened"]:
        if Path(path).is_file():
            _carry(files, path)
    tops = {place[len(SITE_DIR) + 1:].split("/")[0] for place in files if place.startswith(SITE_DIR)}
    for top in sorted(tops):  # the shared libraries wheels bundle (numpy.libs/, ...)
        for folder in _site_folders():
            for library in sorted((folder / f"{top}.libs").glob("*")):
                _carry(files, library)
    versions = _packages(files)
    carried = [name for name, path in traced["modules"] if path and _place(path)]
    files[DESCRIPTION] = json.dumps({
        "python": sys.version.split()[0], "cache_tag": sys.implementation.cache_tag,
        "libpython": f"lib/{libpython.name}", "path": [VERSION_DIR, f"{VERSION_DIR}/lib-dynload", SITE_DIR],
        "modules": carried, "packages": versions}, indent=1).encode()
    return files


def _needed(data):
    """The DT_NEEDED names of an ELF64 little-endian shared library (empty for anything else)."""
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        return []
    shoff, shentsize, shnum = (int.from_bytes(data[40:48], "little"), int.from_bytes(data[58:60], "little"),
                               int.from_bytes(data[60:62], "little"))
    sections = [data[shoff + k * shentsize: shoff + (k + 1) * shentsize] for k in range(shnum)]
    for header in sections:
        if int.from_bytes(header[4:8], "little") != 6:  # SHT_DYNAMIC
            continue
        offset, size = int.from_bytes(header[24:32], "little"), int.from_bytes(header[32:40], "little")
        strings = sections[int.from_bytes(header[40:44], "little")]
        str_offset = int.from_bytes(strings[24:32], "little")
        names = []
        for k in range(offset, offset + size, 16):
            tag, value = int.from_bytes(data[k:k + 8], "little"), int.from_bytes(data[k + 8:k + 16], "little")
            if tag == 1:  # DT_NEEDED
                start = str_offset + value
                names.append(data[start:data.index(b"\0", start)].decode())
        return names
    return []


def system_needs(files):
    """(newest GLIBC symbol version, sorted system libraries) that the carried binaries need of the host."""
    carried = {Path(place).name for place in files}
    needed, glibc = set(), (0, 0)
    for place, data in files.items():
        if ".so" in Path(place).name:
            needed.update(name for name in _needed(data) if name not in carried)
            for major, minor in re.findall(rb"GLIBC_(\d+)\.(\d+)", data):
                glibc = max(glibc, (int(major), int(minor)))
    return f"{glibc[0]}.{glibc[1]}", sorted(needed)


__all__ = ["RUNTIME", "runtime_files", "system_needs", "trace"]
