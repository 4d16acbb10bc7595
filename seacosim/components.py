"""The project's FMUs, found by scanning the component folders (`fmus/*/`, `controllers/*/`):
a folder is a component when its `__init__.py` declares one,

    COMPONENT = FmuComponent("FourierHoming", __name__, data=("table_b8.csv",))

next to its `fmu.py` (the slave class of that name), its README.md with the ports table and,
optionally, its reference result (`reference.py`, `<Name>_ref.csv`). The build, the CLI, the
reference results, the ports tables and the tests read `COMPONENTS`; adding a component is
adding a folder."""

import importlib
import pkgutil
from typing import NamedTuple

# the packages whose sub-packages are component folders, in the order the registry lists them
GROUPS = ("seacosim.fmus", "seacosim.controllers")


class FmuComponent(NamedTuple):
    name: str  # the FMU's model name and the slave class in the folder's fmu.py
    package: str  # the folder's package (its __name__), e.g. "seacosim.controllers.fourier_homing"
    data: tuple = ()  # files in the folder that the component reads at run time
    requires: tuple = ("numpy",)  # import names the host's Python must provide (or a self-contained FMU carries)
    compiled: str = ""  # a module of the folder whose ahead_of_time_exports() the FMU carries compiled (ahead_of_time.py)

    @property
    def module(self):
        """The wrapper class's module relative to the seacosim package (one for both FMI versions)."""
        return f"{self.package.partition('.')[2]}.fmu"


def _scan():
    found = {}
    for group in GROUPS:
        for info in sorted(pkgutil.iter_modules(importlib.import_module(group).__path__), key=lambda i: i.name):
            if not info.ispkg:
                continue
            component = getattr(importlib.import_module(f"{group}.{info.name}"), "COMPONENT", None)
            if component is None:
                continue
            if component.name in found:
                raise ValueError(f"two component folders declare {component.name}: "
                                 f"{found[component.name].package} and {component.package}")
            found[component.name] = component
    return found


def __getattr__(name):
    # scanned on first use, not at import: the folders' __init__ import FmuComponent from here
    if name == "COMPONENTS":
        globals()["COMPONENTS"] = _scan()
        return globals()["COMPONENTS"]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
