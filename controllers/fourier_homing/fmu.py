"""FourierHoming FMU: the Fourier-series homing law of model.py (eqs. 23-26) behind FMI ports."""

from seacosim.controllers.fourier_homing.coefficients import COLUMNS, TABLE_B8, theta_for_lambda
from seacosim.controllers.fourier_homing.model import fourier_law
from seacosim.connectors import MEDUSA_HOMING
from seacosim.controllers.homing_ports import homing_ports
from seacosim.fmi_slave import CheckedSlave, PARAMETER, Port

_ROW = dict(zip(COLUMNS[1:], theta_for_lambda(0.05)))
COEFFICIENT_PORTS = tuple(
    Port(name, PARAMETER, "%", f"Fourier coefficient {name} (eq. 25), used when coefficients = 1", _ROW[name])
    for name in COLUMNS[1:]
)


class FourierHoming(CheckedSlave):
    description = "Fault-tolerant energy-aware Fourier-series homing law for MEDUSA (Cerrada et al. 2024, eqs. 23-26)"
    terminals = (MEDUSA_HOMING,)
    ports = homing_ports() + (
        Port("lambda", PARAMETER, "1", "weighting factor lambda: picks the Table B.8 row (coefficients = 0)", 0.05,
             min=0.0, max=1.0),
        Port("coefficients", PARAMETER, "", "0: the row for lambda of the coefficient table, 1: the parameters b0 .. c5",
             0, min=0, max=1, integer=True),
        Port("coefficients_file", PARAMETER, "", "coefficient table in Table B.8's format (CSV; empty: Table B.8)",
             "", text=True),
    ) + COEFFICIENT_PORTS
    # the coefficients in use, picked at initialisation: a restored state brings its own. A tuple
    # of floats: the law's arithmetic on them is plain Python's, and memo compares them by ==
    hidden_state = ("theta",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.theta = None

    def initialize(self):
        if self.coefficients == 1:
            self.theta = tuple(float(getattr(self, name)) for name in COLUMNS[1:])
            return
        try:
            table = self.coefficients_file or self.resource(TABLE_B8)
            self.theta = tuple(map(float, theta_for_lambda(getattr(self, "lambda"), table)))  # "lambda" is a keyword
        except ValueError as error:
            self._refuse("lambda", str(error))

    def output(self, name):
        if self.theta is None:  # before initialisation: the start value
            return 0.0
        inputs = (self.x, self.y, self.psi, self.theta, self.x_r, self.y_r, self.a_min, self.a_max, self.failed_thruster)
        a_port, a_starboard = self.memo("law", inputs, lambda: fourier_law(*inputs))  # one evaluation for both
        return float(a_port if name == "a_port" else a_starboard)
