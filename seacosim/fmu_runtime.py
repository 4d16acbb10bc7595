"""What an FMU's slave script runs first, before any third-party import: the packages the FMU
carries made importable where the running Python can use them, a clear refusal where something
is missing, and a report of which interpreter and which packages the FMU took (logged by every
instance, `fmi_slave.CheckedSlave`).

A self-contained FMU (`seacosim build --self-contained`, `runtime_bundle.py`) carries
resources/runtime/: the build's libpython, the standard-library modules and the site-packages
its slave imported when the build ran it, and RUNTIME.json describing them. In a host without
Python the FMU's binary starts that interpreter with its home there; in a host that runs Python
(fmpy, libcosimpy) the host's interpreter is used, and the FMU's folders are appended to
sys.path when the host's Python is the same minor version, so what the host lacks (scipy, nlopt)
comes from the FMU and what it has stays the host's. Either way the modules the build saw
imported from the FMU's folders are imported now, once per process, so that a host deleting the
folder later (as fmpy's simulate_fmu does) takes nothing a later call needs.

Standard library only: this runs before numpy is importable.
"""

import importlib
import importlib.util
import json
import os
import sys

RUNTIME = "runtime"  # the folder under resources/
DESCRIPTION = "RUNTIME.json"

# (status, line) for every instance's log: the report of prepare(), then notes of modules that
# chose a slower path (ahead_of_time.load)
REPORT = []
_inside = []  # set by prepare(): this copy of the package runs inside an FMU


def inside_fmu():
    """Whether this copy of the package is an FMU's bundle (its slave script ran prepare())."""
    return bool(_inside)


def note(status, line):
    """Add a line to every instance's log (status "ok", "warning", ...)."""
    REPORT.append((status, line))


def _under(path, folder):
    return bool(path) and os.path.realpath(path).startswith(os.path.realpath(folder) + os.sep)


def _carried(runtime):
    try:
        with open(os.path.join(runtime, DESCRIPTION), encoding="utf-8") as f:
            return json.load(f)
    except FileNotFoundError:
        return None


def _use(runtime, carried):
    """Append the runtime's folders to sys.path and import the modules the build saw imported from them."""
    for folder in carried["path"]:
        if os.path.isabs(folder) or ".." in folder.split("/"):
            raise ImportError(f"{os.path.join(runtime, DESCRIPTION)} is damaged: {folder!r} is not a folder of the runtime")
        path = os.path.join(runtime, folder)
        if path not in sys.path:
            sys.path.append(path)
    own = {}
    for module in carried["modules"]:
        top = module.partition(".")[0]
        if top not in own:  # a package the host has itself stays the host's, with its own layout
            spec = importlib.util.find_spec(top)
            own[top] = spec is not None and _under(spec.origin, runtime)
        if own[top]:
            importlib.import_module(module)


def prepare(resources, name, requires):
    """Make the FMU's packages importable, or raise ImportError naming what is missing."""
    _inside.append(name)
    runtime = os.path.join(resources, RUNTIME)
    carried = _carried(runtime)
    mismatch = ""
    if carried is not None:
        if sys.implementation.cache_tag == carried["cache_tag"]:
            _use(runtime, carried)
        else:
            mismatch = (f"; the FMU carries them for Python {carried['python']} ({carried['cache_tag']}) only, and "
                        f"this host runs Python {sys.version.split()[0]}")
    missing = [module for module in requires if importlib.util.find_spec(module) is None]
    if missing:
        raise ImportError(f"{name} needs the Python packages {', '.join(requires)} in the host's Python; missing: "
                          f"{', '.join(missing)}{mismatch}")
    # a started runtime's home is its prefix (sys.executable follows the host's argv or PYTHONEXECUTABLE)
    own = os.path.isfile(os.path.join(sys.prefix, DESCRIPTION))
    interpreter = sys.prefix if own else sys.executable or sys.prefix
    packages = []
    for module in requires:
        imported = importlib.import_module(module)
        version = getattr(imported, "__version__", "")
        packages.append(f"{module} {version} from {_whose(os.path.dirname(imported.__file__), runtime)}")
    REPORT.insert(0, ("ok", f"{name}: Python {sys.version.split()[0]} from {_whose(interpreter, runtime)}; "
                            f"{', '.join(packages)}{mismatch}"))


def _whose(path, runtime):
    """Which runtime `path` belongs to: this FMU's, another seacosim FMU's, or the host's."""
    if _under(path, runtime) or os.path.realpath(path) == os.path.realpath(runtime):
        return "this FMU"
    folder = os.path.realpath(path)
    while folder != os.path.dirname(folder):
        if os.path.isfile(os.path.join(folder, DESCRIPTION)):
            return f"another FMU ({folder})"
        folder = os.path.dirname(folder)
    return f"the host ({path})"

__all__ = ["inside_fmu", "note", "prepare", "REPORT"]
