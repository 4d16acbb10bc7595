"""The FMUs on their own: valid model descriptions, standalone runs in fmpy, isolation of
builds, bad input, independent instances and FMU state."""

import math
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from seacosim.controllers.fourier_homing.model import fourier_law
from seacosim.conventions import FAILED_STARBOARD
from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions, step
from seacosim import fmu_build, port_tables
from seacosim.components import COMPONENTS
from seacosim.fmu_build import build_fmu

from fmu_helpers import instance

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
import standalone_fmus  # noqa: E402


@pytest.mark.parametrize("name", list(COMPONENTS))
def test_model_description_is_complete_and_valid(name, fmus):
    assert validate_fmu(str(fmus[name])) == []
    md = read_model_description(str(fmus[name]))
    assert md.coSimulation.needsExecutionTool is False
    assert (md.defaultExperiment.startTime, md.defaultExperiment.stopTime, md.defaultExperiment.stepSize) == ("0.0", "1600.0", "0.1") or \
        (float(md.defaultExperiment.startTime), float(md.defaultExperiment.stopTime), float(md.defaultExperiment.stepSize)) == (0.0, 1600.0, 0.1)
    units = {u.name for u in md.unitDefinitions}
    types = {t.name: t for t in md.typeDefinitions}
    for v in md.modelVariables:
        assert v.description, f"{v.name} has no description"
        if v.type == "Real":
            assert v.declaredType is not None and types[v.declaredType.name].unit in units, v.name
    # physically bounded parameters carry their bounds
    bounded = [v for v in md.modelVariables if v.causality == "parameter" and (v.min is not None or v.max is not None)]
    assert bounded


def test_outputs_declare_direct_feedthrough(fmus):
    power = read_model_description(str(fmus["ThrusterPower"]))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in power.outputs}
    assert deps == {"P": ["a", "r", "u"], "E": [], "I": ["a", "r", "u"], "n": ["a"]}
    plant = read_model_description(str(fmus["MedusaPlant"]))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in plant.outputs}
    # the state has none; the commands the thrusters act on are the inputs, saturated or zeroed
    assert deps == {**{name: [] for name in ("x", "y", "psi", "u", "v", "r")},
                    "a_port_applied": ["a_port", "a_starboard"], "a_starboard_applied": ["a_port", "a_starboard"]}


def test_plant_alone_in_fmpy_simulate_with_command_csv(tmp_path, fmus, monkeypatch):
    monkeypatch.setattr(standalone_fmus, "FMUS", Path(fmus["MedusaPlant"]).parent)
    columns, rows = standalone_fmus.plant_with_commands(tmp_path)
    data = np.array(rows)
    # reference: the model itself, both thrusters at 40 % until the starboard fails at 50 s
    state, p = (0.0,) * 6, MedusaParams()
    for i in range(1000):
        state = step(state, 40.0, 40.0, i * 0.1, 0.1, PlantConditions(1, FAILED_STARBOARD, 50.0), p)
    assert data[-1, 1:7] == pytest.approx(state, rel=1e-9, abs=1e-12)
    r = data[:, columns.index("r")]
    assert np.all(r[: 501] == 0.0) and np.all(r[502:] > 0.0)  # straight, then turning


def test_controllers_alone_replay_recorded_plant_outputs(tmp_path, fmus, monkeypatch):
    monkeypatch.setattr(standalone_fmus, "FMUS", Path(fmus["FourierHoming"]).parent)
    rng = np.random.default_rng(3)
    recorded = [[0.1 * i, 80 * math.cos(0.01 * i), 60 * math.sin(0.013 * i), rng.uniform(-7, 7)] for i in range(301)]
    columns, rows = standalone_fmus.controller_on_recorded_plant(tmp_path, "FourierHoming", recorded)
    theta = np.array([100.53, 29.09, -12.70, -8.38, 4.05, 3.68, 5.24, 3.48, -6.56, -2.62, -3.14])  # Table B.8, 0.05
    # fmpy samples the outputs at t before it applies the inputs of t: row i shows inputs i - 1
    for (t, x, y, psi), row in zip(recorded, rows[1:]):
        assert row[columns.index("a_port")] == pytest.approx(fourier_law(x, y, psi, theta, 0, 0, -60, 60, 1)[0], abs=1e-9)
        assert row[columns.index("a_starboard")] == 0.0


def test_two_builds_do_not_shadow_each_other(tmp_path, fmus, monkeypatch):
    """A second build from changed sources (K doubled) loads beside the first in one process."""
    bundle = fmu_build.bundle_files

    def changed(name, fmi):
        files = bundle(name, fmi)
        model = "fmus/medusa_plant/model.py"
        assert b"min=0.0) = 3.6e-3" in files[model]
        files[model] = files[model].replace(b"min=0.0) = 3.6e-3", b"min=0.0) = 7.2e-3")
        return files

    monkeypatch.setattr(fmu_build, "bundle_files", changed)
    other = build_fmu("MedusaPlant", output=tmp_path / "other")
    names = [zipfile.ZipFile(f).read("resources/slavemodule.txt").decode() for f in (fmus["MedusaPlant"], other)]
    assert names[0] != names[1]
    a = instance(fmus["MedusaPlant"], "a", {"x0": 0.0, "y0": 0.0, "psi0": 0.0})
    b = instance(other, "b", {"x0": 0.0, "y0": 0.0, "psi0": 0.0})
    for inst in (a, b):
        inst.set(["a_port", "a_starboard"], [40.0, 0.0])
        inst.fmu.doStep(0.0, 0.1)
    u_a, u_b = a.get_outputs()["u"], b.get_outputs()["u"]
    assert u_a == pytest.approx(0.1 * 3.6e-3 * 1600 / 37.0) and u_b == pytest.approx(2 * u_a)
    a.free(), b.free()


