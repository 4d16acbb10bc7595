"""Tortuga ROV in the horizontal plane: M nu_dot + D(nu) nu = tau (paper 2, eq. 1 with C = 0,
g = 0, diagonal damping, section 2.2), nu = [u, v, r], eta = [x, y, psi].

The paper gives no masses or damping: TortugaPlantParams holds stated assumptions, the linear
damping equal to the allocation model's D_u, D_v, D_r so that its velocity gains are the
plant's steady-state speeds per newton.
"""

from typing import NamedTuple

import numpy as np

from ...jit import jitable


class TortugaPlantParams(NamedTuple):
    m_u: float = 40.0  # kg, surge mass with added mass (assumption)
    m_v: float = 50.0  # kg
    I_z: float = 2.5  # kg m^2, yaw inertia with added inertia (I_z + N_rdot)
    D_u: float = 60.0  # N s/m, linear damping
    D_v: float = 60.0
    D_r: float = 8.0  # N m s/rad
    D_uu: float = 0.0  # N s^2/m^2, quadratic damping (0: linear only)
    D_vv: float = 0.0
    D_rr: float = 0.0


@jitable
def derivatives(x, y, psi, u, v, r, F_x, F_y, N_z, current_x, current_y, p):
    c = np.cos(psi)
    s = np.sin(psi)
    x_dot = u * c - v * s + current_x
    y_dot = u * s + v * c + current_y
    u_dot = (F_x - (p.D_u + p.D_uu * np.abs(u)) * u) / p.m_u
    v_dot = (F_y - (p.D_v + p.D_vv * np.abs(v)) * v) / p.m_v
    r_dot = (N_z - (p.D_r + p.D_rr * np.abs(r)) * r) / p.I_z
    return x_dot, y_dot, r, u_dot, v_dot, r_dot


@jitable
def step(state, F_x, F_y, N_z, current_x, current_y, dT, substeps, p):
    """Explicit Euler over dT in `substeps` sub-steps, forces held."""
    x, y, psi, u, v, r = state
    h = dT / substeps
    for _ in range(substeps):
        d = derivatives(x, y, psi, u, v, r, F_x, F_y, N_z, current_x, current_y, p)
        x, y, psi, u, v, r = x + h * d[0], y + h * d[1], psi + h * d[2], u + h * d[3], v + h * d[4], r + h * d[5]
    return x, y, psi, u, v, r
