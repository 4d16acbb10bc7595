"""SwitchingHoming: the switching homing law (paper 1, eqs. 35-36)."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("SwitchingHoming", __name__)
