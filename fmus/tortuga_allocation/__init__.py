"""TortugaAllocation: the Tortuga ROV's thrust allocation f = T+ tau (paper 2, eq. 13)."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("TortugaAllocation", __name__)
