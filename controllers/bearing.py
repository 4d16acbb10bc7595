"""Relative bearing of the vehicle to the recovery point, shared by the homing laws.

Paper 1, eqs. 23-24 (and 35): psi_r is the direction of the line between the vehicle and
the recovery point X_r, alpha = psi - psi_r. Erratum (MODEL-NOTES, paper 1, item 1): as
printed, psi_r = atan2(y_r - y, x_r - x) makes every Table B.8 law diverge; the tables
follow psi_r = atan2(y - y_r, x - x_r), i.e. the printed alpha + pi. The switching law's
eq. 35 is right as printed: it uses -cos and -sin of the alpha returned here.

Only cos(alpha) and sin(alpha) are needed downstream, so they are built from cos/sin(psi)
and the unit vector to the vehicle, with no atan2 call.
"""

import numpy as np

from seacosim.jit import jitable


@jitable
def bearing_cos_sin(x, y, psi, x_r, y_r):
    """cos(alpha), sin(alpha) with alpha = psi - atan2(y - y_r, x - x_r) (eq. 24 corrected)."""
    dx = x - x_r
    dy = y - y_r
    dist = np.sqrt(dx * dx + dy * dy)
    # at the recovery point itself atan2(0, 0) = 0: the (dist == 0) terms give that direction
    safe = dist + (dist == 0.0)
    c_r = (dx + (dist == 0.0)) / safe
    s_r = dy / safe
    c = np.cos(psi)
    s = np.sin(psi)
    return c * c_r + s * s_r, s * c_r - c * s_r
