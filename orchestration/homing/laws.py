"""The homing laws of the study by name, one registry for the plain-Python path and the batch
engine: each law's function, law(x, y, psi, coeffs, x_r, y_r, a_min, a_max, failed_thruster)
-> (a_port, a_starboard), and how its coefficient vector is made."""

from typing import Callable, NamedTuple

import numpy as np

from seacosim.controllers.fourier_homing.coefficients import TABLE_B8, theta_for_lambda
from seacosim.controllers.fourier_homing.model import N_COEFFICIENTS, fourier_law
from seacosim.controllers.switching_homing.model import SwitchingParams, switching_law


class HomingLaw(NamedTuple):
    function: Callable
    n_coefficients: int


LAWS = {
    "fourier": HomingLaw(fourier_law, N_COEFFICIENTS),  # theta = b0, b1, c1, .., b5, c5 (eq. 25)
    "switching": HomingLaw(switching_law, len(SwitchingParams._fields)),  # a0, da, dpsi (eq. 36)
}


def homing_law(name):
    """The registered law `name`; ValueError naming the known ones."""
    if name not in LAWS:
        raise ValueError(f"law must be one of {sorted(LAWS)}, got {name!r}")
    return LAWS[name]


def law_coefficients(law, lam=None, table=TABLE_B8, switching=SwitchingParams()):
    """The coefficient vector of a named law: Table B.8's theta for lambda, or (a0, da, dpsi)."""
    homing_law(law)
    if law == "fourier":
        if lam is None:
            raise ValueError("lambda is required for the fourier law")
        return theta_for_lambda(lam, table)
    return np.array(switching, dtype=float)
