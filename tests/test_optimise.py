"""The GA design of the Fourier law (paper 1, eq. 22): elitism, seeding, checkpoints, the table
it writes and FourierHoming.fmu reading it."""

import numpy as np
import pytest

from seacosim.controllers.fourier_homing.coefficients import load_table, theta_for_lambda, write_table
from seacosim.orchestration.homing.batch import simulate_batch
from seacosim.orchestration.homing.runs import CHI0_WORST
from seacosim.orchestration.homing.metrics import standardised_costs
from seacosim.orchestration.homing.design import GASettings, j_max, optimise, sample_initial_conditions


def test_initial_conditions_follow_section_4_1():
    ics = sample_initial_conditions(100, 2024)
    assert ics.shape == (100, 6) and np.all(ics[:, [1, 3, 4, 5]] == 0.0)
    assert 0 <= ics[:, 0].min() and ics[:, 0].max() <= 100 and 0 <= ics[:, 2].min() and ics[:, 2].max() <= 2 * np.pi
    assert np.array_equal(ics, sample_initial_conditions(100, 2024))


def test_j_max_is_the_worst_total_cost():
    ics = sample_initial_conditions(5, 1)
    theta = theta_for_lambda(0.5)
    out = simulate_batch("fourier", ics, theta)
    assert j_max(theta, 0.5, ics)[0] == pytest.approx(np.max(0.5 * out[:, 0] + 0.5 * out[:, 1]), rel=1e-12)


@pytest.mark.parametrize("lam", [0.05, 0.50, 0.95])
def test_seeded_with_table_b8_the_optimiser_never_ends_worse(lam):
    settings = GASettings(lam=lam, population=10, generations=3, n_ics=100)
    result = optimise(settings, seed_theta=theta_for_lambda(lam), progress=lambda _: None)
    J_ISE, J_E = simulate_batch("fourier", CHI0_WORST, result.theta)[0, :2]
    std = standardised_costs(J_ISE, J_E, lam)
    print(f"\nlambda {lam}: J_max seed {result.seed_J_max:.6g} -> {result.J_max:.6g}; from chi0w J_ISE(std) "
          f"{std['J_ISE_std']:.3f}, J_E(std) {std['J_E_std']:.3f}, J_Tot(std) {std['J_Tot_std']:.3f}")
    assert result.J_max <= result.seed_J_max


def test_from_random_theta_the_best_decreases_monotonically():
    result = optimise(GASettings(lam=0.5, population=12, generations=6, n_ics=10, seed=3), progress=lambda _: None)
    assert len(result.history) == 6
    assert all(b <= a for a, b in zip(result.history, result.history[1:]))
    assert result.history[-1] < result.history[0]


def test_a_resumed_run_equals_an_uninterrupted_one(tmp_path):
    settings = GASettings(lam=0.5, population=8, generations=4, n_ics=8, seed=5)
    whole = optimise(settings, progress=lambda _: None)
    checkpoint = tmp_path / "ga.ckpt"
    optimise(settings._replace(generations=2), checkpoint=checkpoint, progress=lambda _: None)
    resumed = optimise(settings, checkpoint=checkpoint, progress=lambda _: None)
    assert resumed.history == whole.history and np.array_equal(resumed.theta, whole.theta)
    with pytest.raises(ValueError, match="belongs to another run"):
        optimise(settings._replace(lam=0.6), checkpoint=checkpoint, progress=lambda _: None)


def test_fourier_fmu_reads_a_written_coefficient_table(tmp_path, fmu_dir):
    from seacosim.orchestration.homing.results import run_homing_system

    theta = theta_for_lambda(0.5) * np.linspace(0.97, 1.03, 11)
    table = tmp_path / "theta.csv"
    write_table(table, {0.42: theta}, comment="test")
    assert load_table(table)[0.42] == pytest.approx(theta, rel=1e-6)
    cosim = run_homing_system("medusa_fourier", [f"Controller.coefficients_file={table}", "Controller.lambda=0.42"],
                              fmu_dir=fmu_dir)
    batch = simulate_batch("fourier", CHI0_WORST, load_table(table)[0.42])[0]
    assert cosim["J_ISE"] == pytest.approx(batch[0], rel=1e-9) and cosim["J_E"] == pytest.approx(batch[1], rel=1e-9)


def test_cli_optimise_writes_a_table(tmp_path):
    from seacosim.cli import main

    output = tmp_path / "coefficients.csv"
    assert main(["optimise", "--lambda", "0.5", "--generations", "1", "--population", "4", "--ics", "3",
                 "--seed-theta", "b8", "--checkpoint", str(tmp_path / "c.ckpt"), "--output", str(output)]) == 0
    assert list(load_table(output)) == [0.5]
    assert main(["optimise", "--lambda", "0.5", "--seed-theta", "1,2,3"]) == 2
