"""The FMUs against FMI 2.0's rules, driven through fmpy's FMU2Slave as a host drives them (and,
where no Python host will do, a C host or a subprocess): whatever a host gets wrong (an
unknown value reference, a state of another FMU, garbage bytes, a call out of order, time
going backwards) is refused with fmi2Error and a log line naming what is wrong, the process
survives and the instance goes on; outputs do not depend on how often a host reads them;
a model's exception is fmi2Discard or fmi2Error, never fmi2Fatal."""

import json
import math
import os
import random
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

from seacosim.components import COMPONENTS
from seacosim.orchestration.instance import Instance, RunError
from seacosim.orchestration.system import Component

from fmu_helpers import instance

HERE = Path(__file__).resolve().parent
DISCARD, ERROR = 2, 3
# parameters that keep a run short (MpcHoming: a 2 s window instead of 60 s)
QUICK = {"MpcHoming": {"window": 2.0, "sample": 1.0, "applied": 1.0}}


def started(fmu, name, parameters=None):
    """An initialised instance (fmu_helpers.instance) with QUICK's parameters for its FMU."""
    model = read_model_description(str(fmu)).modelName
    return instance(fmu, name, {**QUICK.get(model, {}), **(parameters or {})})


def refused(inst, call, *words, status=ERROR):
    """Run `call`, which the FMU must refuse with `status` and an error log line holding `words`."""
    seen = len(inst.log)
    with pytest.raises(FMICallException) as error:
        call()
    assert error.value.status == status
    lines = inst.log[seen:]
    assert any(line.startswith("[Error]") and all(word in line for word in words) for line in lines), lines
    return lines


def variables(inst, causality=None, variability=None):
    return [v for v in inst.model.modelVariables if (causality is None or v.causality == causality)
            and (variability is None or v.variability == variability)]


def real_outputs(inst):
    outputs = [v.valueReference for v in variables(inst, "output") if v.type == "Real"]
    return list(inst.fmu.getReal(outputs))


def input_signal(inst, k):
    """{input name: value} at step k: each input near its start value, within its range."""
    values = {}
    for i, v in enumerate(variables(inst, "input")):
        start = float(v.start)
        value = start + 0.1 * (abs(start) + 1.0) * math.sin(0.3 * k + i)
        lo = float(v.min) if v.min is not None else -math.inf
        hi = float(v.max) if v.max is not None else math.inf
        values[v.name] = min(max(value, lo), hi)
    return values


# ---- host crashes: a broken bundle, an unknown value reference, a foreign or garbage state ----

def _without(fmu, target, drop=(), change=None):
    """A copy of `fmu` without the members `drop` matches, loader.txt changed by `change`."""
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(target, "w") as copy:
        for info in source.infolist():
            if any(info.filename.startswith(d) for d in drop):
                continue
            data = source.read(info)
            if change and info.filename == "resources/loader.txt":
                data = change(data.decode()).encode()
            copy.writestr(info, data)
    return target


def test_a_broken_bundle_gives_null_at_instantiate_with_the_reason_and_the_host_goes_on(fmus, tmp_path):
    fmu = fmus["FourierHoming"]
    slave_module = next(n for n in zipfile.ZipFile(fmu).namelist() if n.startswith("resources/fourierhoming_"))
    cases = {
        "no_resources": (dict(drop=("resources/",)), "loader.txt is missing or names no slave"),
        "no_slave_module": (dict(drop=(slave_module,)), "slave module"),
        # without the MANIFEST the changed loader.txt is taken as it is
        "no_slave_class": (dict(drop=("resources/MANIFEST",),
                                change=lambda text: text.replace(":FourierHoming", ":NoSuchSlave")), "NoSuchSlave"),
        "changed_member": (dict(change=lambda text: text.replace(":FourierHoming", ":NoSuchSlave")),
                           "member resources/loader.txt is missing or damaged"),
        "wrong_guid": (dict(change=lambda text: text.replace("guid=", "guid=x")), "does not match this FMU's"),
    }
    for case, (how, reason) in cases.items():
        broken = _without(fmu, tmp_path / f"{case}.fmu", **how)
        with pytest.raises(RunError, match=reason):
            Instance(Component(case, broken, {}, read_model_description(str(broken))))
    # the process is unharmed: the intact FMU instantiates and runs
    good = started(fmu, "after_broken")
    good.fmu.doStep(0.0, 0.1)
    good.free()


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler (cc or gcc): the C host test is skipped")
    exe = tmp_path_factory.mktemp("c_host") / "fmu_host"
    subprocess.run([cc, "-O1", "-Wall", "-o", str(exe), str(HERE / "c_host" / "fmu_host.c"), "-ldl"], check=True)
    return exe


