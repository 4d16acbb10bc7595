"""TortugaAllocation FMU: f = T+ tau with attenuation compensation and saturation (model.py)."""


from .model import VECTORED, TortugaParams, allocate
from ...fmi_slave import CheckedSlave, INPUT, OUTPUT, Port, parameter_ports
from ...terminals import TORTUGA_STEERING

_ALL_INPUTS = ("tau_x", "tau_y", "tau_n", "alpha_1", "alpha_2", "alpha_3", "alpha_4")


class TortugaAllocation(CheckedSlave):
    description = "Tortuga thrust allocation f = T+ tau (eq. 13) with interaction compensation and saturation"
    terminals = (TORTUGA_STEERING,)
    ports = (
        Port("tau_x", INPUT, "N", "demanded surge force"),
        Port("tau_y", INPUT, "N", "demanded sway force"),
        Port("tau_n", INPUT, "N.m", "demanded yaw moment"),
        *(Port(f"alpha_{i}", INPUT, "rad", f"steering angle of thruster T{i}", s)
          for i, s in zip(range(1, 5), VECTORED)),
        *(Port(f"f_{i}", OUTPUT, "N", f"thrust command of T{i} (before attenuation)", depends_on=_ALL_INPUTS)
          for i in range(1, 5)),
        Port("F_x", OUTPUT, "N", "realised surge force, attenuated", depends_on=_ALL_INPUTS),
        Port("F_y", OUTPUT, "N", "realised sway force, attenuated", depends_on=_ALL_INPUTS),
        Port("N_z", OUTPUT, "N.m", "realised yaw moment, attenuated", depends_on=_ALL_INPUTS),
    ) + parameter_ports(TortugaParams)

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
