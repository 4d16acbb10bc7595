"""Fourier-series homing law for a MEDUSA with one failed stern thruster (paper 1, eqs. 23-26).

a = sat(h(alpha)), h(alpha) = b0/2 + sum_{j=1..N} (b_j cos(j alpha) + c_j sin(j alpha)), N = 5,
theta = [b0, b1, c1, ..., b5, c5] (Table B.8's column order). With the starboard thruster failed
the law drives the portside one; with the portside failed it drives the starboard one with
h(-alpha) (section 2.2.1). The harmonics come from cos(alpha), sin(alpha) by the angle-addition
recurrence, so a step needs no trigonometric call of its own.
"""


from seacosim.controllers.bearing import bearing_cos_sin
from seacosim.conventions import FAILED_PORT, FAILED_STARBOARD, saturate
from seacosim.jit import jitable

N_HARMONICS = 5
N_COEFFICIENTS = 1 + 2 * N_HARMONICS


@jitable
def fourier_series(cos_a, sin_a, theta):
    """h(alpha, theta), eq. 25, from cos(alpha) and sin(alpha)."""
    h = theta[0] / 2.0
    c_j = cos_a
    s_j = sin_a
    for j in range(1, (len(theta) - 1) // 2 + 1):
        h = h + theta[2 * j - 1] * c_j + theta[2 * j] * s_j
        c_j, s_j = c_j * cos_a - s_j * sin_a, s_j * cos_a + c_j * sin_a
    return h


@jitable
def fourier_law(x, y, psi, theta, x_r, y_r, a_min, a_max, failed_thruster):
    """(a_port, a_starboard), eqs. 23-26; the failed thruster's command is 0."""
    cos_a, sin_a = bearing_cos_sin(x, y, psi, x_r, y_r)
    # mirror case: h(-alpha) for the starboard thruster
    sign = 1.0 - 2.0 * (failed_thruster == FAILED_PORT)
    a = saturate(fourier_series(cos_a, sign * sin_a, theta), a_min, a_max)
    return a * (failed_thruster == FAILED_STARBOARD), a * (failed_thruster == FAILED_PORT)
