"""Tortuga allocation model: configuration matrix, Gramian, interaction, allocation."""

import control
import numpy as np
import pytest

from seacosim.fmus.tortuga_allocation.model import (
    VECTORED,
    TortugaParams,
    allocate,
    allocated_speed,
    attenuations,
    configuration_matrix,
    gaussian,
    gramian_closed_form,
    manoeuvrability,
    max_speed,
    positions,
    problem_gradients,
    tandem_angles,
    torque,
)

P = TortugaParams()
RNG = np.random.default_rng(7)


@pytest.mark.parametrize("alpha", [RNG.uniform(-np.pi, np.pi, 4) for _ in range(4)] + [VECTORED])
def test_gramian_closed_form_equals_python_control(alpha):
    at = attenuations(alpha, P)
    A = -np.diag([P.D_u / P.m_u, P.D_v / P.m_v, P.D_r / P.I_z])
    B = np.diag([1 / P.m_u, 1 / P.m_v, 1 / P.I_z]) @ (configuration_matrix(alpha, P) * at)
    W = control.gram(control.ss(A, B, np.eye(3), np.zeros((3, 4))), "c")
    assert gramian_closed_form(alpha, at, P) == pytest.approx(W, rel=1e-9, abs=1e-15)


def test_moment_row_is_the_torque_of_the_thrusts():
    alpha = RNG.uniform(-np.pi, np.pi, 4)
    f = RNG.uniform(-40, 40, 4)
    x, y = positions(P)
    # the moment of force f_i (cos alpha_i, sin alpha_i) at (x_i, y_i) is x F_y - y F_x
    assert (configuration_matrix(alpha, P) @ f)[2] == pytest.approx(np.sum(x * f * np.sin(alpha) - y * f * np.cos(alpha)))


def test_gaussian_is_5_percent_at_delta():
    assert gaussian(P.delta, P.delta) == pytest.approx(0.05)
    assert gaussian(0.0, P.delta) == 1.0


def test_tandem_interaction_attenuates_the_downstream_thruster():
    theta = tandem_angles(P)[0, 1]  # from T1 towards T2
    alpha = np.array([theta, theta, 0.0, 0.0])
    at = attenuations(alpha, TortugaParams(max_at_hull=0.0))
    assert at[0] == pytest.approx(1 - P.max_at, abs=1e-3)  # T1 blown by T2's jet
    assert at[1] > 0.99


def test_allocation_realises_tau_compensating_attenuation():
    alpha = np.deg2rad([30.0, -20.0, 60.0, -50.0])
    tau = np.array([20.0, 5.0, 1.0])
    f, realised = allocate(tau, alpha, P)
    assert realised == pytest.approx(tau, rel=1e-9)
    assert np.all(np.abs(f) <= P.f_max)
    f, realised = allocate(tau * 100, alpha, P)  # saturated: scaled, direction kept
    assert np.max(np.abs(f)) == pytest.approx(P.f_max)
    assert realised / np.linalg.norm(realised) == pytest.approx(tau / np.linalg.norm(tau), rel=1e-9)


def test_rho_is_tan_p_for_table_1_layout():
    p = TortugaParams(max_at=0.0, max_at_hull=0.0)
    alpha = np.deg2rad([20.0, -20.0, 20.0, -20.0])
    assert manoeuvrability(alpha, attenuations(alpha, p), 0.0, p) == pytest.approx(np.tan(np.deg2rad(20)))
    assert abs(torque(alpha, attenuations(alpha, p), p)) < 1e-12


def test_analytic_gradients_match_finite_differences():
    from seacosim.controllers.tortuga_steering.online import evaluate

    for _ in range(5):
        alpha, beta = RNG.uniform(-3, 3, 4), RNG.uniform(-3, 3)
        grads = problem_gradients(alpha, beta, P)
        h = 1e-6
        for k, grad in zip((0, 1, 3), (grads[0], grads[1], grads[2])):
            def q(a):
                v, c = evaluate(a, beta, 0.5, P)
                return (v, c[0], c[2])[(0, 1, 3).index(k)]
            numeric = np.array([(q(alpha + h * e) - q(alpha - h * e)) / (2 * h) for e in np.eye(4)])
            assert grad == pytest.approx(numeric, rel=1e-5, abs=1e-9)


