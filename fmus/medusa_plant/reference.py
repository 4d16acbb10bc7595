"""MedusaPlant's reference result: both thrusters at 40 %, the starboard one failing at 50 s."""

from seacosim.conventions import FAILED_STARBOARD
from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions, step
from seacosim.reference_results import Run

STATE = ("x", "y", "psi", "u", "v", "r")


def expected():
    p, state, rows = MedusaParams(), (0.0,) * 6, [[0.0] + [0.0] * 6]
    conditions = PlantConditions(1, FAILED_STARBOARD, REFERENCE.parameters["fault_time"])
    for i in range(REFERENCE.steps):
        state = step(state, *REFERENCE.inputs.values(), i * REFERENCE.dT, REFERENCE.dT, conditions, p)
        if (i + 1) % REFERENCE.every == 0:
            rows.append([round((i + 1) * REFERENCE.dT, 9), *map(float, state)])
    return rows


REFERENCE = Run(parameters={"x0": 0.0, "y0": 0.0, "psi0": 0.0, "failed_thruster": FAILED_STARBOARD, "fault_time": 50.0},
                inputs={"a_port": 40.0, "a_starboard": 40.0}, dT=0.1, steps=1000, every=10, outputs=STATE,
                model=expected)
