"""The project's FMUs: for each, its slave module (relative to the seacosim package), the data
files its component reads, and the Python packages its host needs. The build, the CLI and the
README's FMU table read this one registry."""

from typing import NamedTuple


class FmuComponent(NamedTuple):
    module: str  # the wrapper class's module (one for both FMI versions), e.g. "fmus.medusa_plant.fmu"
    data: tuple = ()  # files in the module's folder that the component reads at run time
    requires: tuple = ("numpy",)  # import names the host's Python must provide (or a self-contained FMU carries)
    compiled: str = ""  # the module whose ahead_of_time_exports() the FMU carries compiled (ahead_of_time.py)


COMPONENTS = {
    "MedusaPlant": FmuComponent("fmus.medusa_plant.fmu"),
    "ThrusterPower": FmuComponent("fmus.thruster_power.fmu"),
    "SwitchingHoming": FmuComponent("controllers.switching_homing.fmu"),
    "FourierHoming": FmuComponent("controllers.fourier_homing.fmu", data=("table_b8.csv",)),
    "TortugaPlant": FmuComponent("fmus.tortuga_plant.fmu"),
    "TortugaAllocation": FmuComponent("fmus.tortuga_allocation.fmu"),
    "TortugaSteering": FmuComponent("controllers.tortuga_steering.fmu", data=("tortuga_lut.npz",),
                                    requires=("numpy", "nlopt")),
    "TortugaVelocity": FmuComponent("controllers.tortuga_velocity.fmu"),
    "MpcHoming": FmuComponent("controllers.mpc_homing.fmu", requires=("numpy", "scipy"),
                              compiled="controllers.mpc_homing.model"),
}
