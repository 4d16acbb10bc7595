"""TortugaSteering FMU: steering angles for a direction beta_d, from the LUT (shipped as a
resource) refined online by COBYLA, with a hysteresis so that alpha does not chatter."""

import numpy as np

from seacosim.controllers.tortuga_steering.lut import SHIPPED, load, lookup
from seacosim.controllers.tortuga_steering.online import solve, within_tolerances
from seacosim.conventions import wrap
from seacosim.fmus.tortuga_vehicle import TortugaParams
from seacosim.connectors import STEERING, TORTUGA_STEERING, outputs
from seacosim.fmi_slave import CheckedSlave, INPUT, PARAMETER, Port


class TortugaSteering(CheckedSlave):
    description = "Tortuga optimal thruster steering: LUT + NLopt COBYLA on problem (11), with hysteresis"
    terminals = (TORTUGA_STEERING,)
    ports = (
        Port("beta_d", INPUT, "rad", "desired direction of motion in the body frame"),
        Port("rho_min", INPUT, "1", "minimal manoeuvrability ratio (eq. 10)", 1.0, min=1e-6, max=1.5),
        *outputs(STEERING, depends_on=("beta_d", "rho_min")),
        Port("refine", PARAMETER, "", "1: refine the LUT start with COBYLA, 0: LUT only", 1, min=0, max=1, integer=True),
        Port("hysteresis", PARAMETER, "rad", "beta_d change that triggers a new configuration", np.deg2rad(2.0),
             min=0.0),
    )
    hidden_state = ("beta_used", "rho_used", "alpha")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.beta_used, self.rho_used, self.alpha = None, None, [0.0] * 4
        # at instantiation, not initialisation: a state restored into a fresh instance needs it too
        self.lut = load(self.resource(SHIPPED))

    def make_plan(self, t):
        """The configuration held, or a new one once beta_d moved past the hysteresis or rho_min changed."""
        moved = self.beta_used is None or abs(wrap(self.beta_d - self.beta_used)) > self.hysteresis
        if not moved and self.rho_min == self.rho_used:
            return {"beta_used": self.beta_used, "rho_used": self.rho_used, "alpha": self.alpha}
        return {"beta_used": self.beta_d, "rho_used": self.rho_min, "alpha": self.configuration()}

    def output(self, name, plan):
        return float(plan["alpha"][int(name[-1]) - 1])

    def configuration(self):
        """alpha for beta_d and rho_min: the LUT's, refined by COBYLA where `refine` is 1."""
        start = lookup(self.lut, self.beta_d, self.rho_min)
        alpha = start
        if self.refine:
            result = solve(self.beta_d, self.rho_min, start, p=TortugaParams())
            if result.feasible:
                alpha = result.alpha
            else:
                self.warn(f"no feasible configuration for beta_d = {self.beta_d:.4f} rad, rho_min = {self.rho_min}: "
                          "the LUT value is kept")
        elif not within_tolerances(start, self.beta_d, self.rho_min, TortugaParams())[1]:
            self.warn_once(("lut", round(self.beta_d, 3)), f"LUT start infeasible at beta_d = {self.beta_d:.4f} rad")
        return [float(a) for a in alpha]
