"""Your own co-simulation loop in fmpy: MedusaPlant driven home by a homing controller FMU,
FourierHoming or SwitchingHoming (the controller is swapped at the FMI boundary: same ports),
with the events of examples/current_and_bias.yaml applied by hand. It steps as
`seacosim run medusa_fourier --scenario examples/current_and_bias.yaml` does (Gauss-Seidel: the
plant's outputs, then the controller's, which feed through, then every FMU steps), so the two
give the same track.

    python examples/fmpy_scenario.py [FourierHoming|SwitchingHoming] [STOP_TIME]

Run `seacosim build` first (the FMUs are read from build/fmus/).
"""

import math
import sys

from fmpy import extract, instantiate_fmu, read_model_description

FMUS = "build/fmus"
H = 0.1  # the communication step, s


def start(name, parameters):
    """An FMU instance in step mode with `parameters` set: {name: value}."""
    path = f"{FMUS}/{name}.fmu"
    model = read_model_description(path)
    refs = {v.name: v.valueReference for v in model.modelVariables}
    fmu = instantiate_fmu(extract(path), model, fmi_type="CoSimulation")
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for key, value in parameters.items():
        setter = fmu.setInteger if isinstance(value, int) else fmu.setReal
        setter([refs[key]], [value])
    fmu.exitInitializationMode()
    return fmu, refs


def get(fmu, refs, *names):
    return fmu.getReal([refs[n] for n in names])


def main(controller="FourierHoming", stop_time=1600.0):
    stop_time = float(stop_time)
    # the parameters medusa_fourier's .ssv files give: the worst case chi0w, starboard failed
    plant, p = start("MedusaPlant", {"x0": 70.26, "y0": 70.26, "psi0": 5.14, "failed_thruster": 1})
    law_parameters = {"failed_thruster": 1, **({"lambda": 0.05} if controller == "FourierHoming" else {})}
    law, c = start(controller, law_parameters)
    steps, reached = round(stop_time / H), None
    for i in range(steps):
        t = i * H
        if i == round(100 / H):  # the scenario's events, at the first communication point at or after their time
            plant.setReal([p["current_y"]], [-0.0331])
        x, y, psi = get(plant, p, "x", "y", "psi")
        bias = 3.0 if round(400 / H) <= i < round(500 / H) else 0.0
        law.setReal([c["x"], c["y"], c["psi"]], [x + bias, y, psi])
        plant.setReal([p["a_port"], p["a_starboard"]], get(law, c, "a_port", "a_starboard"))
        plant.doStep(t, H)
        law.doStep(t, H)
        x, y = get(plant, p, "x", "y")
        if reached is None and math.hypot(x, y) < 5.0:
            reached = t + H
    x, y, psi = get(plant, p, "x", "y", "psi")
    for fmu in (plant, law):
        fmu.terminate()
        fmu.freeInstance()
    print(f"{controller}: after {stop_time:g} s x = {x:.6f} m, y = {y:.6f} m, distance {math.hypot(x, y):.6f} m; "
          f"first within 5 m at {'never' if reached is None else f'{reached:.1f} s'}")


if __name__ == "__main__":
    main(*sys.argv[1:])
