"""Velocity and heading controller of the Tortuga ROV: a speed demand along an inertial
direction beta_d and a heading psi_d become the generalised force tau = [tau_x, tau_y, tau_n].

Feed-forward of the linear damping plus proportional feedback on the body-frame velocity error;
PD on heading. A demand above what the thrusters give is met at saturation by the allocation.
"""

from typing import NamedTuple

import numpy as np

from seacosim.conventions import wrap
from seacosim.fmus.tortuga_vehicle import VEHICLE, same_as
from seacosim.jit import jitable
from seacosim.parameters import param


class VelocityGains(NamedTuple):
    # twice each axis's damping: with K_v / K_u = D_v / D_u the feedback scales both axes alike, so
    # that at thrust saturation the steady velocity still points along beta_d
    K_u: param("kg/s", "gain K_u on the surge speed error", min=0.0) = 2.0 * VEHICLE.D_u
    K_v: param("kg/s", "gain K_v on the sway speed error", min=0.0) = 2.0 * VEHICLE.D_v
    K_psi: param("N.m/rad", "gain K_psi on the heading error", min=0.0) = 40.0
    K_r: param("N.m.s/rad", "gain K_r on the yaw rate", min=0.0) = 10.0
    D_u: same_as("D_u") = VEHICLE.D_u  # the vehicle's damping, used as feed-forward
    D_v: same_as("D_v") = VEHICLE.D_v


@jitable
def control(speed_d, beta_d, psi_d, psi, u, v, r, k):
    """tau from the demand (speed_d along beta_d in the inertial frame, heading psi_d)."""
    u_d = speed_d * np.cos(beta_d - psi)
    v_d = speed_d * np.sin(beta_d - psi)
    tau_x = k.D_u * u_d + k.K_u * (u_d - u)
    tau_y = k.D_v * v_d + k.K_v * (v_d - v)
    tau_n = k.K_psi * wrap(psi_d - psi) - k.K_r * r
    return tau_x, tau_y, tau_n
