import math

import numpy as np
import pytest

from seacosim.controllers.fourier_homing.coefficients import load_table, theta_for_lambda, write_table
from seacosim.controllers.fourier_homing.model import fourier_law, fourier_series
from seacosim.conventions import FAILED_PORT, FAILED_STARBOARD


def literal_h(alpha, theta):
    """Eq. 25 as printed."""
    return theta[0] / 2 + sum(theta[2 * j - 1] * math.cos(j * alpha) + theta[2 * j] * math.sin(j * alpha) for j in range(1, 6))


def test_table_b8_ships_all_19_rows(table_b8):
    assert sorted(table_b8) == pytest.approx([round(0.05 * k, 2) for k in range(1, 20)])
    assert all(theta.shape == (11,) for theta in table_b8.values())
    assert table_b8[0.05][:3] == pytest.approx([100.53, 29.09, -12.70])
    assert table_b8[0.95][-1] == pytest.approx(-8.87)


@pytest.mark.parametrize("alpha", np.linspace(-7.0, 7.0, 29))
def test_harmonic_recurrence_equals_eq25(alpha, table_b8):
    theta = table_b8[0.50]
    assert fourier_series(math.cos(alpha), math.sin(alpha), theta) == pytest.approx(literal_h(alpha, theta), abs=1e-10)


def test_law_uses_corrected_bearing_and_saturates(table_b8):
    theta = table_b8[0.05]
    x, y, psi = 30.0, -40.0, 1.2
    alpha = psi - math.atan2(y, x)  # eq. 24 + pi (MODEL-NOTES item 1)
    a_p, a_s = fourier_law(x, y, psi, theta, 0.0, 0.0, -60.0, 60.0, FAILED_STARBOARD)
    assert a_s == 0.0
    assert a_p == pytest.approx(min(60.0, max(-60.0, literal_h(alpha, theta))), abs=1e-10)
    # failed portside: the starboard thruster gets h(-alpha)
    a_p, a_s = fourier_law(x, y, psi, theta, 0.0, 0.0, -60.0, 60.0, FAILED_PORT)
    assert a_p == 0.0
    assert a_s == pytest.approx(min(60.0, max(-60.0, literal_h(-alpha, theta))), abs=1e-10)
    # tight bounds are respected
    a_p, _ = fourier_law(x, y, psi, theta, 0.0, 0.0, 10.0, 20.0, FAILED_STARBOARD)
    assert 10.0 <= a_p <= 20.0


def test_unknown_lambda_is_refused_by_name():
    with pytest.raises(ValueError, match="lambda 0.33"):
        theta_for_lambda(0.33)


def test_written_table_reads_back(tmp_path, table_b8):
    path = tmp_path / "theta.csv"
    write_table(path, {0.05: table_b8[0.05], 0.5: table_b8[0.5]}, comment="test table")
    back = load_table(path)
    assert back[0.5] == pytest.approx(table_b8[0.5])
    assert sorted(back) == [0.05, 0.5]
