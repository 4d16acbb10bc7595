"""MEDUSA class AUV, 3-DOF motion at the surface (paper 1, eqs. 1-13 and 18).

State chi = [x, y, psi, u, v, r]: position (m) and heading (rad) in the inertial frame {I},
surge, sway (m/s) and yaw rate (rad/s) in the body frame {B} (SNAME). Inputs are the two stern
thruster commands a_p (portside) and a_s (starboard) in percent of n_max.

The functions take floats or numpy arrays alike (no branches on values), so one definition
serves the FMU, the plain-Python reference path, numpy vectorised over trajectories and,
compiled by numba, the batch engine.
"""

from typing import NamedTuple

import numpy as np

from seacosim.conventions import A_LIMIT, A_MAX, A_MIN, FAILED_NONE, FAILED_PORT, FAILED_STARBOARD, SUBSTEPS, saturate
from seacosim.jit import jitable
from seacosim.parameters import param



class PlantConditions(NamedTuple):
    """What a step of the plant needs besides its state, commands and constants (the current:
    the plant's inputs `connectors.CURRENT`)."""

    substeps: SUBSTEPS = 1
    failed_thruster: param("", "failed stern thruster: 0 none, 1 starboard, 2 port (tunable)", FAILED_NONE,
                           FAILED_PORT, integer=True, tunable=True) = FAILED_NONE
    fault_time: param("s", "time from which the failed thruster produces no thrust (tunable)", tunable=True) = 0.0
    current_x: float = 0.0  # m/s, constant current along the inertial x axis
    current_y: float = 0.0  # m/s


class MedusaParams(NamedTuple):
    """Vehicle model constants, paper 1 Table 2 (SI units)."""

    X_u: param("kg/s", "linear surge damping coefficient X_u (Table 2)", max=0.0) = -0.2
    X_uu: param("kg/m", "quadratic surge damping coefficient X_|u|", max=0.0) = -25.0
    Y_v: param("kg/s", "linear sway damping coefficient Y_v", max=0.0) = -55.1
    Y_vv: param("kg/m", "quadratic sway damping coefficient Y_|v|", max=0.0) = -101.3
    N_r: param("kg.m2/s", "linear yaw damping coefficient N_r", max=0.0) = -4.14
    N_rr: param("kg.m2", "quadratic yaw damping coefficient N_|r|", max=0.0) = -6.23
    K: param("N", "thrust per squared percent of command, F = K |a| a (eqs. 6-7)", min=0.0) = 3.6e-3
    L: param("m", "distance of each stern thruster to the symmetry axis", min=0.0) = 0.25
    m_u: param("kg", "surge mass including added mass", min=1e-9) = 37.0
    m_v: param("kg", "sway mass including added mass", min=1e-9) = 47.0
    m_r: param("kg.m2", "yaw inertia including added inertia", min=1e-9) = 4.64
    a_min: A_MIN = -A_LIMIT
    a_max: A_MAX = A_LIMIT


@jitable
def thrust(a, K):
    """Thruster force, eqs. 6-7: F = K |a| a (N), sign of the command."""
    return K * np.abs(a) * a


@jitable
def thruster_alive(failed_thruster, side, fault_time, t):
    """1.0 while thruster `side` (FAILED_STARBOARD or FAILED_PORT) works, 0.0 once it has failed."""
    return 1.0 - (failed_thruster == side) * (t >= fault_time)


@jitable
def thrusters_working(failed_thruster, fault_time, t):
    """(portside, starboard): thruster_alive of each at time t."""
    return (thruster_alive(failed_thruster, FAILED_PORT, fault_time, t),
            thruster_alive(failed_thruster, FAILED_STARBOARD, fault_time, t))


@jitable
def derivatives(x, y, psi, u, v, r, F, tau, current_x, current_y, p):
    """chi_dot = f(chi, F, tau): kinematics eqs. 1-3 and dynamics eqs. 8-13.

    A constant current (current_x, current_y) in m/s adds to the inertial velocity
    (paper 1, section 4.4.2: y_dot = u sin psi + v cos psi - v_c for a current along -y).
    """
    c = np.cos(psi)
    s = np.sin(psi)
    x_dot = u * c - v * s + current_x  # eq. 1
    y_dot = u * s + v * c + current_y  # eq. 2
    psi_dot = r  # eq. 3
    D_u = -p.X_u - p.X_uu * np.abs(u)  # eq. 11
    D_v = -p.Y_v - p.Y_vv * np.abs(v)  # eq. 12
    D_r = -p.N_r - p.N_rr * np.abs(r)  # eq. 13
    m_uv = p.m_u - p.m_v
    u_dot = (F + p.m_v * v * r - D_u * u) / p.m_u  # eq. 8
    v_dot = (-p.m_u * u * r - D_v * v) / p.m_v  # eq. 9
    r_dot = (tau + m_uv * u * v - D_r * r) / p.m_r  # eq. 10
    return x_dot, y_dot, psi_dot, u_dot, v_dot, r_dot


@jitable
def applied_commands(a_port, a_starboard, failed_thruster, fault_time, t, p):
    """The commands the thrusters act on at time t: saturated (eq. 17), a failed one at zero."""
    a_p = saturate(a_port, p.a_min, p.a_max) * thruster_alive(failed_thruster, FAILED_PORT, fault_time, t)
    a_s = saturate(a_starboard, p.a_min, p.a_max) * thruster_alive(
        failed_thruster, FAILED_STARBOARD, fault_time, t
    )
    return a_p, a_s


@jitable
def step(state, a_port, a_starboard, t, dT, conditions, p):
    """Advance chi by dT with explicit Euler (eq. 18), in `conditions.substeps` equal sub-steps.

    `conditions` is a PlantConditions, or anything with its fields (a HomingSetup). The commands
    are held over the step (zero-order hold, as at an FMI communication point). With both
    thrusters F = F_p + F_s and tau = L (F_p - F_s) (section 2.1).
    """
    x, y, psi, u, v, r = state
    h = dT / conditions.substeps
    for k in range(conditions.substeps):
        a_p, a_s = applied_commands(a_port, a_starboard, conditions.failed_thruster, conditions.fault_time, t + k * h, p)
        F_p = thrust(a_p, p.K)
        F_s = thrust(a_s, p.K)
        x_dot, y_dot, psi_dot, u_dot, v_dot, r_dot = derivatives(
            x, y, psi, u, v, r, F_p + F_s, p.L * (F_p - F_s), conditions.current_x, conditions.current_y, p
        )
        x = x + h * x_dot
        y = y + h * y_dot
        psi = psi + h * psi_dot
        u = u + h * u_dot
        v = v + h * v_dot
        r = r + h * r_dot
    return x, y, psi, u, v, r