def test_nan_and_inf_inputs_are_refused_with_the_variable_named(fmus):
    plant = instance(fmus["MedusaPlant"])
    plant.set(["a_port"], [math.nan])
    with pytest.raises(FMICallException) as error:
        plant.fmu.doStep(0.0, 0.1)
    assert error.value.status >= 2
    assert any("a_port = nan" in line and "[Error]" in line for line in plant.log)
    # the variable kept its last good value; setting a good one lets the run go on
    plant.set(["a_port"], [30.0])
    plant.fmu.doStep(0.0, 0.1)
    plant.set(["current_y"], [math.inf])
    with pytest.raises(FMICallException):
        plant.fmu.doStep(0.1, 0.1)
    assert any("current_y = inf" in line for line in plant.log)
    plant.free()


def test_bad_parameters_are_refused(fmus):
    plant = instance(fmus["MedusaPlant"], parameters={"m_u": -1.0})
    assert any("m_u = -1.0 is outside" in line for line in plant.log)
    with pytest.raises(FMICallException):
        plant.fmu.doStep(0.0, 0.1)
    plant.free()
    controller = instance(fmus["FourierHoming"], parameters={"lambda": 0.33})
    assert any("lambda 0.33 has no row" in line for line in controller.log)
    with pytest.raises(FMICallException):
        controller.fmu.doStep(0.0, 0.1)
    controller.free()


def test_out_of_range_command_is_saturated_and_logged_once(fmus):
    plant = instance(fmus["MedusaPlant"], "plant", {"x0": 0.0, "y0": 0.0, "psi0": 0.0})
    reference = instance(fmus["MedusaPlant"], "reference", {"x0": 0.0, "y0": 0.0, "psi0": 0.0})
    plant.set(["a_port"], [95.0])
    reference.set(["a_port"], [60.0])
    for i in range(5):
        plant.fmu.doStep(i * 0.1, 0.1)
        reference.fmu.doStep(i * 0.1, 0.1)
    assert plant.get_outputs() == reference.get_outputs()
    assert sum("saturated" in line for line in plant.log) == 1
    plant.free(), reference.free()


def test_non_positive_step_is_refused(fmus):
    plant = instance(fmus["MedusaPlant"])
    for h in (0.0, -0.1):
        with pytest.raises(FMICallException):
            plant.fmu.doStep(0.0, h)
    assert any("step size -0.1 must be > 0" in line for line in plant.log)
    plant.free()


def test_two_instances_are_independent(fmus):
    a = instance(fmus["MedusaPlant"], "a", {"x0": 1.0, "psi0": 0.0})
    b = instance(fmus["MedusaPlant"], "b", {"x0": -5.0, "psi0": 1.0})
    alone = instance(fmus["MedusaPlant"], "alone", {"x0": 1.0, "psi0": 0.0})
    for inst, cmd in ((a, 50.0), (b, 20.0), (alone, 50.0)):
        inst.set(["a_port"], [cmd])
    for i in range(50):
        a.fmu.doStep(i * 0.1, 0.1)
        b.fmu.doStep(i * 0.1, 0.1)
    for i in range(50):
        alone.fmu.doStep(i * 0.1, 0.1)
    assert a.get_outputs() == alone.get_outputs() != b.get_outputs()
    for inst in (a, b, alone):
        inst.free()


@pytest.mark.parametrize("name", ["MedusaPlant", "ThrusterPower"])
def test_fmu_state_restore_gives_a_bit_identical_replay(name, fmus):
    inst = instance(fmus[name])
    inputs = ["a_port", "a_starboard"] if name == "MedusaPlant" else ["a", "u", "r"]

    def run(k0, n):
        out = []
        for i in range(k0, k0 + n):
            inst.set(inputs, [40.0 + 10 * math.sin(0.05 * i)] + [0.1 * math.cos(0.03 * i)] * (len(inputs) - 1))
            inst.fmu.doStep(i * 0.1, 0.1)
            out.append(inst.get_outputs())
        return out

    run(0, 100)
    state = inst.fmu.getFMUstate()
    first = run(100, 100)
    inst.fmu.setFMUstate(state)
    assert run(100, 100) == first
    # the serialised state restores too
    blob = inst.fmu.serializeFMUstate(state)
    inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(blob))
    assert run(100, 100) == first
    inst.fmu.freeFMUstate(state)
    inst.free()


@pytest.mark.parametrize("name", list(COMPONENTS))
def test_component_readme_ports_table_is_the_fmus(name, fmus):
    text = port_tables.readme(name).read_text()
    assert port_tables.port_table(port_tables.slave_class(name)) in text, \
        f"{name}: README ports table is stale (python -m seacosim.port_tables)"
    for variable in read_model_description(str(fmus[name])).modelVariables:
        assert f"| `{variable.name}` |" in text, f"{name} README lacks {variable.name}"


@pytest.mark.parametrize(("parameters", "warned"), [({}, True), ({"failed_thruster": 1}, False),
                                                    ({"failed_thruster": 0}, False)])
def test_the_plant_says_when_it_starts_with_a_thruster_failed_by_default(parameters, warned, fmus):
    """The start value failed_thruster = 1 (the paper's case) makes a_starboard do nothing: a host
    that never set it is told so at initialisation, once; one that chose it is not."""
    plant = instance(fmus["MedusaPlant"], "default_plant", parameters)
    try:
        said = [line for line in plant.log if "failed_thruster keeps its start value 1" in line]
        assert len(said) == int(warned)
        assert all(line.startswith("[Warning]") and "a_starboard has no effect" in line for line in said)
    finally:
        plant.free()
