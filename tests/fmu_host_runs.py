"""FMU runs in a fresh host process, for tests that need one (another Python environment, an
RSS measurement, a crash that must not take pytest with it). Prints one JSON object.

python THIS once FMU_DIR [NAME ...]
    each FMU (or those named) once through FMU2Slave: {name: "ok" or the log of the failure}, and whether the
    process imported numba
python THIS cycles FMU_DIR CYCLES WARMUP
    instantiate / step / free / delete the extraction folder, over and over, the way hosts that
    manage folders differently from ours do: CYCLES rounds, each running every FMU of FMU_DIR
    once (one instantiate / step / free / delete cycle each), interleaved, alternately through fmpy's
simulate_fmu (which extracts to a temporary folder and deletes it afterwards) and through
fmpy's FMU2Slave or FMU3Slave on a folder this script extracts and deletes. Prints one JSON object: the number of
FMU runs, the failures, whether every run of an FMU gave the same outputs, and the RSS growth
per round and per FMU cycle, measured over CYCLES rounds after WARMUP rounds (the allocator's
and numba's own warm-up).
"""

import gc
import json
import shutil
import sys
from pathlib import Path

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

# parameters that keep a run short (MpcHoming: a 2 s window instead of 60 s)
START_VALUES = {"MpcHoming": {"window": 2.0, "sample": 1.0, "applied": 1.0}}
STEP, STEPS = 0.1, 2


def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def through_simulate_fmu(fmu, model):
    result = simulate_fmu(str(fmu), stop_time=STEP * STEPS, step_size=STEP, output_interval=STEP,
                          start_values=START_VALUES.get(model.modelName, {}))
    return [float(v) for v in result[-1]][1:]


def through_slave(fmu, model, log=None):
    """A short run through FMU2Slave, or FMU3Slave behind the master's FMI 2.0 calls (Fmi3Driver)."""
    folder = extract(str(fmu))
    try:
        fmi3 = model.fmiVersion.startswith("3")
        if fmi3:  # here only: the hosts of other environments run FMI 2.0 FMUs without seacosim
            from seacosim.orchestration.fmi3_driver import Fmi3Driver
        slave = (Fmi3Driver if fmi3 else FMU2Slave)(guid=model.guid, unzipDirectory=folder,
                                                   modelIdentifier=model.coSimulation.modelIdentifier,
                                                   instanceName="cycle")
        if fmi3:
            slave.instantiate(lambda status, message: log is not None and log.append(message))
        elif log is None:
            slave.instantiate()
        else:
            slave.instantiate(callbacks=_callbacks(log))
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        values = START_VALUES.get(model.modelName, {})
        variables = {v.name: v.valueReference for v in model.modelVariables}
        if values:
            slave.setReal([variables[name] for name in values], list(values.values()))
        slave.exitInitializationMode()
        for i in range(STEPS):
            slave.doStep(currentCommunicationPoint=i * STEP, communicationStepSize=STEP)
        outputs = [v.valueReference for v in model.modelVariables
                   if v.causality == "output" and v.type in ("Real", "Float64")]
        result = list(slave.getReal(outputs))
        slave.terminate()
        slave.freeInstance()
        return result
    finally:
        shutil.rmtree(folder, ignore_errors=True)


_KEEP = []


def _callbacks(log):
    from ctypes import byref

    from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, message: log.append(message.decode()))
    callbacks.allocateMemory = defaultCallbacks.allocateMemory
    callbacks.freeMemory = defaultCallbacks.freeMemory
    addLoggerProxy(byref(callbacks))
    _KEEP.append(callbacks)
    return callbacks


def once(fmu_dir, names=()):
    result = {}
    for fmu in sorted(Path(fmu_dir).glob("*.fmu")):
        if names and fmu.stem not in names:
            continue
        log = []
        try:
            through_slave(fmu, read_model_description(str(fmu)), log)
            result[fmu.stem] = "ok"
        except Exception as error:
            result[fmu.stem] = " | ".join(log) or str(error)
    print(json.dumps({"runs": result, "numba_imported": "numba" in sys.modules}))


def cycles(fmu_dir, cycles, warmup):
    fmus = sorted(Path(fmu_dir).glob("*.fmu"))
    models = {fmu: read_model_description(str(fmu)) for fmu in fmus}
    first = {}
    failures, same, runs = [], True, 0
    start = None
    for cycle in range(warmup + cycles):
        if cycle == warmup:
            gc.collect()
            start = rss()
        for k, fmu in enumerate(fmus):
            how = through_simulate_fmu if (cycle + k) % 2 else through_slave
            try:
                outputs = how(fmu, models[fmu])
            except Exception as error:  # report, keep going: the test names what failed
                failures.append(f"cycle {cycle} {fmu.name} via {how.__name__}: {error}")
                continue
            runs += 1
            key = (fmu.name, how.__name__)
            same &= first.setdefault(key, outputs) == outputs
    gc.collect()
    growth = rss() - start
    print(json.dumps({"fmus": [fmu.name for fmu in fmus], "runs": runs, "failures": failures[:10],
                      "same_outputs": same, "rss_growth_per_round": growth / cycles,
                      "rss_growth_per_fmu_cycle": growth / (cycles * len(fmus)), "cycles": cycles, "warmup": warmup}))


if __name__ == "__main__":
    if sys.argv[1] == "once":
        once(sys.argv[2], sys.argv[3:])
    else:
        cycles(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
