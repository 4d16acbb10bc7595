"""TortugaAllocation FMU: f = T+ tau with attenuation compensation and saturation (model.py)."""

import numpy as np

from .model import TortugaParams, allocate
from ...fmi_slave import INPUT, OUTPUT, PARAMETER, Port
from ...fmi_slave import CheckedSlave as Fmi2Slave

_P = TortugaParams()
_ALL_INPUTS = ("tau_x", "tau_y", "tau_n", "alpha_1", "alpha_2", "alpha_3", "alpha_4")
_UNITS = {"a": "m", "b": "m", "f_max": "N", "D_u": "kg/s", "D_v": "kg/s", "D_r": "kg.m2/s", "m_u": "kg",
          "m_v": "kg", "I_z": "kg.m2", "max_at": "1", "delta": "rad", "max_at_hull": "1", "delta_hull": "rad",
          "gamma_d": "N.m", "direction_tol": "rad"}
PARAMETER_PORTS = tuple(
    Port(name, PARAMETER, _UNITS[name], f"{name}: Tortuga model parameter (assumption, see README)",
         getattr(_P, name), min=0.0, max=(1.0 if name.startswith("max_at") else None))
    for name in TortugaParams._fields
)


class TortugaAllocation(Fmi2Slave):
    description = "Tortuga thrust allocation f = T+ tau (eq. 13) with interaction compensation and saturation"
    ports = (
        Port("tau_x", INPUT, "N", "demanded surge force"),
        Port("tau_y", INPUT, "N", "demanded sway force"),
        Port("tau_n", INPUT, "N.m", "demanded yaw moment"),
        *(Port(f"alpha_{i}", INPUT, "rad", f"steering angle of thruster T{i}", s)
          for i, s in zip(range(1, 5), np.deg2rad([45.0, -45.0, 45.0, -45.0]))),
        *(Port(f"f_{i}", OUTPUT, "N", f"thrust command of T{i} (before attenuation)", depends_on=_ALL_INPUTS)
          for i in range(1, 5)),
        Port("F_x", OUTPUT, "N", "realised surge force, attenuated", depends_on=_ALL_INPUTS),
        Port("F_y", OUTPUT, "N", "realised sway force, attenuated", depends_on=_ALL_INPUTS),
        Port("N_z", OUTPUT, "N.m", "realised yaw moment, attenuated", depends_on=_ALL_INPUTS),
    ) + PARAMETER_PORTS

    def output(self, name):
        params = self.values_of(TortugaParams)
        key = (self.tau_x, self.tau_y, self.tau_n, self.alpha_1, self.alpha_2, self.alpha_3, self.alpha_4, params)
        if getattr(self, "_key", None) != key:  # the seven outputs share one allocation
            alpha = [self.alpha_1, self.alpha_2, self.alpha_3, self.alpha_4]
            self._key, self._allocation = key, allocate([self.tau_x, self.tau_y, self.tau_n], alpha, params)
        f, realised = self._allocation
        if name.startswith("f_"):
            return float(f[int(name[2:]) - 1])
        return float(realised[("F_x", "F_y", "N_z").index(name)])
