"""TortugaVelocity: the Tortuga ROV's speed and heading controller."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("TortugaVelocity", __name__)
