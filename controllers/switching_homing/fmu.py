"""SwitchingHoming FMU: the switching reference law of model.py (eqs. 35-36) behind FMI ports."""

from seacosim.controllers.switching_homing.model import SwitchingParams, switching_law
from seacosim.connectors import MEDUSA_HOMING
from seacosim.controllers.homing_ports import homing_ports
from seacosim.fmi_slave import CheckedSlave, parameter_ports


class SwitchingHoming(CheckedSlave):
    description = "Switching homing law for a MEDUSA with one stern thruster (Chaos et al. 2022; Cerrada et al. 2024, eqs. 35-36)"
    terminals = (MEDUSA_HOMING,)
    ports = homing_ports() + parameter_ports(SwitchingParams)

    def output(self, name):
        a_port, a_starboard = switching_law(
            self.x, self.y, self.psi, self.values_of(SwitchingParams), self.x_r, self.y_r,
            self.a_min, self.a_max, self.failed_thruster,
        )
        return float(a_port if name == "a_port" else a_starboard)
