"""The FMI 3.0 builds: valid, with the FMI 2.0 builds' ports, terminals that connect, equal to
their FMI 2.0 twins step by step and in the shipped systems, alone or mixed with FMI 2.0 FMUs,
and refusing bad input with FMI 3.0's statuses as the FMI 2.0 builds do."""

import math
import shutil
import zipfile
from ctypes import byref
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3String, fmi3ValueReference
from fmpy.validation import validate_fmu
from lxml import etree

import fmpy
from seacosim import reference_results as reference
from seacosim.components import COMPONENTS
from seacosim.fmu_folders import fmi3_folder
from seacosim.orchestration.homing.batch import simulate_batch
from seacosim.orchestration.homing.laws import law_coefficients
from seacosim.orchestration.homing.results import run_homing_system
from seacosim.orchestration.homing.runs import CHI0_WORST
from seacosim.orchestration.master import run
from seacosim.orchestration.shipped import FOLDER, SYSTEMS, TWIN_SUFFIX, TWINS
from seacosim.orchestration.system import load_system, value_type

from fmu_helpers import instance
from test_reference_results import fmu_rows

TERMINALS = "terminalsAndIcons/terminalsAndIcons.xml"
# (plant side, controller side, terminal) of each terminal a tool connects as one
CONNECTED = [("MedusaPlant", "FourierHoming", "homing"), ("MedusaPlant", "SwitchingHoming", "homing"),
             ("MedusaPlant", "MpcHoming", "state_feedback"), ("TortugaSteering", "TortugaAllocation", "steering")]


def close(a, b, tol=1e-12):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= tol * np.maximum(1.0, np.abs(b))))


@pytest.mark.parametrize("name", sorted(COMPONENTS))
def test_fmi3_fmu_validates_and_has_the_fmi2_ports(name, fmus, fmus3):
    assert fmus3[name].parent == fmi3_folder(fmus[name].parent)
    assert validate_fmu(str(fmus3[name])) == []
    two, three = (read_model_description(str(f[name])) for f in (fmus, fmus3))
    assert three.fmiVersion == "3.0" and three.coSimulation.canGetAndSetFMUstate
    assert three.coSimulation.canSerializeFMUstate and not three.coSimulation.needsExecutionTool
    assert not three.coSimulation.hasEventMode

    def ports(model):
        return [(v.name, v.causality, v.variability, value_type(v), v.declaredType and v.declaredType.unit,
                 v.min, v.max, v.description, v.start) for v in model.modelVariables if v.causality != "independent"]

    assert ports(three) == ports(two)
    time = [v for v in three.modelVariables if v.causality == "independent"]
    assert [(v.name, v.declaredType.unit) for v in time] == [("time", "s")]
    experiment = lambda model: (model.defaultExperiment.startTime, model.defaultExperiment.stopTime,  # noqa: E731
                                model.defaultExperiment.stepSize)
    assert experiment(three) == experiment(two)
    dependencies = lambda model: {u.variable.name: sorted(d.name for d in u.dependencies) for u in model.outputs}  # noqa
    assert dependencies(three) == dependencies(two)
    for model in (two, three):  # angles are displayed in degrees
        angle = next(t for t in model.typeDefinitions if t.unit == "rad")
        unit = next(u for u in model.unitDefinitions if u.name == "rad")
        assert angle.displayUnit == "deg" and [(d.name, d.factor) for d in unit.displayUnits] == [("deg", 180 / math.pi)]


