import math

import numpy as np
import pytest

from seacosim.conventions import FAILED_NONE, FAILED_PORT, FAILED_STARBOARD
from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions, applied_commands, derivatives, step

P = MedusaParams()
REST = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def run(a_p, a_s, n, failed=FAILED_NONE, fault_time=0.0, dT=0.1, state=REST, substeps=1):
    states = [state]
    for i in range(n):
        state = step(state, a_p, a_s, i * dT, dT, PlantConditions(substeps, failed, fault_time), P)
        states.append(state)
    return np.array(states)


def test_both_thrusters_before_fault_time_one_after():
    t1 = 20.0
    traj = run(40.0, 40.0, 400, failed=FAILED_STARBOARD, fault_time=t1)
    before, after = traj[: int(t1 / 0.1) + 1], traj[int(t1 / 0.1) + 2 :]
    # equal thrust on both sides: straight ahead, no yaw, F = 2 K |a| a
    assert np.all(before[:, 5] == 0.0) and np.all(before[:, 1] == 0.0)
    assert before[1, 3] == pytest.approx(0.1 * 2 * P.K * 40.0**2 / P.m_u)
    # starboard gone: positive torque tau = L F_p turns the vehicle
    assert np.all(after[:, 5] > 0.0)
    # and the surge force is halved at once
    u_dot = (traj[int(t1 / 0.1) + 2, 3] - traj[int(t1 / 0.1) + 1, 3]) / 0.1
    u, r, v = traj[int(t1 / 0.1) + 1, [3, 5, 4]]
    D_u = -P.X_u - P.X_uu * abs(u)
    assert u_dot == pytest.approx((P.K * 1600 + P.m_v * v * r - D_u * u) / P.m_u)


def test_failed_port_mirrors_failed_starboard():
    starboard = run(40.0, 0.0, 500, failed=FAILED_STARBOARD)
    port = run(0.0, 40.0, 500, failed=FAILED_PORT)
    assert port[:, [0, 3]] == pytest.approx(starboard[:, [0, 3]], rel=1e-13, abs=1e-13)
    assert port[:, [1, 2, 4, 5]] == pytest.approx(-starboard[:, [1, 2, 4, 5]], rel=1e-13, abs=1e-13)


def test_commands_are_saturated_and_failed_thruster_ignored():
    assert applied_commands(90.0, -90.0, FAILED_NONE, 0.0, 0.0, P) == (60.0, -60.0)
    assert applied_commands(30.0, 30.0, FAILED_STARBOARD, 5.0, 4.9, P) == (30.0, 30.0)
    assert applied_commands(30.0, 30.0, FAILED_STARBOARD, 5.0, 5.0, P) == (30.0, 0.0)
    assert applied_commands(30.0, 30.0, FAILED_PORT, 5.0, 5.0, P) == (0.0, 30.0)


def test_equations_8_to_10_and_current():
    x_dot, y_dot, psi_dot, u_dot, v_dot, r_dot = derivatives(1.0, 2.0, 0.4, 0.3, -0.1, 0.2, 5.0, 0.7, 0.01, -0.03, P)
    assert x_dot == pytest.approx(0.3 * math.cos(0.4) + 0.1 * math.sin(0.4) + 0.01)
    assert y_dot == pytest.approx(0.3 * math.sin(0.4) - 0.1 * math.cos(0.4) - 0.03)
    assert psi_dot == 0.2
    assert P.m_u * u_dot - P.m_v * (-0.1) * 0.2 + (-P.X_u - P.X_uu * 0.3) * 0.3 == pytest.approx(5.0)
    assert P.m_v * v_dot + P.m_u * 0.3 * 0.2 + (-P.Y_v - P.Y_vv * 0.1) * (-0.1) == pytest.approx(0.0, abs=1e-15)
    assert P.m_r * r_dot - (P.m_u - P.m_v) * 0.3 * (-0.1) + (-P.N_r - P.N_rr * 0.2) * 0.2 == pytest.approx(0.7)


def test_substeps_converge_to_the_continuous_solution():
    coarse = run(50.0, 0.0, 100, failed=FAILED_STARBOARD, substeps=1)[-1]
    fine = run(50.0, 0.0, 100, failed=FAILED_STARBOARD, substeps=10)[-1]
    finer = run(50.0, 0.0, 100, failed=FAILED_STARBOARD, substeps=100)[-1]
    # Euler is first order: ten times finer, about ten times closer
    assert np.linalg.norm(fine - finer) < 0.2 * np.linalg.norm(coarse - finer)
