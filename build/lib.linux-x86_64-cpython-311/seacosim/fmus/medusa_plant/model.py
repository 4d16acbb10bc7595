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

from ...conventions import FAILED_NONE, FAILED_PORT, FAILED_STARBOARD, saturate
from ...jit import jitable



class MedusaParams(NamedTuple):
    """Vehicle model constants, paper 1 Table 2 (SI units)."""

    X_u: float = -0.2  # kg/s, linear surge damping
    X_uu: float = -25.0  # kg/m, quadratic surge damping X_|u|
    Y_v: float = -55.1  # kg/s
    Y_vv: float = -101.3  # kg/m, Y_|v|
    N_r: float = -4.14  # kg m^2/s
    N_rr: float = -6.23  # kg m^2, N_|r|
    K: float = 3.6e-3  # N per (percent)^2, thrust constant of eqs. 6-7
    L: float = 0.25  # m, thruster distance to the symmetry axis
    m_u: float = 37.0  # kg, surge mass incl. added mass
    m_v: float = 47.0  # kg, sway mass incl. added mass
    m_r: float = 4.64  # kg m^2, yaw inertia incl. added inertia
    a_min: float = -60.0  # percent, safe command interval of eq. 17
    a_max: float = 60.0  # percent


@jitable
def thrust(a, K):
    """Thruster force, eqs. 6-7: F = K |a| a (N), sign of the command."""
    return K * np.abs(a) * a


@jitable
def thruster_alive(failed_thruster, side, fault_time, t):
    """1.0 while thruster `side` (FAILED_STARBOARD or FAILED_PORT) works, 0.0 once it has failed."""
    return 1.0 - (failed_thruster == side) * (t >= fault_time)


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
def step(state, a_port, a_starboard, t, dT, substeps, failed_thruster, fault_time, current_x, current_y, p):
    """Advance chi by dT with explicit Euler (eq. 18), in `substeps` equal sub-steps.

    The commands are held over the step (zero-order hold, as at an FMI communication point).
    With both thrusters F = F_p + F_s and tau = L (F_p - F_s) (section 2.1).
    """
    x, y, psi, u, v, r = state
    h = dT / substeps
    for k in range(substeps):
        a_p, a_s = applied_commands(a_port, a_starboard, failed_thruster, fault_time, t + k * h, p)
        F_p = thrust(a_p, p.K)
        F_s = thrust(a_s, p.K)
        x_dot, y_dot, psi_dot, u_dot, v_dot, r_dot = derivatives(
            x, y, psi, u, v, r, F_p + F_s, p.L * (F_p - F_s), current_x, current_y, p
        )
        x = x + h * x_dot
        y = y + h * y_dot
        psi = psi + h * psi_dot
        u = u + h * u_dot
        v = v + h * v_dot
        r = r + h * r_dot
    return x, y, psi, u, v, r
