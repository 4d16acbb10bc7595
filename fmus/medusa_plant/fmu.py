"""MedusaPlant FMU: the MEDUSA 3-DOF surface model of model.py behind FMI co-simulation ports (FMI 2.0 and 3.0)."""

from seacosim.conventions import FAILED_STARBOARD, saturate
from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions, applied_commands, step
from seacosim.connectors import (APPLIED_COMMANDS, CURRENT, MEDUSA_HOMING, MEDUSA_STATE_FEEDBACK, POSITION,
                                 THRUSTER_COMMANDS, VELOCITY, inputs, names, outputs)
from seacosim.fmi_slave import CheckedSlave, PARAMETER, Port, parameter_ports


APPLIED = names(APPLIED_COMMANDS)


class MedusaPlant(CheckedSlave):
    description = "MEDUSA class AUV, 3-DOF surface dynamics with two stern thrusters (Cerrada et al. 2024, eqs. 1-13)"
    terminals = (MEDUSA_HOMING, MEDUSA_STATE_FEEDBACK)
    ports = (
        *inputs(THRUSTER_COMMANDS + CURRENT),
        *outputs(POSITION + VELOCITY),
        *outputs(APPLIED_COMMANDS, depends_on=names(THRUSTER_COMMANDS)),
        Port("x0", PARAMETER, "m", "initial x", 70.26),
        Port("y0", PARAMETER, "m", "initial y", 70.26),
        Port("psi0", PARAMETER, "rad", "initial heading", 5.14),
        Port("u0", PARAMETER, "m/s", "initial surge speed"),
        Port("v0", PARAMETER, "m/s", "initial sway speed"),
        Port("r0", PARAMETER, "rad/s", "initial yaw rate"),
        # the paper's case by default: the starboard thruster failed from t = 0
        *(port._replace(start=FAILED_STARBOARD) if port.name == "failed_thruster" else port
          for port in parameter_ports(PlantConditions, ("failed_thruster", "fault_time", "substeps"))),
    ) + parameter_ports(MedusaParams)

    def initialize(self):
        if "failed_thruster" not in self.assigned and self.failed_thruster == FAILED_STARBOARD:
            self.warn("failed_thruster keeps its start value 1, the paper's case: the starboard thruster is failed "
                      f"from t = {self.fault_time:g} s and a_starboard has no effect; set failed_thruster = 0 for two "
                      "working thrusters")
        self.x, self.y, self.psi = self.x0, self.y0, self.psi0
        self.u, self.v, self.r = self.u0, self.v0, self.r0
        if self.a_min > self.a_max:
            self._refuse("a_min", f"a_min = {self.a_min} exceeds a_max = {self.a_max}")

    def output(self, name, plan=None):
        if name not in APPLIED:
            return super().output(name, plan)
        conditions, params = self.values_of(PlantConditions), self.values_of(MedusaParams)
        inputs = (self.a_port, self.a_starboard, conditions.failed_thruster, conditions.fault_time, self.time, params)
        applied = self.memo("applied", inputs, lambda: applied_commands(*inputs))  # one evaluation for both
        return float(applied[APPLIED.index(name)])

    def advance(self, t, h):
        params = self.values_of(MedusaParams)
        for name in ("a_port", "a_starboard"):
            a = getattr(self, name)
            if saturate(a, params.a_min, params.a_max) != a:
                self.warn_once(name, f"{name} = {a} % at t = {t} is outside [{params.a_min}, {params.a_max}] and is "
                                     "saturated (logged once)")
        self.x, self.y, self.psi, self.u, self.v, self.r = map(float, step(
            (self.x, self.y, self.psi, self.u, self.v, self.r),
            self.a_port, self.a_starboard, t, h, self.values_of(PlantConditions), params,
        ))
