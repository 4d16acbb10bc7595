"""MedusaPlant: the MEDUSA AUV's 3-DOF surface dynamics (paper 1, eqs. 1-13)."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("MedusaPlant", __name__)
