"""Electrical power of one MEDUSA stern thruster: Häusler's L-model (paper 1, eqs. 4-5, 27-34).

Errata relied on (MODEL-NOTES, paper 1, items 2-3):
- eq. 27 as printed (R_a*I + K_e*n_p + P_p) gives energies 4-5 % high; the tables follow
  P = R_a*I^2 + K_e*n_p*I + P_p, with n_p in rev/s;
- eq. 34 "f_p = atan(k2/pi)" is the pitch angle zeta_p.

The angles are evaluated without trigonometric calls: beta_p enters only through its sine
and cosine, which are v_a/|v| and v_p/|v|, and sin/cos(2 gamma_p - 2 o) follow from the
double-angle and angle-difference identities. This is the same equation, not an approximation,
and it is what lets the batch engine run at 1e8 trajectory-steps/s.

Functions take floats or numpy arrays alike.
"""

from typing import NamedTuple

import numpy as np

from seacosim.jit import jitable
from seacosim.parameters import param


class PowerParams(NamedTuple):
    """Energy model constants, paper 1 Table 2 (values of Häusler 2015 for MEDUSA)."""

    R_a: param("Ohm", "armature resistance", min=0.0) = 0.66
    K_e: param("V.s", "electrical constant (= K_t)", min=0.0) = 0.259022
    K_t: param("N.m/A", "torque constant", min=1e-9) = 0.259022
    P_p: param("W", "hotel power of computers and payload, included in P", min=0.0) = 26.0
    b: param("N.m.s", "viscous friction of the propeller shaft", min=0.0) = 1e-6
    n_max: param("1/s", "propeller speed at a = 100 %", min=0.0) = 71.6
    rho: param("kg/m3", "sea water density", min=0.0) = 1023.0
    d_p: param("m", "propeller diameter (R_p = d_p / 2)", min=0.0) = 0.076
    l_y: param("m", "lateral position of the propeller in the body frame (portside +0.15, starboard -0.15)") = 0.15
    k1: param("1", "blade radius fraction of the L-model", min=0.0) = 0.7
    k2: param("1", "pitch parameter, zeta_p = atan(k2 / pi)") = 1.35
    C_L_max: param("1", "maximum lift coefficient") = 0.5749
    C_D_max: param("1", "maximum drag coefficient") = 1.0383
    C_D_min: param("1", "minimum drag coefficient") = 0.0273
    o_L: param("rad", "lift offset angle") = np.deg2rad(-1.6157)
    o_D: param("rad", "drag offset angle") = np.deg2rad(1.9309)


@jitable
def propeller_speed(a, n_max):
    """n (rev/s, eq. 4) and w (rad/s, eq. 5) for a command a in percent."""
    n = n_max * a / 100.0
    return n, 2.0 * np.pi * n


@jitable
def blade_angle_terms(p):
    """sin and cos of 2 (zeta_p - o_L) and 2 (zeta_p - o_D): parameters only, computed once per run."""
    zeta_p = np.arctan(p.k2 / np.pi)  # eq. 34 (pitch angle)
    A_L = 2.0 * (zeta_p - p.o_L)
    A_D = 2.0 * (zeta_p - p.o_D)
    return np.sin(A_L), np.cos(A_L), np.sin(A_D), np.cos(A_D)


@jitable
def motor_current(a, u, r, l_y, p, angles):
    """Motor current I (A) of a thruster at lateral position l_y (m), eqs. 28-34.

    `angles` is blade_angle_terms(p).
    """
    n, w = propeller_speed(a, p.n_max)
    R_p = 0.5 * p.d_p
    v_a = u - l_y * r  # advance velocity
    v_p = p.k1 * R_p * w  # blade velocity at radius k1 R_p
    v2 = v_a * v_a + v_p * v_p
    v_abs = np.sqrt(v2)
    # beta_p = atan2(v_a, v_p); at v = 0 atan2 gives 0, which the (v_abs == 0) terms reproduce
    safe = v_abs + (v_abs == 0.0)
    sin_b = v_a / safe
    cos_b = (v_p + (v_abs == 0.0)) / safe
    sin_2b = 2.0 * sin_b * cos_b
    cos_2b = cos_b * cos_b - sin_b * sin_b
    # gamma_p = zeta_p - beta_p (eq. 33); 2 (gamma_p - o) = A - 2 beta_p with A = 2 (zeta_p - o)
    sin_AL, cos_AL, sin_AD, cos_AD = angles
    C_L = p.C_L_max * (sin_AL * cos_2b - cos_AL * sin_2b)  # eq. 31
    cos_D = cos_AD * cos_2b + sin_AD * sin_2b
    C_D = (p.C_D_max - p.C_D_min) * (1.0 - cos_D) / 2.0 + p.C_D_min  # eq. 32
    C_Q = (-p.k1 / 2.0) * (-C_L * sin_b - C_D * cos_b)  # eq. 30
    Q = p.rho / 2.0 * C_Q * v2 * np.pi * R_p * R_p * p.d_p  # eq. 29
    return (p.b * w + Q) / p.K_t  # eq. 28


@jitable
def operating_point(a, u, r, l_y, p, angles):
    """(n, I, P) of one thruster: propeller speed (1/s, eq. 4), motor current (A, eq. 28) and the
    electrical power it draws (W, eq. 27 corrected), without the hotel load."""
    n, w = propeller_speed(a, p.n_max)
    current = motor_current(a, u, r, l_y, p, angles)
    return n, current, p.R_a * current * current + p.K_e * n * current


@jitable
def thruster_power(a, u, r, l_y, p, angles):
    """Electrical power (W) drawn by one thruster, eq. 27 corrected, without the hotel load."""
    return operating_point(a, u, r, l_y, p, angles)[2]


@jitable
def vehicle_power(a_p, a_s, u, r, alive_p, alive_s, p, angles):
    """Instantaneous electrical power P (W) of the vehicle: eq. 27 for each working stern
    thruster (portside at +l_y, starboard at -l_y) plus the hotel power P_p once.

    alive_p and alive_s are scalars (a thruster fails for all trajectories at once), so a
    failed thruster's L-model is not evaluated at all.
    """
    P = p.P_p + 0.0 * u
    if alive_p:
        P = P + thruster_power(a_p, u, r, p.l_y, p, angles)
    if alive_s:
        P = P + thruster_power(a_s, u, r, -p.l_y, p, angles)
    return P
