"""Co-simulation runs as the command line asks for them: a system (shipped name, folder or .ssp),
overrides, an algorithm, a result CSV."""

from pathlib import Path

from .master import GAUSS_SEIDEL, run
from .shipped import resolve_system
from .system import apply_overrides, open_system

DEFAULT_FMUS = Path("build") / "fmus"  # where `seacosim build` writes, in the working directory


def run_system(system_path, sets=(), algorithm=GAUSS_SEIDEL, stop_time=None, output=None, step_size=None,
               fmu_dir=DEFAULT_FMUS):
    """Check and run a system; returns (system, columns, rows). An archive's extraction folder is
    removed before this returns, whether the run succeeded or not."""
    with open_system(resolve_system(system_path), fmu_dir) as system:
        apply_overrides(system, sets)
        for warning in system.warnings:
            print(f"warning: {warning}")
        if output:
            Path(output).parent.mkdir(parents=True, exist_ok=True)
        columns, rows = run(system, algorithm, stop_time=stop_time, step_size=step_size, output=output)
    return system, columns, rows
