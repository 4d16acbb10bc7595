"""Symmetries of the homing problem: rotation about the recovery point, and the mirror case."""

import numpy as np
import pytest

from seacosim.conventions import FAILED_PORT
from seacosim.fmus.medusa_plant.model import PlantConditions
from seacosim.orchestration.homing.closed_loop import HomingSetup
from seacosim.orchestration.homing.laws import law_coefficients
from seacosim.orchestration.homing.runs import simulate_one
from seacosim.orchestration.homing.batch import simulate_batch


def rotated(ic, phi, x_r=0.0, y_r=0.0):
    c, s = np.cos(phi), np.sin(phi)
    dx, dy = ic[0] - x_r, ic[1] - y_r
    return np.array([x_r + c * dx - s * dy, y_r + s * dx + c * dy, ic[2] + phi, *ic[3:]])


@pytest.mark.parametrize("law, lam", [("fourier", 0.05), ("fourier", 0.95), ("switching", None)])
def test_rotation_about_recovery_point_leaves_costs_unchanged(law, lam, chi0w):
    setup = HomingSetup(x_r=12.0, y_r=-7.0)
    ic = chi0w + [12.0, -7.0, 0, 0, 0, 0]
    phis = np.linspace(0.0, 2 * np.pi, 7)[1:-1]
    out = simulate_batch(law, [rotated(ic, phi, 12.0, -7.0) for phi in [0.0, *phis]], law_coefficients(law, lam), setup=setup)
    for row in out[1:]:
        assert row[:2] == pytest.approx(out[0, :2], rel=1e-9)


@pytest.mark.parametrize("law, lam", [("fourier", 0.50), ("switching", None)])
def test_failed_portside_mirrors_failed_starboard(law, lam, chi0w):
    coeffs = law_coefficients(law, lam)
    costs, starboard = simulate_one(law, chi0w, coeffs, setup=HomingSetup(n_steps=6000))
    mirror_ic = chi0w * [1, -1, -1, 1, -1, -1]
    mirror_costs, port = simulate_one(law, mirror_ic, coeffs, setup=HomingSetup(n_steps=6000, conditions=PlantConditions(failed_thruster=FAILED_PORT)))
    # columns: time x y psi u v r a_port a_starboard P E
    assert port[:, [1, 4]] == pytest.approx(starboard[:, [1, 4]], rel=1e-9, abs=1e-9)
    assert port[:, [2, 3, 5, 6]] == pytest.approx(-starboard[:, [2, 3, 5, 6]], rel=1e-9, abs=1e-9)
    assert port[:, 8] == pytest.approx(starboard[:, 7], rel=1e-9, abs=1e-9)
    assert np.all(port[:, 7] == 0.0) and np.all(starboard[:, 8] == 0.0)
    assert mirror_costs == pytest.approx(costs, rel=1e-9)
