"""Reference results of the FMUs, in the manner of the Modelica Reference-FMUs: one small CSV
per component folder (<Name>_ref.csv), computed from the component's model.py, which the FMU
must reproduce (tests/test_reference_results.py). A component has one when its folder's
`reference.py` declares `REFERENCE`, a `Sweep` or a `Run`: what to set and read, and the model
function that gives the expected rows; `reproduce` drives any FMU through it.

`python -m seacosim.reference_results` rewrites the CSVs (a developer's tool: they are tracked files).
"""

import csv
import importlib
import importlib.util
from pathlib import Path
from typing import Callable, NamedTuple

from seacosim.components import COMPONENTS


class Sweep(NamedTuple):
    """Outputs read at each point of an input sweep, with no step, from one instance per
    parameter set: the CSV holds the label column, then `outputs` of each instance in turn."""

    label: str  # the CSV's first column: the swept value
    points: tuple
    inputs: Callable  # point -> {input name: value}
    outputs: tuple  # the outputs read from each instance
    columns: tuple  # the CSV's other columns, len(instances) * len(outputs)
    model: Callable  # point -> the row after the label, from model.py
    instances: tuple = ({},)  # the parameters of each instance


class Run(NamedTuple):
    """Constant inputs, `steps` steps of dT, the outputs every `every` steps (and at the start)."""

    parameters: dict
    inputs: dict
    dT: float
    steps: int
    every: int
    outputs: tuple
    model: Callable  # () -> rows [time, *outputs] from model.py


def declared(name):
    """Component `name`'s REFERENCE, or None if its folder has no reference.py."""
    module = f"{COMPONENTS[name].package}.reference"
    return importlib.import_module(module).REFERENCE if importlib.util.find_spec(module) else None


def names():
    """The components with a reference result."""
    return [name for name in COMPONENTS if declared(name) is not None]


def reference(name):
    """(columns, rows) of component `name`'s reference result, computed from its model."""
    ref = declared(name)
    if isinstance(ref, Run):
        return ["time", *ref.outputs], ref.model()
    return [ref.label, *ref.columns], [[float(point), *map(float, ref.model(point))] for point in ref.points]


def reproduce(name, instance):
    """The rows of component `name`'s reference result as an FMU gives them; `instance(label,
    parameters)` returns an initialised instance (`orchestration.master.Instance`) of the FMU."""
    ref = declared(name)
    if isinstance(ref, Run):
        fmu = instance(f"reference_{name}", ref.parameters)
        fmu.set(list(ref.inputs), list(ref.inputs.values()))
        read = lambda: [fmu.get_outputs()[output] for output in ref.outputs]  # noqa: E731
        rows = [[0.0, *read()]]
        for i in range(ref.steps):
            fmu.fmu.doStep(i * ref.dT, ref.dT)
            if (i + 1) % ref.every == 0:
                rows.append([(i + 1) * ref.dT, *read()])
        fmu.free()
        return rows
    fmus = [instance(f"reference_{name}_{k}", parameters) for k, parameters in enumerate(ref.instances)]
    rows = []
    for point in ref.points:
        row = [point]
        for fmu in fmus:
            inputs = ref.inputs(point)
            fmu.set(list(inputs), list(inputs.values()))
            outputs = fmu.get_outputs()
            row += [outputs[output] for output in ref.outputs]
        rows.append(row)
    for fmu in fmus:
        fmu.free()
    return rows


def path(name):
    return Path(importlib.import_module(COMPONENTS[name].package).__file__).parent / f"{name}_ref.csv"


def read(name):
    with open(path(name), newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in row] for row in rows[1:]]


def write_all():
    for name in names():
        columns, rows = reference(name)
        with open(path(name), "w", newline="") as f:
            writer = csv.writer(f, quoting=csv.QUOTE_NONNUMERIC)
            writer.writerow(columns)
            writer.writerows([[float(f"{v:.15g}") for v in row] for row in rows])
        print(path(name))


if __name__ == "__main__":
    write_all()
