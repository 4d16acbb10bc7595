"""SwitchingHoming's reference result: the law with its default parameters over the bearing."""

import numpy as np

from seacosim.controllers.bearing_sweep import bearing_sweep
from seacosim.controllers.switching_homing.model import SwitchingParams, switching_law

REFERENCE = bearing_sweep(switching_law, [np.array(SwitchingParams())], ["a_port"])
