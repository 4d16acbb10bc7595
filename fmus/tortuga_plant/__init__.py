"""TortugaPlant: the Tortuga ROV's horizontal 3-DOF dynamics."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("TortugaPlant", __name__)
