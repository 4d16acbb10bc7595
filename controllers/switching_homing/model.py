"""Switching (reference) homing law of Chaos et al. 2022 (paper 1, eqs. 35-36).

a = a0 + da * sign(sin(psi + dpsi - psi_r)), psi_r = atan2(y_r - y, x_r - x), as printed.
psi - psi_r is the corrected alpha of controllers.bearing plus pi, so
sin(psi - psi_r + dpsi) = -(sin(alpha) cos(dpsi) + cos(alpha) sin(dpsi)).
With the portside thruster failed the starboard one is driven with alpha -> -alpha.
"""

from typing import NamedTuple

import numpy as np

from seacosim.controllers.bearing import bearing_cos_sin
from seacosim.conventions import FAILED_PORT, FAILED_STARBOARD, saturate
from seacosim.jit import jitable
from seacosim.parameters import param


class SwitchingParams(NamedTuple):
    """Reference law parameters, paper 1 Table 2."""

    a0: param("%", "constant command term a0 (Table 2)") = 45.0
    da: param("%", "switching amplitude (Table 2)", min=0.0) = 15.0
    dpsi: param("rad", "angle correction (Table 2: -63 deg)") = np.deg2rad(-63.0)


@jitable
def switching_law(x, y, psi, coeffs, x_r, y_r, a_min, a_max, failed_thruster):
    """(a_port, a_starboard), eqs. 35-36, coeffs = (a0, da, dpsi); the failed thruster's command is 0."""
    a0, da, dpsi = coeffs[0], coeffs[1], coeffs[2]
    cos_a, sin_a = bearing_cos_sin(x, y, psi, x_r, y_r)
    sin_a = sin_a * (1.0 - 2.0 * (failed_thruster == FAILED_PORT))
    a = saturate(a0 + da * np.sign(-(sin_a * np.cos(dpsi) + cos_a * np.sin(dpsi))), a_min, a_max)
    return a * (failed_thruster == FAILED_STARBOARD), a * (failed_thruster == FAILED_PORT)
