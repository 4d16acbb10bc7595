"""SwitchingHoming FMU: the switching reference law of model.py (eqs. 35-36) behind FMI ports."""

from controllers.switching_homing.model import SwitchingParams, switching_law
from fmus.medusa_plant.model import FAILED_PORT, FAILED_STARBOARD
from seacosim.fmi_slave import INPUT, OUTPUT, PARAMETER, Port
from seacosim.fmi_slave import CheckedSlave as Fmi2Slave

_S = SwitchingParams()


class SwitchingHoming(Fmi2Slave):
    description = "Switching homing law for a MEDUSA with one stern thruster (Chaos et al. 2022; Cerrada et al. 2024, eqs. 35-36)"
    ports = (
        Port("x", INPUT, "m", "vehicle position along x"),
        Port("y", INPUT, "m", "vehicle position along y"),
        Port("psi", INPUT, "rad", "vehicle heading"),
        Port("a_port", OUTPUT, "%", "portside thruster command", depends_on=("x", "y", "psi")),
        Port("a_starboard", OUTPUT, "%", "starboard thruster command", depends_on=("x", "y", "psi")),
        Port("x_r", PARAMETER, "m", "recovery point x"),
        Port("y_r", PARAMETER, "m", "recovery point y"),
        Port("failed_thruster", PARAMETER, "", "failed stern thruster: 1 starboard (drive port), 2 port", 1,
             min=FAILED_STARBOARD, max=FAILED_PORT, integer=True),
        Port("a_min", PARAMETER, "%", "lower command bound", -60.0, min=-100.0, max=100.0),
        Port("a_max", PARAMETER, "%", "upper command bound", 60.0, min=-100.0, max=100.0),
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
