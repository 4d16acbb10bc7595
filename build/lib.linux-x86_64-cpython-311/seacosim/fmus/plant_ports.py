"""The FMI ports every vehicle plant has: a constant current in, pose and body velocities out,
so that plants swap at the boundary (DESIGN.md)."""

from ..fmi_slave import INPUT, OUTPUT, Port

CURRENT_INPUTS = (
    Port("current_x", INPUT, "m/s", "constant ocean current along the inertial x axis"),
    Port("current_y", INPUT, "m/s", "constant ocean current along the inertial y axis"),
)
POSE_OUTPUTS = (
    Port("x", OUTPUT, "m", "position along the inertial x axis"),
    Port("y", OUTPUT, "m", "position along the inertial y axis"),
    Port("psi", OUTPUT, "rad", "heading, angle of the body x axis to the inertial x axis"),
    Port("u", OUTPUT, "m/s", "surge speed in the body frame"),
    Port("v", OUTPUT, "m/s", "sway speed in the body frame"),
    Port("r", OUTPUT, "rad/s", "yaw rate"),
)
