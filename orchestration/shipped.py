"""The systems shipped with the package (`systems/<name>/`, package data), by name.

Their components' sources are `resources/<Name>.fmu`, as inside a packed .ssp; run from the
folder, the master finds the FMUs in an FMU folder instead (`seacosim build`'s output). The
systems of `TWINS` are shipped in FMI 3.0 too, as `<name>_fmi3`: generated from the FMI 2.0
folder (every source under resources/fmi3/, the same parameter sets), not kept as a copy."""

import atexit
import difflib
import functools
import re
import shutil
import tempfile
from pathlib import Path

from seacosim.fmu_folders import FMI3_SOURCES
from seacosim.orchestration.system import SystemFileError

FOLDER = Path(__file__).parent / "systems"
TWINS = ("medusa_fourier", "tortuga_steered")
TWIN_SUFFIX = "_fmi3"


def fmi3_twin(folder, target):
    """Write into `target` the FMI 3.0 twin of the system folder `folder`; returns `target`."""
    folder, target = Path(folder), Path(target)
    ssd = (folder / "SystemStructure.ssd").read_text()
    ssd = re.sub(r'source="resources/([^"/]+\.fmu)"', rf'source="resources/{FMI3_SOURCES}/\1"', ssd)
    ssd = re.sub(r'(<ssd:SystemStructureDescription\b[^>]*\bname=")([^"]*)"', rf'\g<1>\g<2>{TWIN_SUFFIX}"', ssd, count=1)
    ssd = re.sub(r'(<ssd:System\b[^>]*\bdescription="[^"]*)"', r'\1 (FMI 3.0 FMUs)"', ssd, count=1)
    target.mkdir(parents=True, exist_ok=True)
    (target / "SystemStructure.ssd").write_text(ssd)
    for parameter_set in folder.glob("*.ssv"):
        shutil.copy(parameter_set, target)
    return target


@functools.cache
def shipped():
    """{name: folder} of every shipped system, the FMI 3.0 twins written once per process."""
    systems = {path.name: path for path in sorted(FOLDER.iterdir()) if path.is_dir()}
    twins = Path(tempfile.mkdtemp(prefix="seacosim_twins_"))  # the package folder may be read-only
    atexit.register(shutil.rmtree, twins, ignore_errors=True)
    for name in TWINS:
        systems[name + TWIN_SUFFIX] = fmi3_twin(systems[name], twins / (name + TWIN_SUFFIX))
    return dict(sorted(systems.items()))


def __getattr__(name):
    if name == "SYSTEMS":  # generated on first use, not at import
        return shipped()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def resolve_system(name_or_path):
    """A shipped system's folder for its name; any other argument as a path. SystemFileError
    for a name that is neither, naming the shipped systems and the nearest of them."""
    path = Path(name_or_path)
    if path.exists():
        return path
    if str(name_or_path) in shipped():
        return shipped()[str(name_or_path)]
    near = difflib.get_close_matches(str(name_or_path), shipped(), n=1)
    raise SystemFileError(f"system file not found: {name_or_path}" + (f" (did you mean {near[0]}?)" if near else "")
                          + f"; the shipped systems are {', '.join(shipped())}")
