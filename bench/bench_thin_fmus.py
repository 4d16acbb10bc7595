"""What the FMUs' guards cost: microseconds per macro step of the 3-FMU MEDUSA homing system
(MedusaPlant, FourierHoming, ThrusterPower) built as the project's FMUs, against the same system
built from bare pythonfmu slaves, measured side by side in one run.

A bare slave is the project's wrapper class with its checked FMI calls (get/set, doStep) replaced
by pythonfmu's own, built by pythonfmu's FmuBuilder with its own binary: the same ports and the
same model calls, none of the guards (value checks, undo, FMI state machine, output checks).

The loops on live instances are timed in blocks of 500 steps, the two builds' blocks taken in
turn, and the best block of each counts: on a shared machine the best is the one least
disturbed. The project master instantiates per run, so its figure is the difference of a
6000-step and a 1000-step run (bench_master.per_step), best of five pairs. Needs `make fmus`."""

import sys
import tempfile
import time
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

sys.path.insert(0, str(Path(__file__).parent))
from bench_master import FMUS, H, RawLoop, master, per_step  # noqa: E402
from machine import describe  # noqa: E402

from pythonfmu.builder import FmuBuilder  # noqa: E402

from seacosim.components import COMPONENTS  # noqa: E402
from seacosim.orchestration.algorithms import GAUSS_SEIDEL  # noqa: E402
from seacosim.orchestration.instance import Instance  # noqa: E402
from seacosim.orchestration.shipped import SYSTEMS  # noqa: E402
from seacosim.orchestration.system import load_system  # noqa: E402

SYSTEM_FMUS = ("MedusaPlant", "FourierHoming", "ThrusterPower")
COMPONENT_OF = {"MedusaPlant": "Plant", "FourierHoming": "Controller", "ThrusterPower": "Power"}
# inputs held for the one-FMU loops: a turning vehicle with the starboard thruster failed
INPUTS = {"MedusaPlant": {"a_port": 30.0, "a_starboard": 0.0}, "FourierHoming": {"x": 70.0, "y": 70.0, "psi": 5.1},
          "ThrusterPower": {"a": 30.0, "u": 0.6, "r": 0.05}}
TARGET = 1.5  # issue 12: the guarded system within 1.5x of the bare one
BLOCK, BLOCKS = 500, 9

BARE_SCRIPT = '''from pathlib import Path

import pythonfmu

from seacosim.fmi2_slave import Fmi2Slave as _Binding
from seacosim.{module} import {name} as _Component


class _Bare(_Component, _Binding):
    """{name} without the guards: pythonfmu's own get/set, doStep straight to the model."""

    get_real, set_real = pythonfmu.Fmi2Slave.get_real, pythonfmu.Fmi2Slave.set_real
    get_integer, set_integer = pythonfmu.Fmi2Slave.get_integer, pythonfmu.Fmi2Slave.set_integer

    def resource(self, path):  # the data files of the installed package
        return Path(path)

    def do_step(self, current_time, step_size):
        self.time = current_time
        self.advance(current_time, step_size)
        self.time = current_time + step_size
        return True


Fmi2Slave = _Bare


class {name}(Fmi2Slave):
    pass
'''


def build_bare(folder, fmus=FMUS):
    """The bare FMUs of the homing system into `folder`, named as the project's (in `fmus`) so that
    the shipped system loads them. Each gets the project FMU's modelDescription.xml (its own GUID
    kept): the same ports, units and output dependencies, which Gauss-Seidel's ordering needs."""
    for name in SYSTEM_FMUS:
        script = Path(folder) / f"bare_{name.lower()}.py"
        script.write_text(BARE_SCRIPT.format(module=COMPONENTS[name].module, name=name))
        fmu = FmuBuilder.build_FMU(script, dest=folder, needsExecutionTool=False)
        with zipfile.ZipFile(fmu) as archive:
            members = {info.filename: archive.read(info) for info in archive.infolist()}
        with zipfile.ZipFile(Path(fmus) / f"{name}.fmu") as archive:
            description = ET.fromstring(archive.read("modelDescription.xml"))
        description.set("guid", ET.fromstring(members["modelDescription.xml"]).get("guid"))
        members["modelDescription.xml"] = ET.tostring(description, encoding="utf-8", xml_declaration=True)
        with zipfile.ZipFile(fmu, "w") as archive:
            for filename, data in members.items():
                archive.writestr(filename, data)


class OneFmu:
    """setReal + doStep + getReal (every output) on one live instance of an FMU of the system."""

    def __init__(self, name, fmus):
        self.inst = Instance(load_system(SYSTEMS["medusa_fourier"], fmus).components[COMPONENT_OF[name]])
        self.inputs = [self.inst.variables[v].valueReference for v in INPUTS[name]]
        self.values = list(INPUTS[name].values())
        fmu = self.inst.fmu
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        self.i = 0

    def steps(self, n):
        fmu = self.inst.fmu
        for i in range(self.i, self.i + n):
            fmu.setReal(self.inputs, self.values)
            fmu.doStep(i * H, H)
            fmu.getReal(self.inst.output_vrs)
        self.i += n

    def close(self):
        self.inst.free()


def best_blocks(guarded, bare):
    """Best microseconds per step of each live loop, over BLOCKS blocks taken in turn."""
    best = [float("inf"), float("inf")]
    for _ in range(BLOCKS):
        for k, loop in enumerate((guarded, bare)):
            t0 = time.perf_counter()
            loop.steps(BLOCK)
            best[k] = min(best[k], (time.perf_counter() - t0) / BLOCK * 1e6)
    return best


def main():
    missing = [name for name in SYSTEM_FMUS if not (FMUS / f"{name}.fmu").is_file()]
    if missing:
        sys.exit(f"{', '.join(missing)} missing in {FMUS}: run `make fmus` first")
    print(f"machine: {describe()}")
    print("MEDUSA homing system, microseconds per macro step (project FMUs | bare pythonfmu slaves | ratio):")
    with tempfile.TemporaryDirectory(prefix="bare_fmus_") as bare:
        build_bare(bare)
        loops = {"raw FMI calls of a Gauss-Seidel step": lambda fmus: RawLoop(fmus),
                 **{f"{name}: setReal + doStep + getReal": lambda fmus, name=name: OneFmu(name, fmus)
                    for name in SYSTEM_FMUS}}
        for label, make in loops.items():
            guarded, plain = make(FMUS), make(Path(bare))
            try:
                report(label, *best_blocks(guarded, plain))
            finally:
                guarded.close()
                plain.close()
        pairs = [(per_step(master(GAUSS_SEIDEL, FMUS), long=6000, repeats=1),
                  per_step(master(GAUSS_SEIDEL, Path(bare)), long=6000, repeats=1)) for _ in range(5)]
        report("project master, Gauss-Seidel", min(p[0] for p in pairs), min(p[1] for p in pairs))


def report(label, guarded, bare):
    print(f"  {label:44s} {guarded:7.1f} | {bare:7.1f} | {guarded / bare:4.2f}x (target <= {TARGET}x)", flush=True)


if __name__ == "__main__":
    main()
