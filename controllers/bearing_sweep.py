"""The homing laws' reference results: the port command over the bearing alpha, the vehicle on
the x axis 50 m from the recovery point at the origin, so alpha = psi (eq. 24 corrected)."""

import math

import numpy as np

from seacosim.reference_results import Sweep

DISTANCE = 50.0
ALPHA_DEG = tuple(np.arange(-180.0, 180.1, 5.0))


def bearing_sweep(law, coefficients, columns, instances=({},)):
    """The Sweep of `law(x, y, psi, coefficients, x_r, y_r, a_min, a_max, failed)` for each of
    `coefficients` (one per instance and column)."""
    def expected(alpha):
        return [law(DISTANCE, 0.0, math.radians(alpha), c, 0.0, 0.0, -60.0, 60.0, 1)[0] for c in coefficients]

    return Sweep(label="alpha_deg", points=ALPHA_DEG,
                 inputs=lambda alpha: {"x": DISTANCE, "y": 0.0, "psi": math.radians(alpha)},
                 outputs=("a_port",), columns=tuple(columns), model=expected, instances=tuple(instances))
