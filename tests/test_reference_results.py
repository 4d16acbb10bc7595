"""Each FMU reproduces the reference result shipped in its component folder, and the reference
still follows from model.py."""

import math

import numpy as np
import pytest

from seacosim import reference_results as reference

from fmu_helpers import instance


@pytest.mark.parametrize("name", sorted(reference.FOLDERS))
def test_reference_csv_follows_from_the_model(name):
    columns, rows = reference.read(name)
    expected_columns, expected = reference.reference(name)
    assert columns == expected_columns
    assert np.array(rows) == pytest.approx(np.array(expected), rel=1e-13, abs=1e-13)


def fmu_rows(name, fmus):
    if name == "MedusaPlant":
        plant = instance(fmus[name], "reference_plant", reference.PLANT["parameters"])
        plant.set(["a_port", "a_starboard"], list(reference.PLANT["commands"]))
        rows = [[0.0, *plant.get_outputs().values()]]
        for i in range(reference.PLANT["steps"]):
            plant.fmu.doStep(i * reference.PLANT["dT"], reference.PLANT["dT"])
            if (i + 1) % reference.PLANT["every"] == 0:
                rows.append([(i + 1) * reference.PLANT["dT"], *plant.get_outputs().values()])
        plant.free()
        return rows
    if name == "ThrusterPower":
        power = instance(fmus[name], "reference_power")
        rows = []
        for a in reference.POWER["a"]:
            power.set(["a", "u", "r"], [a, reference.POWER["u"], reference.POWER["r"]])
            out = power.get_outputs()
            rows.append([a, out["P"], out["I"], out["n"]])
        power.free()
        return rows
    lambdas = reference.BEARING["lambdas"] if name == "FourierHoming" else (None,)
    laws = [instance(fmus[name], f"reference_{name}_{k}", {"lambda": lam} if lam else {}) for k, lam in enumerate(lambdas)]
    rows = []
    for alpha in reference.BEARING["alpha_deg"]:
        row = [alpha]
        for law in laws:
            law.set(["x", "y", "psi"], [reference.BEARING["distance"], 0.0, math.radians(alpha)])
            row.append(law.get_outputs()["a_port"])
        rows.append(row)
    for law in laws:
        law.free()
    return rows


@pytest.mark.parametrize("name", sorted(reference.FOLDERS))
def test_fmu_reproduces_its_reference_result(name, fmus):
    _, rows = reference.read(name)
    assert np.array(fmu_rows(name, fmus)) == pytest.approx(np.array(rows), rel=1e-12, abs=1e-12)
