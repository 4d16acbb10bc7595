"""What a Tortuga co-simulation's results say: the steady speed along the demanded course, the
heading error, the reconfigurations of the thrusters and the steering's fallbacks, the gain over
the vectored layout, and
a figure (track, thruster angles, speed)."""

from pathlib import Path

import numpy as np

from seacosim.fmus.tortuga_allocation.model import VECTORED, TortugaParams, allocated_speed
from seacosim.conventions import wrap

SETTLED = 0.75  # the last quarter of a run counts as steady


def _names(system):
    return {c.model.modelName: c.name for c in system.components.values()}


def _angles(columns, data, system):
    """(n, 4) thruster angles over the run: the steering's outputs, or the allocation's fixed inputs."""
    names = _names(system)
    if "TortugaSteering" in names:
        return data[:, [columns.index(f"{names['TortugaSteering']}.alpha_{i}") for i in range(1, 5)]]
    allocation = system.components[names["TortugaAllocation"]]
    start = {v.name: v.start for v in allocation.model.modelVariables}
    fixed = [float(allocation.parameters.get(f"alpha_{i}", start[f"alpha_{i}"])) for i in range(1, 5)]
    return np.tile(fixed, (len(data), 1))


def _speed_along(columns, data, system):
    """(beta_d in the body frame, the speed along it) over a run: what the velocity controller
    asks for, and the plant's u, v projected on it."""
    names = _names(system)
    plant, beta_body = names["TortugaPlant"], data[:, columns.index(f"{names['TortugaVelocity']}.beta_d_out")]
    u, v = data[:, columns.index(f"{plant}.u")], data[:, columns.index(f"{plant}.v")]
    return beta_body, u * np.cos(beta_body) + v * np.sin(beta_body)


def tortuga_metrics(columns, rows, system):
    """The metrics of a run with a TortugaPlant, or None for another system."""
    names = _names(system)
    if "TortugaPlant" not in names or len(rows) == 0:
        return None
    plant, controller = names["TortugaPlant"], names["TortugaVelocity"]
    data = np.asarray(rows, dtype=float)
    col = lambda name: data[:, columns.index(f"{plant}.{name}")]  # noqa: E731
    psi, u, v = col("psi"), col("u"), col("v")
    beta_body, along = _speed_along(columns, data, system)
    velocity = system.components[controller]
    start = {var.name: var.start for var in velocity.model.modelVariables}
    psi_d = float(velocity.parameters.get("psi_d", start["psi_d"]))
    settled = data[:, 0] >= data[0, 0] + SETTLED * (data[-1, 0] - data[0, 0])
    alpha = _angles(columns, data, system)
    changes = int(np.count_nonzero(np.any(np.abs(np.diff(alpha, axis=0)) > 1e-12, axis=1)))
    allocation = system.components[names["TortugaAllocation"]]
    params = TortugaParams()._replace(**{k: float(v) for k, v in allocation.parameters.items()
                                        if k in TortugaParams._fields})
    vectored = allocated_speed(VECTORED, float(beta_body[-1]), params)
    speed = float(np.mean(along[settled]))
    return {"speed_along_beta_d": speed, "vectored_speed": vectored, "gain_over_vectored": speed / vectored - 1.0,
            "heading_error_deg": float(np.degrees(np.max(np.abs(wrap(psi[settled] - psi_d))))),
            "course_deg": float(np.degrees(np.mean(np.arctan2(v, u)[settled] + psi[settled]))),
            "reconfigurations": changes, "fallbacks": _fallbacks(columns, data, system), "stop_time": float(data[-1, 0])}


def _fallbacks(columns, data, system):
    """How often the steering fell back from its online solve (0 for the fixed layout)."""
    names = _names(system)
    if "TortugaSteering" not in names:
        return 0
    return int(data[-1, columns.index(f"{names['TortugaSteering']}.fallbacks")])


def evaluate(result, plot=None):
    """`tortuga_metrics` of a run (`cosim.RunResult`), with its events and, with `plot`, its
    PNG; None for a system without a TortugaPlant."""
    metrics = tortuga_metrics(result.columns, result.rows, result.system)
    if metrics is None:
        return None
    if plot:
        Path(plot).parent.mkdir(parents=True, exist_ok=True)
        plot_run(result.columns, result.rows, result.system, plot, result.events)
    if result.events:
        metrics["events"] = result.events
    return metrics


def plot_run(columns, rows, system, path, events=()):
    """Track, thruster angles and speed along the demanded course of a Tortuga run, with the
    scenario events applied (`cosim.RunResult.events`)."""
    from seacosim.orchestration.tortuga.plots import plot_tortuga

    plant = _names(system)["TortugaPlant"]
    data = np.asarray(rows, dtype=float)
    _, along = _speed_along(columns, data, system)
    run = {"time": data[:, 0], "x": data[:, columns.index(f"{plant}.x")], "y": data[:, columns.index(f"{plant}.y")],
           "alpha": _angles(columns, data, system), "along": along}
    plot_tortuga(run, path, system.name, events)
