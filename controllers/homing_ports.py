"""The FMI ports every MEDUSA homing law has, so that plant and law swap at the boundary: the
pose in and the thruster commands out (`seacosim.connectors`), the recovery point, the failed
thruster and the command bounds the plant shares (eq. 17)."""

from seacosim.connectors import POSITION, THRUSTER_COMMANDS, inputs, names, outputs
from seacosim.conventions import FAILED_PORT, FAILED_STARBOARD, CommandBounds
from seacosim.fmi_slave import PARAMETER, Port, parameter_ports


def homing_ports(state=POSITION):
    """The ports of a homing law fed back `state` (the pose; an MPC: the pose and velocities)."""
    return inputs(state) + outputs(THRUSTER_COMMANDS, depends_on=names(state)) + (
        Port("x_r", PARAMETER, "m", "recovery point x"),
        Port("y_r", PARAMETER, "m", "recovery point y"),
        Port("failed_thruster", PARAMETER, "", "failed stern thruster: 1 starboard (drive port), 2 port", 1,
             min=FAILED_STARBOARD, max=FAILED_PORT, integer=True),
    ) + parameter_ports(CommandBounds)
