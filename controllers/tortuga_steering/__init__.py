"""TortugaSteering: optimal thruster steering, LUT and NLopt COBYLA (paper 2)."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("TortugaSteering", __name__, data=("tortuga_lut.npz",), requires=("numpy", "nlopt"))
