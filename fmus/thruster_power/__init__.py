"""ThrusterPower: a stern thruster's electrical power, Häusler's L-model (paper 1, eqs. 27-34)."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("ThrusterPower", __name__)
