"""Tortuga ROV in the horizontal plane: M nu_dot + D(nu) nu = tau (paper 2, eq. 1 with C = 0,
g = 0, diagonal damping, section 2.2), nu = [u, v, r], eta = [x, y, psi].

The paper gives no masses or damping: TortugaPlantParams takes the vehicle's assumed data
(`fmus/tortuga_vehicle.py`), the same linear damping D_u, D_v, D_r as the allocation model, so
that its velocity gains are the plant's steady-state speeds per newton.
"""

from typing import NamedTuple

import numpy as np

from seacosim.jit import jitable
from seacosim.parameters import param
from seacosim.fmus.tortuga_vehicle import VEHICLE, same_as


class TortugaPlantParams(NamedTuple):
    """M and D of M nu_dot + D(nu) nu = tau: the vehicle's data (TortugaParams) plus quadratic damping."""

    m_u: same_as("m_u") = VEHICLE.m_u
    m_v: same_as("m_v") = VEHICLE.m_v
    I_z: same_as("I_z") = VEHICLE.I_z
    D_u: same_as("D_u") = VEHICLE.D_u
    D_v: same_as("D_v") = VEHICLE.D_v
    D_r: same_as("D_r") = VEHICLE.D_r
    D_uu: param("kg/m", "quadratic surge damping (0: linear only)", min=0.0) = 0.0
    D_vv: param("kg/m", "quadratic sway damping", min=0.0) = 0.0
    D_rr: param("kg.m2", "quadratic yaw damping", min=0.0) = 0.0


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
