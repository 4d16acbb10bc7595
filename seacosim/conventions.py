"""Conventions every component shares at the FMI boundary (DESIGN.md): failure codes and the
command saturation of paper 1 (eqs. 17, 26)."""

from typing import NamedTuple

import numpy as np

from seacosim.jit import jitable
from seacosim.parameters import param

# failed_thruster codes
FAILED_NONE = 0
FAILED_STARBOARD = 1
FAILED_PORT = 2

# Euler sub-steps per communication step of the plants: bounded so that a mistyped value cannot
# stall a host (10^4 sub-steps of MEDUSA's 0.1 s step are 10 us each, far finer than it needs)
MAX_SUBSTEPS = 10000
# steps of one run, for the master and the homing loops: about a day of the master's steps, so
# that a mistyped stop time or step is refused instead of running for ever
MAX_STEPS = 1e9


@jitable
def saturate(a, a_min, a_max):
    """Clamp a command to [a_min, a_max] (eqs. 17 and 26)."""
    return np.minimum(a_max, np.maximum(a_min, a))


# the plants' explicit Euler sub-steps per communication step
SUBSTEPS = param("", "explicit Euler sub-steps per communication step", min=1, max=MAX_SUBSTEPS, integer=True)


class Substeps(NamedTuple):
    substeps: SUBSTEPS = 1


# the command bounds of eq. 17, which a plant's parameters and a homing law's share
A_MIN = param("%", "lower command bound (eq. 17)", min=-100.0, max=100.0)
A_MAX = param("%", "upper command bound (eq. 17)", min=-100.0, max=100.0)
A_LIMIT = 60.0  # %, paper 1 Table 2


class CommandBounds(NamedTuple):
    a_min: A_MIN = -A_LIMIT
    a_max: A_MAX = A_LIMIT


@jitable
def wrap(angle):
    """Angle to (-pi, pi]."""
    return angle - 2.0 * np.pi * np.floor((angle + np.pi) / (2.0 * np.pi))
