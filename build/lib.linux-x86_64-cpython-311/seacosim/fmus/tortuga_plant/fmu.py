"""TortugaPlant FMU: the horizontal 3-DOF Tortuga model of model.py behind FMI ports."""

from .model import TortugaPlantParams, step
from ..plant_ports import CURRENT_INPUTS, POSE_OUTPUTS
from ...fmi_slave import INPUT, PARAMETER, Port
from ...fmi_slave import CheckedSlave as Fmi2Slave

_P = TortugaPlantParams()
_UNITS = {"m_u": "kg", "m_v": "kg", "I_z": "kg.m2", "D_u": "kg/s", "D_v": "kg/s", "D_r": "kg.m2/s",
          "D_uu": "kg/m", "D_vv": "kg/m", "D_rr": "kg.m2"}
PARAMETER_PORTS = tuple(
    Port(name, PARAMETER, _UNITS[name], f"{name} of M nu_dot + D(nu) nu = tau (assumption, see README)",
         getattr(_P, name), min=(1e-9 if name in ("m_u", "m_v", "I_z") else 0.0))
    for name in TortugaPlantParams._fields
)


class TortugaPlant(Fmi2Slave):
    description = "Tortuga ROV, horizontal 3-DOF dynamics M nu_dot + D(nu) nu = tau (assumed parameters)"
    ports = (
        Port("F_x", INPUT, "N", "surge force in the body frame"),
        Port("F_y", INPUT, "N", "sway force in the body frame"),
        Port("N_z", INPUT, "N.m", "yaw moment"),
        *CURRENT_INPUTS,
        *POSE_OUTPUTS,
        Port("substeps", PARAMETER, "", "explicit Euler sub-steps per communication step", 1, min=1, integer=True),
    ) + PARAMETER_PORTS

    def advance(self, t, h):
        params = self.values_of(TortugaPlantParams)
        self.x, self.y, self.psi, self.u, self.v, self.r = map(float, step(
            (self.x, self.y, self.psi, self.u, self.v, self.r), self.F_x, self.F_y, self.N_z,
            self.current_x, self.current_y, h, self.substeps, params))
