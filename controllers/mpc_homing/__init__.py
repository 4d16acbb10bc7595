"""MpcHoming: the MPC homing baseline (paper 1, section 4.3)."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("MpcHoming", __name__, requires=("numpy", "scipy"), compiled="model")
