"""The compiled batch engine, numpy vectorised over trajectories and the plain-Python reference
path are one function (closed_loop.make_simulator) run three ways: they must agree."""

import numpy as np
import pytest

from seacosim.orchestration.homing.batch import BLOCK, simulate_batch
from seacosim.orchestration.homing.closed_loop import HomingSetup, make_simulator
from seacosim.orchestration.homing.laws import LAWS, law_coefficients
from seacosim.orchestration.homing.runs import simulate_one
from seacosim.conventions import FAILED_NONE, FAILED_PORT, FAILED_STARBOARD
from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions
from seacosim.fmus.thruster_power.model import PowerParams

RUNS = [("switching", None), ("fourier", 0.05), ("fourier", 0.50), ("fourier", 0.95)]


def random_ics(n, seed):
    rng = np.random.default_rng(seed)
    ic = np.zeros((n, 6))
    ic[:, 0] = 100 * rng.random(n)  # section 4.1's sampling
    ic[:, 2] = 2 * np.pi * rng.random(n)
    return ic


@pytest.mark.parametrize("law, lam", [RUNS[0], RUNS[1], *(pytest.param(*run, marks=pytest.mark.slow) for run in RUNS[2:])])
def test_batch_equals_reference_path(law, lam, chi0w):
    coeffs = law_coefficients(law, lam)
    ics = np.vstack([chi0w, random_ics(BLOCK + 2, seed=1)])  # two blocks, the second partial
    batch = simulate_batch(law, ics, coeffs)
    checked = [0, 1, BLOCK - 1, BLOCK, BLOCK + 2]  # both ends of each block
    for ic, row in zip(ics[checked], batch[checked]):
        reference, _ = simulate_one(law, ic, coeffs, record=False)
        assert row[:2] == pytest.approx(reference[:2], rel=1e-9)
        assert tuple(row[2:]) == reference[2:]


@pytest.mark.parametrize("failed, fault_time", [(FAILED_NONE, 0.0), (FAILED_STARBOARD, 0.0), (FAILED_PORT, 50.0),
                                               (FAILED_STARBOARD, 30.05)])
def test_batch_equals_reference_path_whichever_thruster_fails_and_when(failed, fault_time, chi0w):
    """The kernel costs each sample with the thrusters working at its time as constants (one
    loop each): before and after a fault mid-run, and with none, it gives the reference path's costs."""
    setup = HomingSetup(n_steps=1200, conditions=PlantConditions(failed_thruster=failed, fault_time=fault_time))
    coeffs = law_coefficients("fourier", 0.05)
    ics = np.vstack([chi0w, random_ics(3, seed=2)])
    batch = simulate_batch("fourier", ics, coeffs, setup=setup)
    for ic, row in zip(ics, batch):
        reference, _ = simulate_one("fourier", ic, coeffs, setup=setup, record=False)
        assert row[:2] == pytest.approx(reference[:2], rel=1e-12)
        assert tuple(row[2:]) == reference[2:]


def test_per_trajectory_coefficients(chi0w, table_b8):
    lams = sorted(table_b8)
    batch = simulate_batch("fourier", chi0w, [table_b8[lam] for lam in lams])
    one_by_one = [simulate_batch("fourier", chi0w, table_b8[lam])[0] for lam in (lams[0], lams[-1])]
    assert batch[0] == pytest.approx(one_by_one[0], rel=1e-15)
    assert batch[-1] == pytest.approx(one_by_one[1], rel=1e-15)
    assert len(set(batch[:, 0])) > 10  # the rows really differ


def test_numpy_vectorised_path_equals_reference(table_b8):
    ics = random_ics(5, seed=2)
    setup = HomingSetup(n_steps=3000)
    simulate = make_simulator(LAWS["fourier"].function)
    vectorised = simulate(tuple(ics.T), table_b8[0.5], setup, MedusaParams(), PowerParams(), np.empty((0, 11)))
    for k, ic in enumerate(ics):
        reference, _ = simulate_one("fourier", ic, table_b8[0.5], setup=setup, record=False)
        assert [v[k] for v in vectorised[:2]] == pytest.approx(reference[:2], rel=1e-12)


def test_recorded_trajectory_is_consistent(chi0w, table_b8):
    setup = HomingSetup(n_steps=500)
    costs, traj = simulate_one("fourier", chi0w, table_b8[0.05], setup=setup)
    assert traj.shape == (501, 11)
    assert traj[0, 1:7] == pytest.approx(chi0w)
    assert traj[:, 0] == pytest.approx(np.arange(501) * 0.1)
    # J_E is the left Riemann sum of P (eq. 21), J_ISE that of the squared distance (eq. 20)
    assert costs[1] == pytest.approx(np.sum(traj[:-1, 9]) * 0.1, rel=1e-12)
    assert costs[0] == pytest.approx(np.sum(traj[:-1, 1] ** 2 + traj[:-1, 2] ** 2) * 0.1, rel=1e-12)
    assert traj[-1, 10] == pytest.approx(costs[1], rel=1e-12)


@pytest.mark.parametrize("setup, plant", [(HomingSetup(dT=5.0, n_steps=320), MedusaParams()),
                                          (HomingSetup(n_steps=2000), MedusaParams(K=10.0))])
def test_a_diverging_run_ends_in_nan_costs_as_on_the_reference_path(setup, plant, chi0w):
    """The kernel is compiled with every fast-math flag (no NaN or inf assumed, for SVML's faster
    sin/cos); a run that diverges (Euler at 5 s, a thrust 2800 times the paper's) must still end in
    NaN costs, never in finite numbers that read as a result."""
    coeffs = law_coefficients("fourier", 0.5)
    batch = simulate_batch("fourier", chi0w, coeffs, setup=setup, plant=plant)[0]
    with np.errstate(all="ignore"):  # the plain path overflows on the way, as it should
        reference, _ = simulate_one("fourier", chi0w, coeffs, setup=setup, plant=plant, record=False)
    assert not np.isfinite(reference[0]) and not np.isfinite(reference[1])
    assert np.isnan(batch[0]) and np.isnan(batch[1])
