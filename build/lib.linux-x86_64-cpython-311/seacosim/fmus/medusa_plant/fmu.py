"""MedusaPlant FMU: the MEDUSA 3-DOF surface model of model.py behind FMI 2.0 co-simulation ports."""

from ...conventions import FAILED_NONE, FAILED_PORT, saturate
from .model import MedusaParams, step
from ..plant_ports import CURRENT_INPUTS, POSE_OUTPUTS
from ...fmi_slave import INPUT, PARAMETER, Port
from ...fmi_slave import CheckedSlave as Fmi2Slave

_P = MedusaParams()
PARAMETER_PORTS = (
    Port("X_u", PARAMETER, "kg/s", "linear surge damping coefficient X_u (Table 2)", _P.X_u, max=0.0),
    Port("X_uu", PARAMETER, "kg/m", "quadratic surge damping coefficient X_|u|", _P.X_uu, max=0.0),
    Port("Y_v", PARAMETER, "kg/s", "linear sway damping coefficient Y_v", _P.Y_v, max=0.0),
    Port("Y_vv", PARAMETER, "kg/m", "quadratic sway damping coefficient Y_|v|", _P.Y_vv, max=0.0),
    Port("N_r", PARAMETER, "kg.m2/s", "linear yaw damping coefficient N_r", _P.N_r, max=0.0),
    Port("N_rr", PARAMETER, "kg.m2", "quadratic yaw damping coefficient N_|r|", _P.N_rr, max=0.0),
    Port("K", PARAMETER, "N", "thrust per squared percent of command, F = K |a| a (eqs. 6-7)", _P.K, min=0.0),
    Port("L", PARAMETER, "m", "distance of each stern thruster to the symmetry axis", _P.L, min=0.0),
    Port("m_u", PARAMETER, "kg", "surge mass including added mass", _P.m_u, min=1e-9),
    Port("m_v", PARAMETER, "kg", "sway mass including added mass", _P.m_v, min=1e-9),
    Port("m_r", PARAMETER, "kg.m2", "yaw inertia including added inertia", _P.m_r, min=1e-9),
    Port("a_min", PARAMETER, "%", "lower command bound (eq. 17)", _P.a_min, min=-100.0, max=100.0),
    Port("a_max", PARAMETER, "%", "upper command bound (eq. 17)", _P.a_max, min=-100.0, max=100.0),
)


class MedusaPlant(Fmi2Slave):
    description = "MEDUSA class AUV, 3-DOF surface dynamics with two stern thrusters (Cerrada et al. 2024, eqs. 1-13)"
    ports = (
        Port("a_port", INPUT, "%", "portside thruster command, percent of n_max"),
        Port("a_starboard", INPUT, "%", "starboard thruster command, percent of n_max"),
        *CURRENT_INPUTS,
        *POSE_OUTPUTS,
        Port("x0", PARAMETER, "m", "initial x", 70.26),
        Port("y0", PARAMETER, "m", "initial y", 70.26),
        Port("psi0", PARAMETER, "rad", "initial heading", 5.14),
        Port("u0", PARAMETER, "m/s", "initial surge speed"),
        Port("v0", PARAMETER, "m/s", "initial sway speed"),
        Port("r0", PARAMETER, "rad/s", "initial yaw rate"),
        Port("failed_thruster", PARAMETER, "", "failed stern thruster: 0 none, 1 starboard, 2 port", 1,
             min=FAILED_NONE, max=FAILED_PORT, integer=True),
        Port("fault_time", PARAMETER, "s", "time from which the failed thruster produces no thrust"),
        Port("substeps", PARAMETER, "", "explicit Euler sub-steps per communication step", 1, min=1, integer=True),
    ) + PARAMETER_PORTS

    def initialize(self):
        self.x, self.y, self.psi = self.x0, self.y0, self.psi0
        self.u, self.v, self.r = self.u0, self.v0, self.r0
        if self.a_min > self.a_max:
            self._refuse("a_min", f"a_min = {self.a_min} exceeds a_max = {self.a_max}")

    def advance(self, t, h):
        params = self.values_of(MedusaParams)
        for name in ("a_port", "a_starboard"):
            a = getattr(self, name)
            if saturate(a, params.a_min, params.a_max) != a:
                self.warn_once(name, f"{name} = {a} % at t = {t} is outside [{params.a_min}, {params.a_max}] and is "
                                     "saturated (logged once)")
        self.x, self.y, self.psi, self.u, self.v, self.r = map(float, step(
            (self.x, self.y, self.psi, self.u, self.v, self.r),
            self.a_port, self.a_starboard, t, h, self.substeps, self.failed_thruster, self.fault_time,
            self.current_x, self.current_y, params,
        ))
