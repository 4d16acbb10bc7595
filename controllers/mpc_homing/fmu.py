"""MpcHoming FMU: the MPC baseline of model.py with the homing laws' ports (plus u, v, r)."""

import math

from seacosim.connectors import MEDUSA_STATE_FEEDBACK, POSITION, VELOCITY, names
from seacosim.controllers.homing_ports import homing_ports
from seacosim.controllers.mpc_homing.model import MpcSettings, plan, shifted
from seacosim.fmus.medusa_plant.model import MedusaParams
from seacosim.fmi_slave import CheckedSlave, parameter_ports

_STATE = names(POSITION + VELOCITY)


class MpcHoming(CheckedSlave):
    description = "MPC homing baseline for MEDUSA (Cerrada et al. 2024, section 4.3): 60 s window, 1 s samples, 10 s applied"
    terminals = (MEDUSA_STATE_FEEDBACK,)
    # MpcSettings' lam is the port "lambda" (a keyword in Python, the paper's symbol)
    ports = homing_ports(POSITION + VELOCITY) + tuple(
        port._replace(name="lambda") if port.name == "lam" else port
        for port in parameter_ports(MpcSettings, ("lam", "window", "sample", "applied")))
    hidden_state = ("plan_start", "commands")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.plan_start, self.commands = None, None

    def settings(self):
        return MpcSettings(getattr(self, "lambda"), self.window, self.sample, self.applied, 0.1, self.x_r, self.y_r,
                           self.failed_thruster)

    def make_plan(self, t):
        """The plan in force at t: the one kept, or a new solve once `applied` has passed."""
        settings = self.settings()
        if self.plan_start is not None and t < self.plan_start + settings.applied - 1e-9:
            return {"plan_start": self.plan_start, "commands": self.commands}
        start = None if self.commands is None else shifted(self.commands, settings)
        plant = MedusaParams(a_min=self.a_min, a_max=self.a_max)
        commands = plan([getattr(self, s) for s in _STATE], settings, start, plant)
        return {"plan_start": t, "commands": [float(a) for a in commands]}

    def output(self, name, plan):  # self.time: the communication point (CheckedSlave)
        commands = plan["commands"]
        a = commands[min(len(commands) - 1, int(math.floor((self.time - plan["plan_start"]) / self.sample + 1e-9)))]
        working = "a_port" if self.failed_thruster == 1 else "a_starboard"
        return a if name == working else 0.0
