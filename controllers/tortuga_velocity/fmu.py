"""TortugaVelocity FMU: speed and heading demand to tau (model.py), with a step of beta_d."""

from seacosim.controllers.tortuga_velocity.model import VelocityGains, control
from seacosim.conventions import wrap
from seacosim.connectors import DEMANDED_FORCE, POSITION, VELOCITY, inputs, names, outputs
from seacosim.fmi_slave import CheckedSlave, OUTPUT, PARAMETER, Port, parameter_ports

_STATE = POSITION[2:] + VELOCITY  # the heading and the velocities


class TortugaVelocity(CheckedSlave):
    description = "Tortuga velocity and heading controller: a speed along beta_d and a heading to tau"
    ports = (
        *inputs(_STATE),
        *outputs(DEMANDED_FORCE, depends_on=names(_STATE)),
        Port("beta_d_out", OUTPUT, "rad", "the direction of motion demanded now in the body frame, beta_d - psi "
             "(for the steering)", depends_on=("psi",)),
        Port("speed_d", PARAMETER, "m/s", "demanded speed (above the attainable one: full thrust)", 3.0, min=0.0),
        Port("beta_d", PARAMETER, "rad", "demanded direction of motion in the inertial frame before step_time"),
        Port("beta_d_after", PARAMETER, "rad", "demanded direction from step_time on"),
        Port("step_time", PARAMETER, "s", "time of the beta_d step", 1e9),
        Port("psi_d", PARAMETER, "rad", "demanded heading"),
    ) + parameter_ports(VelocityGains)

    def output(self, name):  # self.time: the communication point (CheckedSlave)
        beta = self.beta_d if self.time < self.step_time else self.beta_d_after
        if name == "beta_d_out":  # the steering works in the body frame
            return float(wrap(beta - self.psi))
        gains = self.values_of(VelocityGains)
        tau = control(self.speed_d, beta, self.psi_d, self.psi, self.u, self.v, self.r, gains)
        return float(tau[("tau_x", "tau_y", "tau_n").index(name)])
