"""MEDUSA homing runs as a person or a script asks for them: a law by name, lambda, an initial
condition, and what comes out (costs, times to reach, the trajectory)."""

import numpy as np

from seacosim.fmus.medusa_plant.model import MedusaParams
from seacosim.fmus.thruster_power.model import PowerParams
from seacosim.orchestration.homing.closed_loop import (
    TRAJECTORY_COLUMNS,
    HomingSetup,
    make_simulator,
    validate_initial_state,
    validate_setup,
)
from seacosim.orchestration.homing.laws import homing_law
from seacosim.orchestration.homing.metrics import reach_times, total_cost

# paper 1, section 4.1: the worst initial condition for lambda = 0.05
CHI0_WORST = (70.26, 70.26, 5.14, 0.0, 0.0, 0.0)
# paper 1, section 4.4.2: v_f, the average speed under the reference law (m/s)
V_F = 0.0662


def parse_initial_condition(text):
    """'x,y,psi' or 'x,y,psi,u,v,r' -> 6 floats (u = v = r = 0 when left out)."""
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        raise ValueError(f"initial condition must be comma-separated numbers, got {text!r}") from None
    if len(values) not in (3, 6):
        raise ValueError(f"initial condition takes 3 (x,y,psi) or 6 (x,y,psi,u,v,r) numbers, got {len(values)}")
    return tuple(float(v) for v in validate_initial_state(values + [0.0] * (6 - len(values))))


def simulate_one(law, ic, coeffs, *, setup=HomingSetup(), plant=MedusaParams(), power=PowerParams(), record=True):
    """One closed loop on the plain-Python reference path.

    Returns (costs, trajectory): costs = (J_ISE, J_E, i_first, i_stay); trajectory is an
    (n + 1, len(TRAJECTORY_COLUMNS)) array, or None when record is False.
    """
    validate_setup(setup, plant)
    ic = validate_initial_state(ic)
    trajectory = np.empty((setup.n_steps + 1 if record else 0, len(TRAJECTORY_COLUMNS)))
    costs = _simulator(law)(tuple(float(v) for v in ic), coeffs, setup, plant, power, trajectory)
    return tuple(float(c) for c in costs), (trajectory if record else None)


def _simulator(law):
    return make_simulator(homing_law(law).function)


def summary(costs, setup, lam=None):
    """The metrics of one run as a JSON-ready dict."""
    J_ISE, J_E, i_first, i_stay = (float(c) for c in costs)
    t_first, t_stay = reach_times(i_first, i_stay, setup.n_steps, setup.dT)
    result = {"J_ISE": J_ISE, "J_E": J_E}
    result["J_Tot"] = total_cost(J_ISE, J_E, lam) if lam is not None else None
    result.update({"t_first": t_first, "t_stay": t_stay, "R_f": setup.R_f})
    return result
