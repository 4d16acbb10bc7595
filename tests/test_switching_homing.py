import math

import numpy as np
import pytest

from seacosim.controllers.switching_homing.model import SwitchingParams, switching_law
from seacosim.conventions import FAILED_PORT, FAILED_STARBOARD

COEFFS = np.array(SwitchingParams())


@pytest.mark.parametrize("x, y, psi", [(70.26, 70.26, 5.14), (-30.0, 12.0, 0.3), (5.0, -80.0, -2.0), (1.0, 1.0, 3.0)])
def test_equals_eqs_35_36_as_printed(x, y, psi):
    a0, da, dpsi = SwitchingParams()
    psi_r = math.atan2(0.0 - y, 0.0 - x)  # eq. 35
    expected = a0 + da * np.sign(math.sin(psi + dpsi - psi_r))  # eq. 36
    a_p, a_s = switching_law(x, y, psi, COEFFS, 0.0, 0.0, -60.0, 60.0, FAILED_STARBOARD)
    assert (a_p, a_s) == (pytest.approx(expected), 0.0)
    assert a_p in (30.0, 60.0)


def test_failed_port_mirrors():
    a_p, a_s = switching_law(20.0, 10.0, 0.7, COEFFS, 0.0, 0.0, -60.0, 60.0, FAILED_STARBOARD)
    m_p, m_s = switching_law(20.0, -10.0, -0.7, COEFFS, 0.0, 0.0, -60.0, 60.0, FAILED_PORT)
    assert (m_p, m_s) == (0.0, a_p)
