"""The L-model without trigonometric calls equals the equations as printed (eqs. 27-34,
eq. 27 corrected), evaluated literally with atan2, sin and cos."""

import math

import numpy as np
import pytest

from seacosim.fmus.thruster_power.model import PowerParams, blade_angle_terms, motor_current, thruster_power, vehicle_power

P = PowerParams()


def literal_power(a, u, r, l_y, p=P):
    n = p.n_max * a / 100  # eq. 4
    w = 2 * math.pi * n  # eq. 5
    R_p = p.d_p / 2
    v_a = u - l_y * r
    v_p = p.k1 * R_p * w
    beta = math.atan2(v_a, v_p)
    zeta = math.atan(p.k2 / math.pi)  # eq. 34
    gamma = zeta - beta  # eq. 33
    C_L = p.C_L_max * math.sin(2 * (gamma - p.o_L))  # eq. 31
    C_D = (p.C_D_max - p.C_D_min) * (1 - math.cos(2 * (gamma - p.o_D))) / 2 + p.C_D_min  # eq. 32
    C_Q = (-p.k1 / 2) * (-C_L * math.sin(beta) - C_D * math.cos(beta))  # eq. 30
    Q = p.rho / 2 * C_Q * (v_a**2 + v_p**2) * math.pi * R_p**2 * p.d_p  # eq. 29
    current = (p.b * w + Q) / p.K_t  # eq. 28
    return p.R_a * current**2 + p.K_e * n * current  # eq. 27, corrected


@pytest.mark.parametrize("a", [-60.0, -35.0, -1.0, 0.0, 0.5, 20.0, 45.0, 60.0, 100.0])
@pytest.mark.parametrize("u, r", [(0.0, 0.0), (0.3, 0.1), (-0.2, 0.4), (0.05, -0.3)])
def test_matches_literal_equations(a, u, r):
    angles = blade_angle_terms(P)
    assert thruster_power(a, u, r, P.l_y, P, angles) == pytest.approx(literal_power(a, u, r, P.l_y), rel=1e-12, abs=1e-12)


def test_standstill_draws_hotel_power_only():
    angles = blade_angle_terms(P)
    assert motor_current(0.0, 0.0, 0.0, P.l_y, P, angles) == 0.0
    assert vehicle_power(0.0, 0.0, 0.0, 0.0, 1.0, 1.0, P, angles) == P.P_p


def test_failed_thruster_draws_nothing_and_sides_mirror():
    angles = blade_angle_terms(P)
    port = vehicle_power(40.0, 0.0, 0.3, 0.2, 1.0, 0.0, P, angles)
    assert port == pytest.approx(P.P_p + literal_power(40.0, 0.3, 0.2, P.l_y))
    # the starboard thruster at -l_y, turning the other way, is the mirror image
    starboard = vehicle_power(0.0, 40.0, 0.3, -0.2, 0.0, 1.0, P, angles)
    assert starboard == pytest.approx(port, rel=1e-14)


def test_array_inputs_give_the_scalar_values():
    angles = blade_angle_terms(P)
    a = np.array([-30.0, 0.0, 45.0])
    u = np.array([0.1, 0.0, 0.4])
    r = np.array([0.2, 0.0, -0.1])
    vector = thruster_power(a, u, r, P.l_y, P, angles)
    assert vector == pytest.approx([thruster_power(*args, P.l_y, P, angles) for args in zip(a, u, r)], rel=1e-15)
