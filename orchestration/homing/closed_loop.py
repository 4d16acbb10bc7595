"""The MEDUSA homing loop (plant + homing law + power model), written once.

`make_simulator(law, jit)` composes the component models into one function that runs a closed
loop from t = 0 to T_f and accumulates the costs of eqs. 20-21 and the times to reach. The very
same function is the plain-Python reference (jit = identity, floats), the numpy-vectorised path
(identity, arrays of N trajectories) and, compiled by numba, the body of the batch engine.

Per step i (t_i = i dT), as in the papers' discrete-time equations:
  a_i = g(chi_i)                        controller (eq. 26 or 36)
  P_i = P(u_i, r_i, a_i)                power model (eq. 27)
  chi_{i+1} = chi_i + dT f(chi_i, a_i)  plant (eq. 18)
  J_ISE += |X_r - X_i|^2 dT, J_E += P_i dT, i = 0 .. n-1 (MODEL-NOTES, paper 1, item 4)
"""

import math
from typing import NamedTuple

import numpy as np

from seacosim.conventions import FAILED_NONE, FAILED_PORT, FAILED_STARBOARD
from seacosim.fmus.medusa_plant.model import PlantConditions, applied_commands, step, thrusters_working
from seacosim.fmus.thruster_power.model import blade_angle_terms, vehicle_power

# columns of a recorded trajectory
TRAJECTORY_COLUMNS = ("time", "x", "y", "psi", "u", "v", "r", "a_port", "a_starboard", "P", "E")


class HomingSetup(NamedTuple):
    """Everything about a homing run that is not the vehicle, the power model or the law."""

    x_r: float = 0.0  # m, recovery point
    y_r: float = 0.0  # m
    dT: float = 0.1  # s, sampling period (paper 1 Table 2)
    n_steps: int = 16000  # n = T_f / dT
    # the plant's sub-steps, failed thruster (the paper's case: starboard), fault time and current
    conditions: PlantConditions = PlantConditions(failed_thruster=FAILED_STARBOARD)
    R_f: float = 5.0  # m, radius of the recovery neighbourhood Omega_r (eq. 15)


def validate_setup(setup, plant):
    """Raise ValueError naming the first bad parameter."""
    _finite("dT", setup.dT)
    if not setup.dT > 0:
        raise ValueError(f"dT must be > 0, got {setup.dT}")
    if int(setup.n_steps) != setup.n_steps or setup.n_steps < 1:
        raise ValueError(f"n_steps (T_f / dT) must be a positive integer, got {setup.n_steps}")
    conditions = setup.conditions
    if int(conditions.substeps) != conditions.substeps or conditions.substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {conditions.substeps}")
    if conditions.failed_thruster not in (FAILED_NONE, FAILED_STARBOARD, FAILED_PORT):
        raise ValueError(f"failed_thruster must be 0 (none), 1 (starboard) or 2 (port), got {conditions.failed_thruster}")
    for name in ("x_r", "y_r"):
        _finite(name, getattr(setup, name))
    for name in ("fault_time", "current_x", "current_y"):
        _finite(name, getattr(conditions, name))
    _finite("R_f", setup.R_f)
    if not setup.R_f > 0:
        raise ValueError(f"R_f must be > 0, got {setup.R_f}")
    for name, value in plant._asdict().items():
        _finite(name, value)
    if plant.a_min > plant.a_max:
        raise ValueError(f"a_min ({plant.a_min}) must not exceed a_max ({plant.a_max})")


def validate_initial_state(ic):
    """Raise ValueError if an initial state is not 6 finite numbers per trajectory."""
    ic = np.asarray(ic, dtype=float)
    if ic.shape[-1] != 6:
        raise ValueError(f"initial state must have 6 entries (x, y, psi, u, v, r), got shape {ic.shape}")
    if not np.all(np.isfinite(ic)):
        raise ValueError(f"initial state must be finite, got {ic.tolist()}")
    return ic


def _finite(name, value):
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")


def identity(fn):
    return fn


