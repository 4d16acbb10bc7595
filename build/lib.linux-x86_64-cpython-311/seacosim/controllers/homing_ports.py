"""The FMI ports every homing controller has, so that plant and law swap at the boundary."""

from ..conventions import FAILED_PORT, FAILED_STARBOARD
from ..fmi_slave import INPUT, OUTPUT, PARAMETER, Port

HOMING_PORTS = (
    Port("x", INPUT, "m", "vehicle position along x"),
    Port("y", INPUT, "m", "vehicle position along y"),
    Port("psi", INPUT, "rad", "vehicle heading"),
    Port("a_port", OUTPUT, "%", "portside thruster command", depends_on=("x", "y", "psi")),
    Port("a_starboard", OUTPUT, "%", "starboard thruster command", depends_on=("x", "y", "psi")),
    Port("x_r", PARAMETER, "m", "recovery point x"),
    Port("y_r", PARAMETER, "m", "recovery point y"),
    Port("failed_thruster", PARAMETER, "", "failed stern thruster: 1 starboard (drive port), 2 port", 1,
         min=FAILED_STARBOARD, max=FAILED_PORT, integer=True),
    Port("a_min", PARAMETER, "%", "lower command bound", -60.0, min=-100.0, max=100.0),
    Port("a_max", PARAMETER, "%", "upper command bound", 60.0, min=-100.0, max=100.0),
)
