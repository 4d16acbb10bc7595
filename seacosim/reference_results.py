"""Reference results of the FMUs, in the manner of the Modelica Reference-FMUs: one small CSV
per component folder (<Name>_ref.csv), computed from the component's model.py, which the FMU
must reproduce (tests/test_reference_results.py).

`python -m seacosim.reference_results` rewrites the CSVs (a developer's tool: they are tracked files).
"""

import csv
import importlib
import math
from pathlib import Path

import numpy as np

from .controllers.fourier_homing.coefficients import theta_for_lambda
from .controllers.fourier_homing.model import fourier_law
from .controllers.switching_homing.model import SwitchingParams, switching_law
from .conventions import FAILED_STARBOARD
from .fmus.medusa_plant.model import MedusaParams, PlantConditions, step
from .fmus.thruster_power.model import PowerParams, blade_angle_terms, motor_current, propeller_speed, thruster_power

def _folder(package):
    return Path(importlib.import_module(f".{package}", __package__).__file__).parent


FOLDERS = {
    "MedusaPlant": _folder("fmus.medusa_plant"),
    "ThrusterPower": _folder("fmus.thruster_power"),
    "FourierHoming": _folder("controllers.fourier_homing"),
    "SwitchingHoming": _folder("controllers.switching_homing"),
}
# the scenarios: parameters of the FMU, and the swept or stepped inputs
PLANT = {"parameters": {"x0": 0.0, "y0": 0.0, "psi0": 0.0, "failed_thruster": 1, "fault_time": 50.0},
         "commands": (40.0, 40.0), "dT": 0.1, "steps": 1000, "every": 10}
POWER = {"a": np.arange(-60.0, 60.1, 5.0), "u": 0.3, "r": 0.1}
BEARING = {"alpha_deg": np.arange(-180.0, 180.1, 5.0), "distance": 50.0, "lambdas": (0.05, 0.50, 0.95)}


def plant_reference():
    p = MedusaParams()
    state = (0.0,) * 6
    rows = [[0.0, *state]]
    for i in range(PLANT["steps"]):
        state = step(state, *PLANT["commands"], i * PLANT["dT"], PLANT["dT"],
                     PlantConditions(1, FAILED_STARBOARD, PLANT["parameters"]["fault_time"]), p)
        if (i + 1) % PLANT["every"] == 0:
            rows.append([round((i + 1) * PLANT["dT"], 9), *map(float, state)])
    return ["time", "x", "y", "psi", "u", "v", "r"], rows


def power_reference():
    p = PowerParams()
    angles = blade_angle_terms(p)
    u, r = POWER["u"], POWER["r"]
    rows = [[float(a), float(p.P_p + thruster_power(a, u, r, p.l_y, p, angles)),
             float(motor_current(a, u, r, p.l_y, p, angles)), float(propeller_speed(a, p.n_max)[0])] for a in POWER["a"]]
    return ["a", "P", "I", "n"], rows


def law_reference(name):
    columns, rows = ["alpha_deg"], []
    if name == "FourierHoming":
        laws = [(f"a_port_lambda_{lam:.2f}", fourier_law, theta_for_lambda(lam)) for lam in BEARING["lambdas"]]
    else:
        laws = [("a_port", switching_law, np.array(SwitchingParams()))]
    columns += [label for label, _, _ in laws]
    for alpha in BEARING["alpha_deg"]:
        # the vehicle on the x axis, 50 m from the origin: alpha = psi (eq. 24 corrected)
        x, y, psi = BEARING["distance"], 0.0, math.radians(alpha)
        rows.append([float(alpha)] + [float(law(x, y, psi, c, 0.0, 0.0, -60.0, 60.0, 1)[0]) for _, law, c in laws])
    return columns, rows


def reference(name):
    """(columns, rows) of component `name`'s reference result, computed from its model."""
    if name == "MedusaPlant":
        return plant_reference()
    if name == "ThrusterPower":
        return power_reference()
    return law_reference(name)


def path(name):
    return FOLDERS[name] / f"{name}_ref.csv"


def read(name):
    with open(path(name), newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in row] for row in rows[1:]]


def write_all():
    for name in FOLDERS:
        columns, rows = reference(name)
        with open(path(name), "w", newline="") as f:
            writer = csv.writer(f, quoting=csv.QUOTE_NONNUMERIC)
            writer.writerow(columns)
            writer.writerows([[float(f"{v:.15g}") for v in row] for row in rows])
        print(path(name))


if __name__ == "__main__":
    write_all()