def make_loop_stages(law, jit=identity):
    """The three stages of one sampling period t_i -> t_{i+1}: (control, account, advance).

    control(state, coeffs, setup, plant) -> (a_port, a_starboard), the law (eq. 26 or 36);
    account(i, state, costs, a_port, a_starboard, working, setup, plant, power, angles) -> (costs, signals)
        adds sample i to the costs (eqs. 20-21, only for i < n) and to the reach bookkeeping
        (also sample n); signals = (a_p, a_s, P) as applied; `working` is thrusters_working at
        t_i (an argument, so that the batch engine can give it as constants: see its kernel);
    advance(i, state, a_port, a_starboard, setup, plant) -> state at t_{i+1} (eq. 18).
    `law(x, y, psi, coeffs, x_r, y_r, a_min, a_max, failed_thruster) -> (a_port, a_starboard)`.
    costs = (J_ISE, J_E, i_first, i_out): i_first is the first sample index inside R_f
    (-1: never), i_out the last one outside (-1: never). `angles` is `blade_angle_terms(power)`.
    Each works on one trajectory (floats) or on N (arrays).
    """

    @jit
    def control(state, coeffs, setup, plant):
        x, y, psi, u, v, r = state
        return law(x, y, psi, coeffs, setup.x_r, setup.y_r, plant.a_min, plant.a_max, setup.conditions.failed_thruster)

    @jit
    def account(i, state, costs, a_port, a_stbd, working, setup, plant, power, angles):
        x, y, psi, u, v, r = state
        J_ISE, J_E, i_first, i_out = costs
        t = i * setup.dT
        dx = x - setup.x_r
        dy = y - setup.y_r
        d2 = dx * dx + dy * dy
        R_f2 = setup.R_f * setup.R_f
        i_first = i_first + ((i_first < 0.0) & (d2 < R_f2)) * (i + 1.0)
        i_out = i_out + (d2 >= R_f2) * (i - i_out)
        failed, fault_time = setup.conditions.failed_thruster, setup.conditions.fault_time
        a_p, a_s = applied_commands(a_port, a_stbd, failed, fault_time, t, plant)
        P = vehicle_power(a_p, a_s, u, r, working[0], working[1], power, angles)
        counts = i < setup.n_steps
        J_ISE = J_ISE + counts * d2 * setup.dT  # eq. 20
        J_E = J_E + counts * P * setup.dT  # eq. 21
        return (J_ISE, J_E, i_first, i_out), (a_p, a_s, P)

    @jit
    def advance(i, state, a_port, a_stbd, setup, plant):
        return step(state, a_port, a_stbd, i * setup.dT, setup.dT, setup.conditions, plant)

    return control, account, advance


def make_loop_step(law, jit=identity):
    """loop_step(i, state, costs, coeffs, setup, plant, power, angles) -> (state, costs, signals):
    the stages of `make_loop_stages` in order."""
    control, account, advance = make_loop_stages(law, jit)

    @jit
    def loop_step(i, state, costs, coeffs, setup, plant, power, angles):
        a_port, a_stbd = control(state, coeffs, setup, plant)
        conditions = setup.conditions
        working = thrusters_working(conditions.failed_thruster, conditions.fault_time, i * setup.dT)
        costs, signals = account(i, state, costs, a_port, a_stbd, working, setup, plant, power, angles)
        return advance(i, state, a_port, a_stbd, setup, plant), costs, signals

    return loop_step


def make_simulator(law, jit=identity):
    """simulate(ic, coeffs, setup, plant, power, trajectory) -> (J_ISE, J_E, i_first, i_stay).

    The whole run of `make_loop_step`'s loop from t_0 to t_n = T_f. `ic` holds
    (x, y, psi, u, v, r), each a float or an array of N trajectories. i_stay is the sample
    index from which the vehicle stays inside R_f until T_f (n + 1: outside at T_f). If
    `trajectory` has rows, row i receives TRAJECTORY_COLUMNS at t_i (n + 1 rows).
    """
    loop_step = make_loop_step(law, jit)

    @jit
    def simulate(ic, coeffs, setup, plant, power, trajectory):
        state = (ic[0], ic[1], ic[2], ic[3], ic[4], ic[5])
        zero = 0.0 * ic[0]
        costs = (zero, zero, zero - 1.0, zero - 1.0)
        angles = blade_angle_terms(power)
        record = trajectory.shape[0] > 0
        for i in range(setup.n_steps + 1):
            previous, E = state, costs[1]
            state, costs, signals = loop_step(i, state, costs, coeffs, setup, plant, power, angles)
            if record:
                trajectory[i, 0] = i * setup.dT
                for k in range(6):
                    trajectory[i, 1 + k] = previous[k]
                for k in range(3):
                    trajectory[i, 7 + k] = signals[k]
                trajectory[i, 10] = E
        J_ISE, J_E, i_first, i_out = costs
        return J_ISE, J_E, i_first, i_out + 1.0

    return simulate
