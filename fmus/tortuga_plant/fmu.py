"""TortugaPlant FMU: the horizontal 3-DOF Tortuga model of model.py behind FMI ports."""

from .model import TortugaPlantParams, step
from ..plant_ports import CURRENT_INPUTS, POSE_OUTPUTS
from ...conventions import MAX_SUBSTEPS
from ...fmi_slave import CheckedSlave, INPUT, PARAMETER, Port, parameter_ports



class TortugaPlant(CheckedSlave):
    description = "Tortuga ROV, horizontal 3-DOF dynamics M nu_dot + D(nu) nu = tau (assumed parameters)"
    ports = (
        Port("F_x", INPUT, "N", "surge force in the body frame"),
        Port("F_y", INPUT, "N", "sway force in the body frame"),
        Port("N_z", INPUT, "N.m", "yaw moment"),
        *CURRENT_INPUTS,
        *POSE_OUTPUTS,
        Port("substeps", PARAMETER, "", "explicit Euler sub-steps per communication step", 1, min=1,
             max=MAX_SUBSTEPS, integer=True),
    ) + parameter_ports(TortugaPlantParams)

    def advance(self, t, h):
        params = self.values_of(TortugaPlantParams)
        self.x, self.y, self.psi, self.u, self.v, self.r = map(float, step(
            (self.x, self.y, self.psi, self.u, self.v, self.r), self.F_x, self.F_y, self.N_z,
            self.current_x, self.current_y, h, self.substeps, params))
