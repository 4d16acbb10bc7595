"""The systems shipped with the package (`systems/<name>/`, package data), by name.

Their components' sources are `resources/<Name>.fmu`, as inside a packed .ssp; run from the
folder, the master finds the FMUs in an FMU folder instead (`seacosim build`'s output)."""

from pathlib import Path

SYSTEMS = {path.name: path for path in sorted((Path(__file__).parent / "systems").iterdir()) if path.is_dir()}


def resolve_system(name_or_path):
    """A shipped system's folder for its name; any other argument as a path."""
    path = Path(name_or_path)
    if not path.exists() and str(name_or_path) in SYSTEMS:
        return SYSTEMS[str(name_or_path)]
    return path
