"""FourierHoming: the Fourier-series homing law (paper 1, eqs. 23-26) and its Table B.8."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("FourierHoming", __name__, data=("table_b8.csv",))
