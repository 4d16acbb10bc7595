"""What a MEDUSA homing co-simulation's results say: costs, times to reach, figures."""

from pathlib import Path

import numpy as np

from seacosim.fmus.medusa_plant.model import thrusters_working
from seacosim.orchestration.cosim import run_system
from seacosim.orchestration.system import SystemFileError
from seacosim.orchestration.homing.metrics import reach_times


def run_homing_system(system_path, *, sets=(), plot=None, R_f=5.0, **run_options):
    """Run a system (`cosim.run_system`) and `evaluate` it."""
    return evaluate(run_system(system_path, sets=sets, **run_options), plot, R_f)


def evaluate(result, plot=None, R_f=5.0):
    """The homing metrics of a run (`cosim.RunResult`) of a MEDUSA system, the final time of any
    other, and the scenario events applied; with `plot`, the PNG of a MEDUSA run."""
    system, columns, rows = result.system, result.columns, result.rows
    if plot:
        if not any(c.model.modelName == "MedusaPlant" for c in system.components.values()):
            raise SystemFileError(f"--plot needs a MedusaPlant or TortugaPlant component in {system.name}")
        Path(plot).parent.mkdir(parents=True, exist_ok=True)
        plot_run(columns, rows, system, plot, R_f, result.events)
    metrics = homing_metrics(columns, rows, system, R_f) or {"stop_time": rows[-1][0]}
    if result.events:
        metrics["events"] = result.events
    return metrics


def homing_metrics(columns, rows, system, R_f=5.0):
    """J_ISE (eq. 20), J_E (eq. 21) and the times to reach from a run's rows.

    The plant is the component built from MedusaPlant.fmu, the power model the one from
    ThrusterPower.fmu; the recovery point is the controller's x_r, y_r (0, 0 by default).
    Returns None if the system has no MEDUSA plant.
    """
    names = {c.model.modelName: c.name for c in system.components.values()}
    plant = names.get("MedusaPlant")
    if plant is None or len(rows) == 0:
        return None
    data = np.asarray(rows, dtype=float)
    t = data[:, 0]
    x_r, y_r = _recovery_point(system)
    d2 = (data[:, columns.index(f"{plant}.x")] - x_r) ** 2 + (data[:, columns.index(f"{plant}.y")] - y_r) ** 2
    h = t[1] - t[0] if len(t) > 1 else 0.0
    result = {"J_ISE": float(np.sum(d2[:-1]) * h)}
    power = names.get("ThrusterPower")
    result["J_E"] = float(data[-1, columns.index(f"{power}.E")]) if power else None
    inside = d2 < R_f * R_f
    i_first = int(np.argmax(inside)) if inside.any() else -1
    outside = np.flatnonzero(~inside)
    i_stay = int(outside[-1]) + 1 if outside.size else 0
    # on the run's clock, as the CSV: reach_times counts from the first sample
    result["t_first"], result["t_stay"] = (None if v is None else float(t[0]) + v for v in reach_times(i_first, i_stay, len(t) - 1, h))
    result["R_f"] = R_f
    return result


def _recovery_point(system):
    for component in system.components.values():
        if "x_r" in {v.name for v in component.model.modelVariables}:
            start = {v.name: v.start for v in component.model.modelVariables}
            return (float(component.parameters.get("x_r", start["x_r"])), float(component.parameters.get("y_r", start["y_r"])))
    return 0.0, 0.0


def plot_run(columns, rows, system, path, R_f=5.0, events=()):
    """Trajectory, thruster commands and distance to the recovery point of a homing run, with
    the scenario events applied (`cosim.RunResult.events`)."""
    from seacosim.orchestration.homing.plots import LINK_STATES, plot_homing

    names = {c.model.modelName: c.name for c in system.components.values()}
    plant = names["MedusaPlant"]
    data = np.asarray(rows, dtype=float)
    controller = next(c.name for c in system.components.values() if c.name != plant and
                      f"{c.name}.a_port" in columns)
    t = data[:, 0]
    port, starboard = _thrusters_working(system.components[plant], events, t)
    run = {"time": t, "x": data[:, columns.index(f"{plant}.x")], "y": data[:, columns.index(f"{plant}.y")],
           "a_port": data[:, columns.index(f"{controller}.a_port")],
           "a_starboard": data[:, columns.index(f"{controller}.a_starboard")],
           "port_working": port, "starboard_working": starboard}
    run.update({state: data[:, columns.index(f"{controller}.link.{state}")] for state, *_ in LINK_STATES
                if f"{controller}.link.{state}" in columns})  # a HIL run's remote controller
    x_r, y_r = _recovery_point(system)
    plot_homing({system.name: run}, path, x_r, y_r, R_f, events)


def _thrusters_working(plant, events, t):
    """(portside, starboard) working over the run's times: the plant's failed_thruster and
    fault_time, as its parameters give them and the scenario's events set them."""
    start = {v.name: v.start for v in plant.model.modelVariables}
    values = {name: np.full(len(t), float(plant.parameters.get(name, start[name])))
              for name in ("failed_thruster", "fault_time")}
    for event in events:
        if event["component"] == plant.name and event["variable"] in values and event["action"] == "set":
            values[event["variable"]][t >= event["time"]] = float(event["value"])
    return thrusters_working(values["failed_thruster"], values["fault_time"], t)
