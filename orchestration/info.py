"""What `seacosim info` says of an FMU or a system: every variable with its causality, type,
unit, range and default as the modelDescription declares them (read by fmpy), the default
experiment and the platforms the FMU carries binaries for; for a system, each component's
FMU and variables with the value the system gives its parameters, its connections and its
experiment."""

import zipfile
from pathlib import Path

from fmpy import read_model_description

from seacosim.orchestration.shipped import resolve_system
from seacosim.orchestration.system import SystemFileError, open_system


def _number(value):
    """A modelDescription attribute as a number where it is one."""
    if value is None:
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return value
    return int(number) if number.is_integer() and "." not in str(value) and "e" not in str(value).lower() else number


def variable_info(v):
    declared = v.declaredType
    unit = v.unit or (declared.unit if declared is not None else None)
    return {"name": v.name, "causality": v.causality, "variability": v.variability, "type": v.type,
            "unit": unit or "", "min": _number(v.min if v.min is not None else getattr(declared, "min", None)),
            "max": _number(v.max if v.max is not None else getattr(declared, "max", None)),
            "start": _number(v.start), "description": v.description or ""}


def model_info(model):
    experiment = model.defaultExperiment
    return {"model": model.modelName, "fmi_version": model.fmiVersion, "description": model.description or "",
            "generation_tool": model.generationTool or "",
            "default_experiment": None if experiment is None else {
                "start_time": _number(experiment.startTime), "stop_time": _number(experiment.stopTime),
                "step_size": _number(experiment.stepSize)},
            "variables": [variable_info(v) for v in model.modelVariables]}


def fmu_info(path):
    path = Path(path)
    if not zipfile.is_zipfile(path):
        raise SystemFileError(f"{path} is not an FMU (a zip archive)")
    info = model_info(read_model_description(str(path), validate=False))
    with zipfile.ZipFile(path) as archive:
        info["platforms"] = sorted({name.split("/")[1] for name in archive.namelist()
                                    if name.startswith("binaries/") and name.count("/") >= 2 and name.split("/")[1]})
    info["file"] = str(path)
    return info


def system_info(name_or_path, fmu_dir=None):
    with open_system(resolve_system(name_or_path), fmu_dir) as system:
        components = []
        for component in system.components.values():
            info = model_info(component.model)
            for variable in info["variables"]:
                if variable["name"] in component.parameters:
                    variable["system_value"] = _number(component.parameters[variable["name"]])
            components.append({"name": component.name, "fmu": str(component.fmu), **info})
        return {"system": system.name, "file": str(system.path), "start_time": system.start_time,
                "stop_time": system.stop_time, "step_size": system.step_size, "components": components,
                "connections": [f"{c.source}.{c.output} -> {c.target}.{c.input}" for c in system.connections]}


def info(target, fmu_dir=None):
    """fmu_info of an .fmu file, else system_info of a system file, folder or shipped name."""
    path = Path(target)
    if path.suffix.lower() == ".fmu":
        if not path.is_file():
            raise SystemFileError(f"FMU file not found: {target}")
        return fmu_info(path)
    return system_info(target, fmu_dir)


def _range(v):
    if v["min"] is None and v["max"] is None:
        return ""
    return f"[{'' if v['min'] is None else v['min']}, {'' if v['max'] is None else v['max']}]"


def text(described):
    """The human-readable form: one line per variable, parameters first."""
    lines = []

    def model_lines(model, indent):
        lines.append(f"{indent}{model['model']} (FMI {model['fmi_version']}): {model['description']}")
        experiment = model["default_experiment"]
        if experiment:
            lines.append(f"{indent}  default experiment: start {experiment['start_time']} s, stop "
                         f"{experiment['stop_time']} s, step {experiment['step_size']} s")
        if model.get("platforms"):
            lines.append(f"{indent}  binaries for: {', '.join(model['platforms'])}")
        order = {"parameter": 0, "input": 1, "output": 2}
        for v in sorted(model["variables"], key=lambda v: order.get(v["causality"], 3)):
            value = f"= {v['system_value']} (system; default {v['start']})" if "system_value" in v else (
                "" if v["start"] is None else f"= {v['start']}")
            lines.append(f"{indent}  {v['causality']:9s} {v['name']:22s} {v['unit'] or '-':10s} "
                         f"{_range(v):18s} {value:28s} {v['description']}".rstrip())

    if "components" in described:
        lines.append(f"system {described['system']} ({described['file']}): start {described['start_time']} s, stop "
                     f"{described['stop_time']} s, step {described['step_size']} s")
        for component in described["components"]:
            lines.append(f"  component {component['name']}: {component['fmu']}")
            model_lines(component, "    ")
        lines.append("  connections:")
        lines.extend(f"    {c}" for c in described["connections"])
    else:
        model_lines(described, "")
    return "\n".join(lines)
