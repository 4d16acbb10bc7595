"""TortugaAllocation FMU: f = T+ tau with attenuation compensation and saturation (model.py)."""


from seacosim.fmus.tortuga_allocation.model import VECTORED, TortugaParams, allocate
from seacosim.connectors import BODY_FORCE, DEMANDED_FORCE, STEERING, TORTUGA_STEERING, inputs, names, outputs
from seacosim.fmi_slave import CheckedSlave, OUTPUT, Port, parameter_ports

_ALL_INPUTS = names(DEMANDED_FORCE + STEERING)


class TortugaAllocation(CheckedSlave):
    description = "Tortuga thrust allocation f = T+ tau (eq. 13) with interaction compensation and saturation"
    terminals = (TORTUGA_STEERING,)
    ports = (
        *inputs(DEMANDED_FORCE),
        *inputs(STEERING, start=dict(zip(names(STEERING), VECTORED))),
        *(Port(f"f_{i}", OUTPUT, "N", f"thrust command of T{i} (before attenuation)", depends_on=_ALL_INPUTS)
          for i in range(1, 5)),
        *outputs(BODY_FORCE, depends_on=_ALL_INPUTS),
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