def test_a_c_host_gets_null_with_the_reason_for_a_missing_slave_module_or_a_bad_uri(c_host, fmus, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    model = read_model_description(str(fmus["MedusaPlant"]))
    for case in ("no slave module", "not a file URI", "remote host"):
        folder = tmp_path / case.replace(" ", "_")
        with zipfile.ZipFile(fmus["MedusaPlant"]) as archive:
            archive.extractall(folder)
        if case == "no slave module":
            next((folder / "resources").glob("medusaplant_*.py")).unlink()
        uri = {"no slave module": (folder / "resources").as_uri(), "not a file URI": "http://example.org/resources",
               "remote host": "file://otherhost" + str(folder / "resources")}[case]
        lib = folder / "binaries/linux64/MedusaPlant.so"
        done = subprocess.run([str(c_host), "instantiate", str(lib), uri, model.guid], capture_output=True, text=True,
                              env=env)
        assert (done.returncode, done.stdout.strip()) == (0, "NULL"), (case, done.stderr[-2000:])
        assert ("slave module" if case == "no slave module" else "is not a local file URI") in done.stderr


@pytest.mark.parametrize("name", list(COMPONENTS))
def test_an_unknown_value_reference_is_fmi2Error_naming_it_and_changes_nothing(name, fmus):
    inst = started(fmus[name], f"vr_{name}")
    n = len(inst.model.modelVariables)
    calls = {"fmi2GetReal": lambda vr: inst.fmu.getReal([vr]), "fmi2SetReal": lambda vr: inst.fmu.setReal([vr], [1.0]),
             "fmi2GetInteger": lambda vr: inst.fmu.getInteger([vr]),
             "fmi2SetInteger": lambda vr: inst.fmu.setInteger([vr], [1]),
             "fmi2GetBoolean": lambda vr: inst.fmu.getBoolean([vr]),
             "fmi2SetBoolean": lambda vr: inst.fmu.setBoolean([vr], [True]),
             "fmi2GetString": lambda vr: inst.fmu.getString([vr]),
             "fmi2SetString": lambda vr: inst.fmu.setString([vr], ["x"])}
    for vr in (n, n + 100, 2**31 - 1, 2**32 - 1):
        for call_name, call in calls.items():
            refused(inst, lambda: call(vr), call_name, f"value reference {vr} is not a variable of {name}")
    real = variables(inst, "input")[0]
    refused(inst, lambda: inst.fmu.getInteger([real.valueReference]), f"({real.name}) is of type Real, not Integer")
    # a call with one bad reference sets none of its values
    before = inst.fmu.getReal([real.valueReference])
    refused(inst, lambda: inst.fmu.setReal([real.valueReference, n], [before[0] + 0.01, 0.0]), f"value reference {n}")
    assert inst.fmu.getReal([real.valueReference]) == before
    inst.fmu.doStep(0.0, 0.1)  # the instance goes on
    inst.free()


def test_a_state_of_another_fmu_is_refused_in_memory_and_serialized(fmus):
    plant, law = started(fmus["MedusaPlant"], "plant_foreign"), started(fmus["FourierHoming"], "law_foreign")
    before = real_outputs(plant)
    foreign = law.fmu.getFMUstate()
    blob = law.fmu.serializeFMUstate(foreign)
    refused(plant, lambda: plant.fmu.setFMUstate(foreign), "fmi2SetFMUstate", "one of FourierHoming",
            "not of this FMU, MedusaPlant")
    refused(plant, lambda: plant.fmu.deSerializeFMUstate(blob), "fmi2DeSerializeFMUstate", "one of FourierHoming")
    refused(plant, lambda: plant.fmu.serializeFMUstate(foreign), "fmi2SerializedFMUstateSize", "one of FourierHoming")
    assert real_outputs(plant) == before
    plant.fmu.doStep(0.0, 0.1)
    law.fmu.freeFMUstate(foreign)
    plant.free(), law.free()


def _tampered(inst, change):
    """A serialized state of `inst` with its JSON changed by change(state)."""
    state = inst.fmu.getFMUstate()
    data = json.loads(inst.fmu.serializeFMUstate(state))
    inst.fmu.freeFMUstate(state)
    change(data)
    return json.dumps(data).encode()


def test_garbage_or_altered_state_bytes_are_refused_with_the_reason_and_the_instance_goes_on(fmus):
    plant, twin = started(fmus["MedusaPlant"], "plant_garbage"), started(fmus["MedusaPlant"], "plant_twin")
    values = lambda d: d["values"]  # noqa: E731
    garbage = {
        b"": "not a serialized FMU state",
        b"\x00\xff" * 50: "not a serialized FMU state",
        random.Random(11).randbytes(300): "not a serialized FMU state",
        b"[1, 2, 3]": "not an FMU state of a seacosim FMU",
        b"null": "not an FMU state of a seacosim FMU",
        b'{"fmu": "something else"}': "not an FMU state of a seacosim FMU",
        b"[" * 100_000: "fmi2DeSerializeFMUstate",  # too deep for the parser: RecursionError, still fmi2Error
        _tampered(plant, lambda d: d.update(build="seacosim_medusaplant_000000000000")): "not of this FMU",
        _tampered(plant, lambda d: values(d).update(x=math.nan)): "x = nan is not a finite number",
        _tampered(plant, lambda d: values(d).update(m_u=-1.0)): "m_u = -1.0 is outside",
        _tampered(plant, lambda d: values(d).update(failed_thruster=7)): "failed_thruster = 7 is outside",
        _tampered(plant, lambda d: values(d).update(failed_thruster=1.5)): "failed_thruster = 1.5, which is not an",
        _tampered(plant, lambda d: values(d).update(a_port="40")): "a_port = '40', which is not a number",
        _tampered(plant, lambda d: values(d).pop("psi")): "missing: psi",
        _tampered(plant, lambda d: values(d).update(bogus=1.0)): "unknown: bogus",
        _tampered(plant, lambda d: values(d).update(mode="flying")): "mode = 'flying'",
        _tampered(plant, lambda d: values(d).update(time=math.inf)): "time = inf",
    }
    before = real_outputs(plant)
    for data, reason in garbage.items():
        refused(plant, lambda: plant.fmu.deSerializeFMUstate(data), "fmi2DeSerializeFMUstate", reason)
    assert real_outputs(plant) == before
    for i in range(5):  # the instance runs on exactly as one that never saw those bytes
        for inst in (plant, twin):
            inst.set(["a_port"], [40.0])
            inst.fmu.doStep(i * 0.1, 0.1)
    assert real_outputs(plant) == real_outputs(twin)
    law = started(fmus["FourierHoming"], "law_garbage")
    bad_theta = _tampered(law, lambda d: values(d).update(theta={"ndarray": [1.0, 2.0]}))
    refused(law, lambda: law.fmu.deSerializeFMUstate(bad_theta), "theta =", "not a valid value of it")
    plant.free(), twin.free(), law.free()


RAW_POINTERS = '''
import ctypes, json, sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2FMUstate

fmu = sys.argv[1]
model = read_model_description(fmu)
slave = FMU2Slave(guid=model.guid, unzipDirectory=extract(fmu), modelIdentifier="MedusaPlant", instanceName="raw")
slave.instantiate()
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
zeros = ctypes.create_string_buffer(256)
state = slave.getFMUstate()
freed = state.value
slave.freeFMUstate(state)
results = {}
def attempt(label, call):
    try:
        call()
        results[label] = 0
    except FMICallException as error:
        results[label] = error.status
attempt("set NULL", lambda: slave.fmi2SetFMUstate(slave.component, fmi2FMUstate()))
attempt("set zeros", lambda: slave.fmi2SetFMUstate(slave.component, ctypes.cast(zeros, fmi2FMUstate)))
attempt("set freed", lambda: slave.fmi2SetFMUstate(slave.component, fmi2FMUstate(freed)))
attempt("serialize zeros", lambda: slave.serializeFMUstate(ctypes.cast(zeros, fmi2FMUstate)))
attempt("free zeros", lambda: slave.fmi2FreeFMUstate(slave.component, ctypes.byref(ctypes.cast(zeros, fmi2FMUstate))))
garbage = ctypes.cast(zeros, fmi2FMUstate)
attempt("get into zeros", lambda: slave.fmi2GetFMUstate(slave.component, ctypes.byref(garbage)))
attempt("step after all that", lambda: slave.doStep(0.0, 0.1))
component = slave.component
slave.fmi2FreeInstance(component)  # not slave.freeInstance(): that unloads the library too
attempt("step on a freed instance", lambda: slave.fmi2DoStep(component, 0.1, 0.1, 1))
print(json.dumps(results))
'''


def test_state_pointers_that_are_no_live_state_are_refused_not_dereferenced(fmus):
    """In a subprocess: a crash must fail this test, not take pytest with it."""
    done = subprocess.run([sys.executable, "-c", RAW_POINTERS, str(fmus["MedusaPlant"])], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    results = json.loads(done.stdout.strip().splitlines()[-1])
    assert results == {"set NULL": ERROR, "set zeros": ERROR, "set freed": ERROR, "serialize zeros": ERROR,
                       "free zeros": ERROR, "get into zeros": ERROR, "step after all that": 0,
                       "step on a freed instance": ERROR}
    assert (done.stdout + done.stderr).count("is not a live FMU state of a seacosim FMU") == 6


# ---- the FMI contract ----

@pytest.mark.parametrize("name", list(COMPONENTS))
def test_setting_an_output_is_refused(name, fmus):
    inst = started(fmus[name], f"output_{name}")
    before = real_outputs(inst)
    for v in variables(inst, "output"):
        set_value = inst.fmu.setReal if v.type == "Real" else inst.fmu.setInteger
        refused(inst, lambda: set_value([v.valueReference], [1]), f"{v.name} is an output (causality output)")
    assert real_outputs(inst) == before
    inst.free()


@pytest.mark.parametrize("name", list(COMPONENTS))
def test_a_fixed_parameter_cannot_change_after_initialisation_a_tunable_one_can(name, fmus):
    inst = started(fmus[name], f"fixed_{name}")
    setters = {"Real": inst.fmu.setReal, "Integer": inst.fmu.setInteger, "String": inst.fmu.setString}
    getters = {"Real": inst.fmu.getReal, "Integer": inst.fmu.getInteger,
               "String": lambda vrs: [s.decode() for s in inst.fmu.getString(vrs)]}  # fmpy gives bytes, takes str
    fixed = variables(inst, "parameter", "fixed")
    assert fixed
    for v in fixed:
        before = getters[v.type]([v.valueReference])
        refused(inst, lambda: setters[v.type]([v.valueReference], before), f"{v.name} is a fixed parameter",
                "after initialisation")
        assert getters[v.type]([v.valueReference]) == before
    for v in variables(inst, "parameter", "tunable"):  # MedusaPlant's failed_thruster and fault_time
        setters[v.type]([v.valueReference], getters[v.type]([v.valueReference]))
    inst.fmu.doStep(0.0, 0.1)
    inst.free()


def test_calls_out_of_fmi_order_are_refused_and_the_instance_recovers(fmus):
    inst = Instance(Component("order", fmus["MedusaPlant"], {}, read_model_description(str(fmus["MedusaPlant"]))))
    a_port = inst.variables["a_port"].valueReference
    refused(inst, lambda: inst.fmu.doStep(0.0, 0.1), "doStep at t = 0.0 refused", "not initialised")
    refused(inst, lambda: inst.fmu.exitInitializationMode(), "fmi2ExitInitializationMode is not allowed")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    refused(inst, lambda: inst.fmu.doStep(0.0, 0.1), "not initialised (mode 'initialization mode')")
    refused(inst, lambda: inst.fmu.setupExperiment(startTime=0.0), "fmi2SetupExperiment is not allowed")
    inst.fmu.exitInitializationMode()
    refused(inst, lambda: inst.fmu.enterInitializationMode(), "fmi2EnterInitializationMode is not allowed")
    inst.fmu.doStep(0.0, 0.1)
    inst.fmu.terminate()
    refused(inst, lambda: inst.fmu.doStep(0.1, 0.1), "doStep at t = 0.1 refused", "terminated")
    refused(inst, lambda: inst.fmu.setReal([a_port], [10.0]), "a_port cannot be set after fmi2Terminate")
    assert len(real_outputs(inst)) == 8  # outputs can still be read (pose, velocities, applied commands)
    inst.fmu.reset()  # and a reset instance starts over
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    inst.fmu.doStep(0.0, 0.1)
    inst.free()


def test_time_must_go_forward_in_finite_steps(fmus):
    plant = started(fmus["MedusaPlant"], "time")
    plant.set(["a_port"], [40.0])
    for i in range(1000):  # a master's t = i h: rounding of the sum of steps is no going back
        plant.fmu.doStep(i * 0.1, 0.1)
    assert plant.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(100.0, abs=1e-9)
    state = plant.fmu.getFMUstate()
    before = real_outputs(plant)
    for t, h, words in ((99.9, 0.1, "time cannot go backwards"), (0.0, 0.1, "time cannot go backwards"),
                        (math.nan, 0.1, "must be finite"), (math.inf, 0.1, "must be finite"),
                        (100.0, math.nan, "must be finite"), (100.0, math.inf, "must be finite"),
                        (100.0, 0.0, "step size 0.0 must be > 0"), (100.0, -0.1, "step size -0.1 must be > 0")):
        refused(plant, lambda: plant.fmu.doStep(t, h), "fmi2DoStep", words)
    assert real_outputs(plant) == before
    plant.fmu.doStep(100.0, 0.1)
    plant.fmu.doStep(100.1, 0.1)
    plant.fmu.setFMUstate(state)  # a restored state brings its own time: stepping from 100 again is right
    assert plant.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(100.0, abs=1e-9)
    plant.fmu.doStep(100.0, 0.1)
    plant.fmu.freeFMUstate(state)
    plant.free()


def test_a_restored_fourier_state_brings_its_coefficients(fmus):
    a, b = started(fmus["FourierHoming"], "lambda_05", {"lambda": 0.5}), started(fmus["FourierHoming"], "lambda_005")
    for inst in (a, b):
        inst.set(["x", "y", "psi"], [50.0, -30.0, 1.0])
    assert real_outputs(a) != real_outputs(b)
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    c = started(fmus["FourierHoming"], "lambda_005_again")
    b.fmu.setFMUstate(state)
    c.fmu.setFMUstate(c.fmu.deSerializeFMUstate(blob))
    reference = started(fmus["FourierHoming"], "lambda_005_reference")
    for inst in (a, b, c, reference):  # inputs set after the restore (unsaturated): lambda 0.5's coefficients
        inst.set(["x", "y", "psi"], [48.0, -28.0, 1.1])
    assert real_outputs(b) == real_outputs(a) == real_outputs(c) != real_outputs(reference)
    a.fmu.freeFMUstate(state)
    a.free(), b.free(), c.free(), reference.free()


@pytest.mark.parametrize("name", list(COMPONENTS))
def test_every_fmu_replays_bit_identically_from_a_restored_state_also_in_a_fresh_instance(name, fmus):
    inst = started(fmus[name], f"replay_{name}")

    def run(target, k0, n):
        out = []
        for k in range(k0, k0 + n):
            signal = input_signal(target, k)
            target.set(list(signal), list(signal.values()))
            out.append(real_outputs(target))
            target.fmu.doStep(k * 0.1, 0.1)
        return out + [real_outputs(target)]

    run(inst, 0, 12)
    state = inst.fmu.getFMUstate()
    blob = inst.fmu.serializeFMUstate(state)
    first = run(inst, 12, 12)
    inst.fmu.setFMUstate(state)
    assert run(inst, 12, 12) == first
    # a fresh instance, instantiated only: the serialized state is all it needs
    fresh = Instance(Component(f"fresh_{name}", fmus[name], {}, read_model_description(str(fmus[name]))))
    restored = fresh.fmu.deSerializeFMUstate(blob)
    fresh.fmu.setFMUstate(restored)
    assert run(fresh, 12, 12) == first
    inst.fmu.freeFMUstate(state), fresh.fmu.freeFMUstate(restored)
    inst.free(), fresh.free()


# ---- outputs do not depend on how often or when a host reads them ----

STEERING = (lambda k: {"beta_d": 0.4 + 0.06 * math.sin(0.5 * k), "rho_min": 0.6},  # beyond the 2-degree hysteresis
            lambda k: {"beta_d": 0.4 + 0.06 * math.sin(0.5 * k) + 0.5, "rho_min": 0.9})
MPC = (lambda k: {"x": 70.0 - 0.05 * k, "y": 70.0, "psi": 5.14, "u": 0.07, "v": 0.0, "r": 0.0},
       lambda k: {"x": 20.0, "y": -40.0, "psi": 1.0, "u": 0.0, "v": 0.0, "r": 0.01})


@pytest.mark.parametrize("name, signals", [("TortugaSteering", STEERING), ("MpcHoming", MPC)])
def test_sampled_controllers_give_the_same_outputs_however_often_a_host_reads(name, signals, fmus):
    """A host that reads once per step, one that reads every 6th step only and one that reads
    over and over, with other inputs in between, see the same outputs where they read."""
    signal, probe = signals
    steps, every = 36, 6

    def host(key, reads):
        inst = started(fmus[name], f"{name}_{key}")
        seen = {}
        for k in range(steps):
            if reads == "eager":
                real_outputs(inst)
                inst.set(list(probe(k)), list(probe(k).values()))
                real_outputs(inst), real_outputs(inst)
            inst.set(list(signal(k)), list(signal(k).values()))
            if reads != "rare" or k % every == 0:
                seen[k] = real_outputs(inst)
                if reads == "eager":
                    assert real_outputs(inst) == seen[k]
            inst.fmu.doStep(k * 0.1, 0.1)
        inst.free()
        return seen

    once, rare, eager = host("once", "once"), host("rare", "rare"), host("eager", "eager")
    assert eager == once
    assert rare == {k: once[k] for k in rare}
    assert len({tuple(v) for v in once.values()}) > 2  # the controller did change its outputs


# ---- a model's exception: fmi2Discard or fmi2Error, logged, never fmi2Fatal ----

def fmu_module(inst, module):
    """The FMU's own module `module` (e.g. "fmus.medusa_plant.fmu") as this process imported it."""
    slave = (Path(inst.unzipdir) / "resources/loader.txt").read_text().split("slave=")[1].split(":")[0]
    name, digest = slave.rsplit("_", 1)
    return sys.modules[f"seacosim_{name}_{digest}.{module}"]


def test_an_exception_in_a_model_is_discard_or_error_with_its_message_never_fatal(fmus, monkeypatch):
    plant = started(fmus["MedusaPlant"], "raising_plant")
    plant.set(["a_port"], [40.0])
    module = fmu_module(plant, "fmus.medusa_plant.fmu")
    step, before = module.step, real_outputs(plant)

    def raising(error):
        def fail(*args):
            raise error
        return fail

    monkeypatch.setattr(module, "step", raising(RuntimeError("boom in the model")))
    refused(plant, lambda: plant.fmu.doStep(0.0, 0.1), "doStep at t = 0.0 failed and was undone",
            "RuntimeError: boom in the model")
    monkeypatch.setattr(module, "step", raising(SystemExit(3)))  # not even that ends the host
    refused(plant, lambda: plant.fmu.doStep(0.0, 0.1), "fmi2DoStep failed: SystemExit")
    monkeypatch.setattr(module, "step", raising(ZeroDivisionError("division by zero")))
    refused(plant, lambda: plant.fmu.doStep(0.0, 0.1), "failed and was undone: division by zero", status=DISCARD)
    # a discarded step: the slave asks to stop (fmpy's simulate_fmu would retry it for ever), at t = 0
    assert plant.fmu.getBooleanStatus(fmi2Terminated) is True
    assert plant.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.0
    assert real_outputs(plant) == before
    monkeypatch.setattr(module, "step", step)
    plant.fmu.doStep(0.0, 0.1)
    assert plant.fmu.getBooleanStatus(fmi2Terminated) is False
    assert real_outputs(plant) != before
    plant.free()

    law = instance(fmus["FourierHoming"], "raising_law")
    module = fmu_module(law, "controllers.fourier_homing.fmu")
    monkeypatch.setattr(module, "fourier_law", raising(KeyError("theta")))
    refused(law, lambda: real_outputs(law), "fmi2GetReal failed: KeyError")
    monkeypatch.undo()
    assert len(real_outputs(law)) == 2
    law.free()

    law = Instance(Component("raising_init", fmus["FourierHoming"], {},
                             read_model_description(str(fmus["FourierHoming"]))))
    module = fmu_module(law, "controllers.fourier_homing.fmu")
    law.fmu.setupExperiment(startTime=0.0)
    law.fmu.enterInitializationMode()
    monkeypatch.setattr(module, "theta_for_lambda", raising(OSError("disk gone")))
    refused(law, lambda: law.fmu.exitInitializationMode(), "fmi2ExitInitializationMode failed: OSError: disk gone")
    monkeypatch.undo()
    law.fmu.exitInitializationMode()  # still in initialisation mode: the host may try again
    law.fmu.doStep(0.0, 0.1)
    law.free()


FMPY_SIMULATE = '''
import json, sys
from fmpy import simulate_fmu
result = simulate_fmu(sys.argv[1], stop_time=1.0, step_size=0.1, start_values={"m_u": -1.0})
print(json.dumps([float(t) for t in result["time"]]))
'''


def test_fmpy_simulate_fmu_stops_at_a_refused_step_instead_of_retrying_it_for_ever(fmus):
    done = subprocess.run([sys.executable, "-c", FMPY_SIMULATE, str(fmus["MedusaPlant"])], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout.strip().splitlines()[-1]) == [0.0, 0.0]  # the start, then where it stopped
    assert done.stdout.count("doStep at t = 0.0 refused: m_u = -1.0 is outside") == 1


# ---- outputs are computed once per change: a read never gives a value of earlier inputs ----

def test_reads_follow_every_set_step_tunable_change_and_restore_exactly(fmus):
    """The slave keeps its outputs and parameter tuples until something they depend on changes;
    here every read is compared with the model run by hand on the same values, bit for bit."""
    from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions, step
    plant = started(fmus["MedusaPlant"], "cached_plant")
    vrs = {v.name: v.valueReference for v in plant.model.modelVariables}
    pose = ["x", "y", "psi", "u", "v", "r"]
    state, params, failed = (70.26, 70.26, 5.14, 0.0, 0.0, 0.0), MedusaParams(), 1
    for i in range(30):
        a_port, a_starboard = 20.0 + i, 35.0 - i
        plant.fmu.getReal([vrs[n] for n in pose])  # a read before the set must not stick
        plant.fmu.setReal([vrs["a_port"], vrs["a_starboard"]], [a_port, a_starboard])
        if i == 10:  # the tunable failed thruster, changed mid-run, acts from this step on
            failed = 0
            plant.fmu.setInteger([vrs["failed_thruster"]], [failed])
        if i == 20:
            saved = plant.fmu.getFMUstate()
            saved_state = state
        state = tuple(map(float, step(state, a_port, a_starboard, i * 0.1, 0.1, PlantConditions(1, failed, 0.0), params)))
        plant.fmu.doStep(i * 0.1, 0.1)
        assert tuple(plant.fmu.getReal([vrs[n] for n in pose])) == state
    plant.fmu.setFMUstate(saved)
    assert tuple(plant.fmu.getReal([vrs[n] for n in pose])) == saved_state
    plant.fmu.freeFMUstate(saved)
    plant.free()

    from seacosim.fmus.thruster_power.model import PowerParams, blade_angle_terms, thruster_power
    power = started(fmus["ThrusterPower"], "cached_power")
    vrs = {v.name: v.valueReference for v in power.model.modelVariables}
    params = PowerParams()
    for a, u, r in [(30.0, 0.6, 0.05), (30.0, 0.6, 0.05), (-12.0, 0.2, -0.1), (55.0, 0.9, 0.0)]:
        power.fmu.setReal([vrs["a"], vrs["u"], vrs["r"]], [a, u, r])
        expected = params.P_p + thruster_power(a, u, r, params.l_y, params, blade_angle_terms(params))
        assert power.fmu.getReal([vrs["P"]]) == [float(expected)]
    power.free()


def test_one_model_evaluation_per_set_of_inputs_and_parameter_terms_once(fmus, monkeypatch):
    """A call set (set a, u, r; doStep; get P, E, I, n) evaluates the L-model once and its blade
    angles (parameters only) once for the run; FourierHoming's two commands are one law."""
    power = started(fmus["ThrusterPower"], "counted_power")
    vrs = {v.name: v.valueReference for v in power.model.modelVariables}
    module = fmu_module(power, "fmus.thruster_power.fmu")
    calls = {"operating_point": 0, "blade_angle_terms": 0}
    for name in calls:
        def counted(*args, _name=name, _fn=getattr(module, name)):
            calls[_name] += 1
            return _fn(*args)
        monkeypatch.setattr(module, name, counted)
    outputs = [vrs[n] for n in ("P", "E", "I", "n")]
    for i, a in enumerate((30.0, 31.0, 32.0)):
        power.fmu.setReal([vrs["a"], vrs["u"], vrs["r"]], [a, 0.6, 0.05])
        power.fmu.doStep(0.1 * i, 0.1)
        power.fmu.getReal(outputs)
    assert calls == {"operating_point": 3, "blade_angle_terms": 1}
    power.free()

    law = started(fmus["FourierHoming"], "counted_law")
    vrs = {v.name: v.valueReference for v in law.model.modelVariables}
    module = fmu_module(law, "controllers.fourier_homing.fmu")
    evaluations = []
    fourier_law = module.fourier_law
    monkeypatch.setattr(module, "fourier_law", lambda *args: evaluations.append(args) or fourier_law(*args))
    for i, x in enumerate((70.0, 69.0)):
        law.fmu.setReal([vrs["x"], vrs["y"], vrs["psi"]], [x, 70.0, 5.1])
        law.fmu.doStep(0.1 * i, 0.1)
        a_port, a_starboard = law.fmu.getReal([vrs["a_port"], vrs["a_starboard"]])
        assert (a_port, a_starboard) == tuple(map(float, fourier_law(*evaluations[-1])))
    assert len(evaluations) == 2
    law.free()


def test_a_sampled_controller_solves_once_per_sample_whatever_the_rounding_of_the_masters_time(fmus, monkeypatch):
    """MpcHoming re-plans every `applied` s: a read at the slave's time (the sum of its steps)
    and the doStep at the master's t = i h, which differ by rounding (20.000000000000004 against
    20.0), are one communication point and one solve (they were two at a third of the samples)."""
    mpc = started(fmus["MpcHoming"], "counted_mpc")
    vrs = {v.name: v.valueReference for v in mpc.model.modelVariables}
    module = fmu_module(mpc, "controllers.mpc_homing.fmu")
    solves = []
    plan = module.plan
    monkeypatch.setattr(module, "plan", lambda *args: solves.append(args[0]) or plan(*args))
    for i in range(61):  # a plan a second (QUICK), read as a Gauss-Seidel master reads it
        mpc.fmu.getReal([vrs["a_port"]])
        mpc.fmu.doStep(i * 0.1, 0.1)
    assert len(solves) == 7  # t = 0, 1, ..., 6 s
    mpc.free()


def test_a_non_finite_feedthrough_output_is_refused_when_read(fmus, monkeypatch):
    """P depends on the inputs it is read with, so it is checked at the read; E, the state, at doStep."""
    power = started(fmus["ThrusterPower"], "nan_power")
    vrs = {v.name: v.valueReference for v in power.model.modelVariables}
    module = fmu_module(power, "fmus.thruster_power.fmu")
    monkeypatch.setattr(module, "operating_point", lambda *args: (1.0, math.nan, math.nan))
    power.fmu.setReal([vrs["a"]], [30.0])
    refused(power, lambda: power.fmu.getReal([vrs["P"]]), "P = nan", "not returned")
    refused(power, lambda: power.fmu.doStep(0.0, 0.1), "failed and was undone", "non-finite E", status=DISCARD)
    assert power.fmu.getReal([vrs["E"], vrs["n"]])[0] == 0.0  # a state output is still read, unchanged
    power.free()
