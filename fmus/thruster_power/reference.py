"""ThrusterPower's reference result: P, I and n over the command range at u = 0.3 m/s, r = 0.1 rad/s."""

import numpy as np

from seacosim.fmus.thruster_power.model import PowerParams, blade_angle_terms, motor_current, propeller_speed, thruster_power
from seacosim.reference_results import Sweep

U, R = 0.3, 0.1


def expected(a):
    p = PowerParams()
    angles = blade_angle_terms(p)
    return (p.P_p + thruster_power(a, U, R, p.l_y, p, angles), motor_current(a, U, R, p.l_y, p, angles),
            propeller_speed(a, p.n_max)[0])


REFERENCE = Sweep(label="a", points=tuple(np.arange(-60.0, 60.1, 5.0)), inputs=lambda a: {"a": a, "u": U, "r": R},
                  outputs=("P", "I", "n"), columns=("P", "I", "n"), model=expected)
