"""FourierHoming's reference result: the law of Table B.8's rows for three lambdas over the bearing."""

from seacosim.controllers.bearing_sweep import bearing_sweep
from seacosim.controllers.fourier_homing.coefficients import theta_for_lambda
from seacosim.controllers.fourier_homing.model import fourier_law

LAMBDAS = (0.05, 0.50, 0.95)

REFERENCE = bearing_sweep(fourier_law, [theta_for_lambda(lam) for lam in LAMBDAS],
                          [f"a_port_lambda_{lam:.2f}" for lam in LAMBDAS], [{"lambda": lam} for lam in LAMBDAS])
