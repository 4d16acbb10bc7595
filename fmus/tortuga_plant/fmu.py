"""TortugaPlant FMU: the horizontal 3-DOF Tortuga model of model.py behind FMI ports."""

from seacosim.fmus.tortuga_plant.model import TortugaPlantParams, step
from seacosim.conventions import Substeps
from seacosim.connectors import BODY_FORCE, CURRENT, POSITION, VELOCITY, inputs, outputs
from seacosim.fmi_slave import CheckedSlave, parameter_ports



class TortugaPlant(CheckedSlave):
    description = "Tortuga ROV, horizontal 3-DOF dynamics M nu_dot + D(nu) nu = tau (assumed parameters)"
    ports = (
        *inputs(BODY_FORCE + CURRENT),
        *outputs(POSITION + VELOCITY),
    ) + parameter_ports(Substeps) + parameter_ports(TortugaPlantParams)

    def advance(self, t, h):
        params = self.values_of(TortugaPlantParams)
        self.x, self.y, self.psi, self.u, self.v, self.r = map(float, step(
            (self.x, self.y, self.psi, self.u, self.v, self.r), self.F_x, self.F_y, self.N_z,
            self.current_x, self.current_y, h, self.substeps, params))
