"""Co-simulation runs as the command line asks for them: a system, overrides, an algorithm,
and what comes out (CSV, plot, metrics)."""

from pathlib import Path

from orchestration.master import GAUSS_SEIDEL, run
from orchestration.results import homing_metrics, plot_run
from orchestration.system import SystemFileError, apply_overrides, load_system

ROOT = Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "build" / "fmus"
SYSTEMS = {path.name: path for path in sorted((Path(__file__).parent / "systems").iterdir()) if path.is_dir()}


def built_fmus():
    return sorted(FMU_DIR.glob("*.fmu"))


def resolve_system(name_or_path):
    path = Path(name_or_path)
    if not path.exists() and name_or_path in SYSTEMS:
        return SYSTEMS[name_or_path]
    return path


def run_system(system_path, sets=(), algorithm=GAUSS_SEIDEL, stop_time=None, output=None, plot=None, R_f=5.0,
               step_size=None):
    """Check, run and evaluate a system; returns the homing metrics (or the final time)."""
    system = load_system(resolve_system(system_path))
    apply_overrides(system, sets)
    for warning in system.warnings:
        print(f"warning: {warning}")
    for path in (output, plot):
        if path:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
    columns, rows = run(system, algorithm, stop_time=stop_time, step_size=step_size, output=output)
    if plot:
        if not any(c.model.modelName == "MedusaPlant" for c in system.components.values()):
            raise SystemFileError(f"--plot needs a MedusaPlant component in {system.name}")
        plot_run(columns, rows, system, plot, R_f)
    return homing_metrics(columns, rows, system, R_f) or {"stop_time": rows[-1][0]}