@pytest.mark.parametrize("name", sorted({name for *pair, _ in CONNECTED for name in pair}))
def test_terminals_file_follows_the_fmi3_schema(name, fmus3):
    schema = etree.XMLSchema(file=str(Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3TerminalsAndIcons.xsd"))
    document = etree.fromstring(zipfile.ZipFile(fmus3[name]).read(TERMINALS))
    assert schema.validate(document), schema.error_log


def terminal(fmu, name):
    """(kind, matching rule, {member: causality}) of the FMU's terminal `name`, causalities from its
    modelDescription."""
    root = etree.fromstring(zipfile.ZipFile(fmu).read(TERMINALS))
    (node,) = [node for node in root.iterfind("Terminals/Terminal") if node.get("name") == name]
    causality = {v.name: v.causality for v in read_model_description(str(fmu)).modelVariables}
    members = {m.get("memberName"): causality[m.get("variableName")] for m in node.iterfind("TerminalMemberVariable")}
    return node.get("terminalKind"), node.get("matchingRule"), members


@pytest.mark.parametrize("plant, controller, name", CONNECTED)
def test_connected_terminals_match_member_by_member(plant, controller, name, fmus3):
    kind, rule, members = terminal(fmus3[plant], name)
    other_kind, other_rule, other_members = terminal(fmus3[controller], name)
    assert (kind, rule) == (other_kind, other_rule) and rule == "plug"
    assert set(members) == set(other_members) and members
    for member, causality in members.items():  # an output meets an input of the same member name
        assert {causality, other_members[member]} == {"input", "output"}, member
    assert "output" in members.values() and ("input" in members.values() or plant == "TortugaSteering")


@pytest.mark.parametrize("name", reference.names())
def test_fmi3_fmu_reproduces_the_reference_csv_like_its_fmi2_twin(name, fmus, fmus3):
    _, rows = reference.read(name)
    two, three = fmu_rows(name, fmus), fmu_rows(name, fmus3)
    assert close(three, two) and close(three, rows)


def drive(variable, k, j):
    """A deterministic input of step k for the j-th input: a wobble about its start, in its range."""
    value = float(variable.start or 0.0) + 0.2 * math.sin(0.3 * k + j)
    low = -math.inf if variable.min is None else float(variable.min)
    high = math.inf if variable.max is None else float(variable.max)
    return min(max(value, low), high)


@pytest.mark.parametrize("name", sorted(COMPONENTS))
def test_fmi3_twin_steps_like_the_fmi2_fmu(name, fmus, fmus3):
    """Both builds, stepped by fmpy with the same wobbling inputs, give the same outputs at every step."""
    steps = 30 if name != "MpcHoming" else 12  # a plan takes 0.05 - 0.8 s
    runs = []
    for build in (fmus, fmus3):
        inst = instance(build[name], f"twin_{name}")
        inputs = [v for v in inst.model.modelVariables if v.causality == "input"]
        rows = []
        for k in range(steps):
            inst.set([v.name for v in inputs], [drive(v, k, j) for j, v in enumerate(inputs)])
            rows.append(list(inst.get_outputs().values()))
            inst.fmu.doStep(k * 0.1, 0.1)
        rows.append(list(inst.get_outputs().values()))
        inst.free()
        runs.append(rows)
    assert close(runs[1], runs[0])


def system_rows(name, fmu_dir, stop_time):
    columns, rows = run(load_system(SYSTEMS[name], fmu_dir), stop_time=stop_time)
    return columns, np.array(rows)


@pytest.mark.parametrize("system, stop_time", [("medusa_fourier", 200.0), ("tortuga_steered", 10.0)])
def test_fmi3_system_equals_the_fmi2_system(system, stop_time, fmu_dir):
    columns, two = system_rows(system, fmu_dir, stop_time)
    columns3, three = system_rows(f"{system}_fmi3", fmu_dir, stop_time)
    assert columns3 == columns and close(three, two)


def test_fmi3_systems_are_generated_from_their_fmi2_systems():
    """No shipped SSD is a copy of another: a twin differs from its FMI 2.0 system only in its
    name, its description and its sources, which are the FMI 3.0 builds of the same components."""
    ssds = sorted(FOLDER.glob("*/SystemStructure.ssd"))
    assert len({ssd.read_bytes() for ssd in ssds}) == len(ssds) and not any(FOLDER.glob(f"*{TWIN_SUFFIX}"))
    for name in TWINS:
        original, twin = (etree.parse(str(SYSTEMS[n] / "SystemStructure.ssd")).getroot() for n in (name, name + TWIN_SUFFIX))
        assert twin.get("name") == name + TWIN_SUFFIX
        sources = [(e.get("source"), t.get("source")) for e, t in zip(original.iter("{*}Component"), twin.iter("{*}Component"))]
        assert sources and all(t == s.replace("resources/", "resources/fmi3/") for s, t in sources)
        for element in (original, twin):
            element.set("name", name)
            for component in element.iter("{*}Component"):
                component.set("source", "")
            element.find("{*}System").set("description", "")
        assert etree.tostring(original) == etree.tostring(twin)
        assert sorted(p.name for p in SYSTEMS[name].glob("*.ssv")) == sorted(p.name for p in SYSTEMS[name + TWIN_SUFFIX].glob("*.ssv"))


@pytest.mark.slow
def test_fmi3_homing_system_equals_the_batch_engine(fmu_dir):
    cosim = run_homing_system("medusa_fourier_fmi3", sets=["Controller.lambda=0.5"], fmu_dir=fmu_dir)
    batch = simulate_batch("fourier", CHI0_WORST, law_coefficients("fourier", 0.5))[0]
    assert cosim["J_ISE"] == pytest.approx(batch[0], rel=1e-9)
    assert cosim["J_E"] == pytest.approx(batch[1], rel=1e-9)
    assert cosim["t_first"] == pytest.approx(batch[2] * 0.1) and cosim["t_stay"] == pytest.approx(batch[3] * 0.1)


def test_mixed_fmi2_fmi3_system_equals_the_fmi2_system(tmp_path, fmu_dir):
    """The FMI 2.0 plant with the FMI 3.0 law and power model, in one system and in its .ssp."""
    folder = tmp_path / "medusa_mixed"
    shutil.copytree(SYSTEMS["medusa_fourier"], folder)
    ssd = folder / "SystemStructure.ssd"
    text = ssd.read_text()
    for name in ("FourierHoming", "ThrusterPower"):
        text = text.replace(f'source="resources/{name}.fmu"', f'source="resources/fmi3/{name}.fmu"')
    ssd.write_text(text)
    system = load_system(folder, fmu_dir)
    assert {c.name: c.model.fmiVersion for c in system.components.values()} == \
        {"Plant": "2.0", "Controller": "3.0", "Power": "3.0"}
    columns, mixed = run(system, stop_time=200.0)
    expected_columns, two = system_rows("medusa_fourier", fmu_dir, 200.0)
    assert columns == expected_columns and close(np.array(mixed), two)


# ---- bad input, through fmpy's FMI 3.0 API ----

def fmi3_instance(fmu, tmp_path, name="bad", **kwargs):
    """An instantiated FMU3Slave of `fmu` (extracted to tmp_path) and the list its log goes to."""
    model = read_model_description(str(fmu))
    folder = tmp_path / name
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    log = []
    slave = FMU3Slave(guid=model.guid, unzipDirectory=str(folder), modelIdentifier=model.coSimulation.modelIdentifier,
                      instanceName=name)
    slave.instantiate(logMessage=lambda env, status, category, message: log.append((status, message.decode())),
                      **kwargs)
    vr = {v.name: v.valueReference for v in model.modelVariables}
    return slave, vr, log


def statuses(call):
    try:
        call()
    except FMICallException as error:
        return error.status
    return 0


def test_fmi3_bad_input_is_refused_with_fmi3_statuses(fmus3, tmp_path):
    plant, vr, log = fmi3_instance(fmus3["MedusaPlant"], tmp_path)
    assert statuses(lambda: plant.setInt32([vr["substeps"]], [0])) == 0  # refused through the log, not taken
    assert any("substeps = 0 is outside" in message for status, message in log if status == 3)
    plant.setInt32([vr["substeps"]], [1])
    plant.enterInitializationMode(startTime=0.0)
    plant.exitInitializationMode()
    assert statuses(lambda: plant.setFloat64([vr["x"]], [1.0])) == 3  # an output
    assert statuses(lambda: plant.setFloat64([vr["x0"]], [1.0])) == 3  # a fixed parameter in step mode
    assert statuses(lambda: plant.getFloat64([999])) == 3
    assert statuses(lambda: plant.getInt64([vr["substeps"]])) == 3  # no Int64 variables
    assert statuses(lambda: plant.setFloat64([vr["time"]], [5.0])) == 3  # the independent variable
    assert statuses(lambda: plant.doStep(0.0, 0.0)) == 3  # step size <= 0
    assert statuses(lambda: plant.doStep(0.0, math.nan)) == 3
    assert statuses(plant.enterStepMode) == 3  # no event mode
    assert "must be > 0" in " ".join(message for _, message in log)
    plant.setFloat64([vr["a_port"]], [40.0])
    assert plant.doStep(0.0, 0.1) == (False, False, False, pytest.approx(0.1))
    assert plant.getFloat64([vr["time"]]) == [pytest.approx(0.1)]
    state = plant.getFMUState()
    before = plant.getFloat64([vr["x"], vr["u"]])
    plant.doStep(0.1, 0.1)
    after = plant.getFloat64([vr["x"], vr["u"]])
    plant.setFMUState(state)
    assert plant.getFloat64([vr["x"], vr["u"]]) == before
    plant.setFMUState(plant.deserializeFMUState(plant.serializeFMUState(state)))
    plant.doStep(0.1, 0.1)
    assert plant.getFloat64([vr["x"], vr["u"]]) == after  # the replay is bit-identical
    assert statuses(lambda: plant.deserializeFMUState(b"not a state")) == 3
    law, law_vr, law_log = fmi3_instance(fmus3["FourierHoming"], tmp_path, "law")
    assert statuses(lambda: law.deserializeFMUState(plant.serializeFMUState(state))) == 3  # another FMU's state
    assert any("not of this FMU, FourierHoming" in message for _, message in law_log)
    not_utf8 = law.dll.fmi3SetString(law.component, (fmi3ValueReference * 1)(law_vr["coefficients_file"]), 1,
                                     (fmi3String * 1)(b"\xff.csv"), 1)
    assert not_utf8 == 3 and any("UnicodeDecodeError" in message for _, message in law_log)
    assert law.getString([law_vr["coefficients_file"]]) == [""]  # nothing was set
    law.freeInstance()
    plant.freeFMUState(state)
    assert statuses(lambda: plant.setFloat64([vr["a_port"]], [math.nan])) == 0
    assert any("a_port = nan is not a finite number" in message for _, message in log)
    with pytest.raises(FMICallException) as discarded:  # a pending bad value: the step is discarded
        plant.doStep(0.2, 0.1)
    assert discarded.value.status == 2
    plant.setFloat64([vr["a_port"]], [40.0])  # a good value again: the run can go on
    assert plant.doStep(0.2, 0.1)[1] is False
    plant.terminate()
    plant.freeInstance()


def test_fmi3_discarded_step_asks_to_terminate_and_is_undone(fmus3, tmp_path):
    """A step that would leave a non-finite state is undone; the master is told to stop."""
    plant, vr, log = fmi3_instance(fmus3["MedusaPlant"], tmp_path)
    plant.enterInitializationMode(startTime=0.0)
    plant.setFloat64([vr["u0"]], [1e200])  # the quadratic damping overflows in one step
    plant.exitInitializationMode()
    event, terminate, early, last = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()
    status = plant.dll.fmi3DoStep(plant.component, fmi3Float64(0.0), fmi3Float64(0.1), fmi3Boolean(True),
                                  byref(event), byref(terminate), byref(early), byref(last))
    assert (status, terminate.value, last.value) == (2, True, 0.0)
    assert any("failed and was undone" in message for _, message in log)
    assert plant.getFloat64([vr["u"]]) == [1e200]
    plant.freeInstance()


def test_fmi3_instantiation_refuses_event_mode_and_a_wrong_token(fmus3, tmp_path):
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmi3_instance(fmus3["FourierHoming"], tmp_path, "events", eventModeUsed=True)
    model = read_model_description(str(fmus3["FourierHoming"]))
    with zipfile.ZipFile(fmus3["FourierHoming"]) as archive:
        archive.extractall(tmp_path / "token")
    log = []
    slave = FMU3Slave(guid="not-the-token", unzipDirectory=str(tmp_path / "token"),
                      modelIdentifier=model.coSimulation.modelIdentifier, instanceName="token")
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave.instantiate(logMessage=lambda env, status, category, message: log.append(message.decode()))
    assert any("instantiation token not-the-token does not match" in message for message in log)
    instance = slave.dll.fmi3InstantiateCoSimulation(b"no token", None, f"{tmp_path / 'token' / 'resources'}/".encode(),
                                                     False, False, False, False, None, 0, None, slave.logMessage,
                                                     slave.intermediateUpdate)
    assert not instance and any("instantiation token (null) does not match" in message for message in log)