def test_vectored_reference_speeds():
    p = TortugaParams(max_at=0.0, max_at_hull=0.0)
    assert max_speed(VECTORED, 0.0, p) == pytest.approx(4 * np.cos(np.pi / 4) * p.f_max / p.D_u)
    assert allocated_speed(VECTORED, 0.0, p) == pytest.approx(max_speed(VECTORED, 0.0, p))
    assert allocated_speed(VECTORED, 0.7, P) <= max_speed(VECTORED, 0.7, P) + 1e-9


def test_attenuation_is_the_same_for_one_configuration_and_on_a_grid():
    alpha = RNG.uniform(-np.pi, np.pi, (300, 4))  # above the size where the grid path is taken
    on_grid = attenuations(alpha, P)
    assert np.array([attenuations(a, P) for a in alpha]) == pytest.approx(on_grid, rel=1e-14, abs=1e-15)


def test_paper_gain_is_full_power_speed_over_the_vectored_layouts():
    from seacosim.fmus.tortuga_allocation.model import VECTORED, gain_over_vectored, max_speed, vectored_full_power_speed

    bare = TortugaParams(max_at=0.0, max_at_hull=0.0)  # no interaction, D_u = D_v
    for p_deg in (12.0, 31.0, 45.0):
        alpha = np.deg2rad([p_deg, -p_deg, p_deg, -p_deg])
        assert gain_over_vectored(alpha, 0.0, bare).paper == pytest.approx(np.cos(np.deg2rad(p_deg)) / np.cos(np.pi / 4) - 1)
    p = TortugaParams()
    assert gain_over_vectored(VECTORED, 0.0, p).paper == pytest.approx(0.0, abs=1e-12)
    for beta_deg in (0.0, 20.0, 50.0, 90.0):
        beta = np.deg2rad(beta_deg)
        # at full power, free of the exact-direction and torque constraints: never below the linear programme
        assert vectored_full_power_speed(beta, p) >= max_speed(VECTORED, beta, p) - 1e-9
        gains = gain_over_vectored(np.deg2rad([60.0, 40.0, 60.0, 40.0]), beta, p)
        assert gains.paper <= gains.linear_programme + 1e-12


@pytest.mark.parametrize("reading, sign", [(1.0, 1.0), (2.0, -1.0)])
@pytest.mark.slow
def test_eq9_readings_of_rho(reading, sign):
    from seacosim.controllers.tortuga_steering.lut_search import best_configurations
    from seacosim.fmus.tortuga_allocation.model import attenuations, manoeuvrability, velocity_gain, velocity_gains

    p = TortugaParams(rho_reading=reading, D_v=80.0)
    alpha, beta = np.deg2rad([60.0, 20.0, 70.0, 10.0]), np.deg2rad(35.0)
    at = attenuations(alpha, p)
    gl_x, gl_y = np.sum(np.abs(at * np.sin(alpha))) / p.D_u, np.sum(np.abs(at * np.cos(alpha))) / p.D_v
    expected = abs(gl_x * np.cos(beta) + sign * gl_y * np.sin(beta)) / velocity_gain(*velocity_gains(alpha, at, p), beta)
    assert 0 < beta < np.pi / 2  # as printed there; |cos|, |sin| beyond
    assert manoeuvrability(alpha, at, beta, p) == pytest.approx(expected)
    # the brute force's kernel computes the same rho: it checks each winner with the model
    assert any(found is not None for found in best_configurations(beta, step_deg=5.0, p=p._replace(
        direction_tol=np.deg2rad(2.5))).values())
