"""SwitchingHoming FMU: the switching reference law of model.py (eqs. 35-36) behind FMI ports."""

from .model import SwitchingParams, switching_law
from ..homing_ports import HOMING_PORTS
from ...fmi_slave import PARAMETER, Port
from ...fmi_slave import CheckedSlave as Fmi2Slave

_S = SwitchingParams()


class SwitchingHoming(Fmi2Slave):
    description = "Switching homing law for a MEDUSA with one stern thruster (Chaos et al. 2022; Cerrada et al. 2024, eqs. 35-36)"
    ports = HOMING_PORTS + (
        Port("a0", PARAMETER, "%", "constant command term a0 (Table 2)", _S.a0),
        Port("da", PARAMETER, "%", "switching amplitude (Table 2)", _S.da, min=0.0),
        Port("dpsi", PARAMETER, "rad", "angle correction (Table 2: -63 deg)", _S.dpsi),
    )

    def output(self, name):
        a_port, a_starboard = switching_law(
            self.x, self.y, self.psi, (self.a0, self.da, self.dpsi), self.x_r, self.y_r,
            self.a_min, self.a_max, self.failed_thruster,
        )
        return float(a_port if name == "a_port" else a_starboard)
