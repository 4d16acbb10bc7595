"""ThrusterPower FMU: the L-model power of one stern thruster (model.py) and its energy."""

from seacosim.fmus.thruster_power.model import PowerParams, blade_angle_terms, operating_point
from seacosim.connectors import VELOCITY, inputs
from seacosim.fmi_slave import CheckedSlave, INPUT, OUTPUT, Port, parameter_ports

_POINT = {"n": 0, "I": 1, "P": 2}  # the outputs' places in operating_point's tuple


class ThrusterPower(CheckedSlave):
    description = "Electrical power of a MEDUSA stern thruster, Häusler's L-model (Cerrada et al. 2024, eqs. 27-34)"
    ports = (
        Port("a", INPUT, "%", "thruster command, percent of n_max"),
        *inputs(VELOCITY[::2]),  # u and r
        Port("P", OUTPUT, "W", "electrical power: thruster (eq. 27, corrected) plus hotel power P_p",
             depends_on=("a", "u", "r")),
        Port("E", OUTPUT, "J", "energy since the start, sum of P dT (eq. 21)"),
        Port("I", OUTPUT, "A", "motor current (eq. 28)", depends_on=("a", "u", "r")),
        Port("n", OUTPUT, "1/s", "propeller speed (eq. 4)", depends_on=("a",)),
    ) + parameter_ports(PowerParams)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.E = 0.0

    def initialize(self):
        self.E = 0.0

    def output(self, name):
        if name == "E":
            return self.E
        return self.memo("point", (self.a, self.u, self.r, self.params()), self.operating_point)[_POINT[name]]

    def operating_point(self):
        """(n, I, P with the hotel power) at the present inputs and parameters."""
        params = self.params()
        angles = self.memo("angles", (params,), lambda: blade_angle_terms(params))  # parameters only
        n, current, P = operating_point(self.a, self.u, self.r, params.l_y, params, angles)
        return n, current, params.P_p + P

    def params(self):
        return self.values_of(PowerParams)

    def advance(self, t, h):
        self.E = self.E + self.output("P") * h
