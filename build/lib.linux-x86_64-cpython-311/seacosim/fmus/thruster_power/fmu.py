"""ThrusterPower FMU: the L-model power of one stern thruster (model.py) and its energy."""

from .model import PowerParams, blade_angle_terms, motor_current, propeller_speed, thruster_power
from ...fmi_slave import INPUT, OUTPUT, PARAMETER, Port
from ...fmi_slave import CheckedSlave as Fmi2Slave

_P = PowerParams()
PARAMETER_PORTS = (
    Port("R_a", PARAMETER, "Ohm", "armature resistance", _P.R_a, min=0.0),
    Port("K_e", PARAMETER, "V.s", "electrical constant", _P.K_e, min=0.0),
    Port("K_t", PARAMETER, "N.m/A", "torque constant", _P.K_t, min=1e-9),
    Port("P_p", PARAMETER, "W", "hotel power of computers and payload, included in P", _P.P_p, min=0.0),
    Port("b", PARAMETER, "N.m.s", "viscous friction of the propeller shaft", _P.b, min=0.0),
    Port("n_max", PARAMETER, "1/s", "propeller speed at a = 100 %", _P.n_max, min=0.0),
    Port("rho", PARAMETER, "kg/m3", "sea water density", _P.rho, min=0.0),
    Port("d_p", PARAMETER, "m", "propeller diameter", _P.d_p, min=0.0),
    Port("l_y", PARAMETER, "m", "lateral position of the propeller in the body frame (portside +0.15, starboard -0.15)", _P.l_y),
    Port("k1", PARAMETER, "1", "blade radius fraction of the L-model", _P.k1, min=0.0),
    Port("k2", PARAMETER, "1", "pitch parameter, zeta_p = atan(k2 / pi)", _P.k2),
    Port("C_L_max", PARAMETER, "1", "maximum lift coefficient", _P.C_L_max),
    Port("C_D_max", PARAMETER, "1", "maximum drag coefficient", _P.C_D_max),
    Port("C_D_min", PARAMETER, "1", "minimum drag coefficient", _P.C_D_min),
    Port("o_L", PARAMETER, "rad", "lift offset angle", _P.o_L),
    Port("o_D", PARAMETER, "rad", "drag offset angle", _P.o_D),
)


class ThrusterPower(Fmi2Slave):
    description = "Electrical power of a MEDUSA stern thruster, Häusler's L-model (Cerrada et al. 2024, eqs. 27-34)"
    ports = (
        Port("a", INPUT, "%", "thruster command, percent of n_max"),
        Port("u", INPUT, "m/s", "surge speed of the vehicle"),
        Port("r", INPUT, "rad/s", "yaw rate of the vehicle"),
        Port("P", OUTPUT, "W", "electrical power: thruster (eq. 27, corrected) plus hotel power P_p",
             depends_on=("a", "u", "r")),
        Port("E", OUTPUT, "J", "energy since the start, sum of P dT (eq. 21)"),
        Port("I", OUTPUT, "A", "motor current (eq. 28)", depends_on=("a", "u", "r")),
        Port("n", OUTPUT, "1/s", "propeller speed (eq. 4)", depends_on=("a",)),
    ) + PARAMETER_PORTS

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.E = 0.0

    def initialize(self):
        self.E = 0.0

    def output(self, name):
        if name == "E":
            return self.E
        params = self.params()
        if name == "n":
            return propeller_speed(self.a, params.n_max)[0]
        if name == "I":
            return motor_current(self.a, self.u, self.r, params.l_y, params, blade_angle_terms(params))
        return params.P_p + thruster_power(self.a, self.u, self.r, params.l_y, params, blade_angle_terms(params))

    def params(self):
        return self.values_of(PowerParams)

    def advance(self, t, h):
        self.E = self.E + self.output("P") * h
