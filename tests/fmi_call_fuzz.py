"""A seeded random host for one FMU, run as a subprocess by test_fmi_call_fuzz.py (a crash must
fail the test, not take pytest with it): `python fmi_call_fuzz.py FMU SEED CALLS` makes CALLS
FMI calls in random order with random arguments (values out of range, NaN, inf, wrong value
references, steps of any size, states saved, restored, serialized and freed, resets, calls out of
FMI's order) and prints one JSON object: the count of each call and status, and what broke the
rules (a Fatal status, an exception other than fmpy's FMICallException, an OK read of a
non-finite value, an instance that does not run again after a reset)."""

import json
import math
import random
import sys
import time
from collections import Counter

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from seacosim.orchestration.instance import Instance
from seacosim.orchestration.system import Component

# parameters that keep a step cheap, set after every reset, and not fuzzed (MpcHoming: a 2 s
# window instead of 60 s, so that a plan is a solve of two samples)
QUICK = {"MpcHoming": {"window": 2.0, "sample": 1.0, "applied": 1.0}}
REALS = [0.0, 1.0, -1.0, 0.5, 5.14, 60.0, 100.0, 1e308, -1e308, 5e-324, math.nan, math.inf, -math.inf]
INTEGERS = [0, 1, 2, 3, -1, 2**31 - 1, -(2**31)]
STRINGS = ["", "/dev/zero", "/nonexistent/table.csv", "0.05", "b8", "\u00e9\u00e8", "x" * 300]
STEPS = [0.1] * 12 + [0.05, 1.0, 0.0, -0.1, math.nan, math.inf, 1e9]


def fuzz(fmu, seed, calls):
    rng = random.Random(seed)
    model = read_model_description(fmu)
    name = model.modelName
    inst = Instance(Component("fuzz", fmu, {}, model))
    driver = inst.fmu
    quick = QUICK.get(name, {})
    variables = [v for v in model.modelVariables if v.name not in quick]
    by_type = {kind: [v.valueReference for v in variables if v.type in types]
               for kind, types in (("real", ("Real", "Float64")), ("integer", ("Integer", "Int32")),
                                   ("boolean", ("Boolean",)), ("string", ("String",)))}
    outputs = [v.valueReference for v in model.modelVariables if v.causality == "output"
               and v.type in ("Real", "Float64")]
    quick_vrs = {v.name: v.valueReference for v in model.modelVariables if v.name in quick}
    counts, broken, states = Counter(), [], []
    t = 0.0

    def refs(kind):
        pool = by_type[kind] or [10_000]
        chosen = rng.sample(pool, rng.randint(1, min(3, len(pool))))
        return chosen + ([rng.choice([10_000, 2**32 - 1])] if rng.random() < 0.05 else [])

    def start():
        nonlocal t
        driver.setupExperiment(startTime=0.0)
        driver.enterInitializationMode()
        if quick:
            driver.setReal(list(quick_vrs.values()), [quick[n] for n in quick_vrs])
        driver.exitInitializationMode()
        t = 0.0

    def step():
        nonlocal t
        h = rng.choice(STEPS)
        at = t if rng.random() < 0.9 else rng.choice([t - 0.1, t + 5.0, math.nan])
        driver.doStep(currentCommunicationPoint=at, communicationStepSize=h)
        t = at + h

    def reset():
        """Reset, and mostly initialise again at once (a host that resets to run again)."""
        nonlocal t
        driver.reset()
        t = 0.0
        if rng.random() < 0.9:
            start()

    def read_outputs():
        values = driver.getReal(outputs)
        if not all(map(math.isfinite, values)):
            broken.append(f"an OK read of outputs gave {values}")

    def save():  # a state with the time it holds
        states.append((driver.getFMUstate(), t))

    def restore():
        nonlocal t
        if states:
            state, t_state = rng.choice(states)
            driver.setFMUstate(state)
            t = t_state

    def release():
        if states:
            driver.freeFMUstate(states.pop(rng.randrange(len(states)))[0])

    def round_trip():
        if states:
            state, t_state = rng.choice(states)
            data = driver.serializeFMUstate(state)
            if rng.random() < 0.3:  # a damaged copy
                at = rng.randrange(len(data))
                data = data[:at] + bytes([data[at] ^ 0x20]) + data[at + 1:]
            states.append((driver.deSerializeFMUstate(data), t_state))

    operations = {
        "getReal": lambda: driver.getReal(refs("real")),
        "getInteger": lambda: driver.getInteger(refs("integer")),
        "doStep": step, "readOutputs": read_outputs, "getFMUstate": save, "setFMUstate": restore,
        "freeFMUstate": release, "serialize": round_trip, "reset": reset, "start": start,
        "enterInitializationMode": lambda: driver.enterInitializationMode(),
        "exitInitializationMode": lambda: driver.exitInitializationMode(), "terminate": lambda: driver.terminate(),
    }

    starts = {v.valueReference: v.start for v in variables}
    bounds = {v.valueReference: (v.min, v.max) for v in variables}

    def plausible(vr, pool):
        """Most values near the variable's start and inside its range, so that runs go on; the
        rest from `pool` (NaN, inf, bounds' neighbours...)."""
        start = starts.get(vr)
        if rng.random() < 0.05 or start is None or isinstance(pool[0], (bool, str)):
            return rng.choice(pool)
        if isinstance(pool[0], int):
            return int(float(start))
        low, high = (float(b) if b is not None else None for b in bounds[vr])
        value = float(start) * (1 + rng.uniform(-0.2, 0.2)) + rng.uniform(-0.1, 0.1)
        return min(max(value, low if low is not None else value), high if high is not None else value)

    def set_values(kind, setter, pool):
        chosen = refs(kind)
        setter(chosen, [plausible(vr, pool) for vr in chosen])

    operations["setReal"] = lambda: set_values("real", driver.setReal, REALS)
    if by_type["integer"]:
        operations["setInteger"] = lambda: set_values("integer", driver.setInteger, INTEGERS)
    if by_type["boolean"]:
        operations["setBoolean"] = lambda: set_values("boolean", driver.setBoolean, [True, False])
    if by_type["string"]:
        operations["setString"] = lambda: set_values("string", driver.setString, STRINGS)
    weights = {"setReal": 6, "getReal": 3, "doStep": 8, "readOutputs": 3, "getFMUstate": 1, "setFMUstate": 1,
               "freeFMUstate": 1, "serialize": 1, "reset": 0.5, "start": 0.5, "enterInitializationMode": 0.2,
               "exitInitializationMode": 0.2, "terminate": 0.05}
    names = list(operations)
    began = time.perf_counter()
    start()
    for _ in range(calls):
        op = rng.choices(names, [weights.get(n, 2) for n in names])[0]
        try:
            operations[op]()
            outcome = "OK"
        except FMICallException as error:
            outcome = {1: "Warning", 2: "Discard", 3: "Error"}.get(error.status, f"status {error.status}")
            if error.status not in (1, 2, 3):
                broken.append(f"{op}: status {error.status}")
        except Exception as error:  # noqa: BLE001 - what a host must never see
            outcome = "exception"
            broken.append(f"{op}: {type(error).__name__}: {error}")
        counts[f"{op} {outcome}"] += 1
    elapsed = time.perf_counter() - began
    try:  # the instance recovers: reset, initialise, five good steps
        driver.reset()
        start()
        for _ in range(5):
            driver.doStep(currentCommunicationPoint=t, communicationStepSize=0.1)
            t += 0.1
        read_outputs()
    except FMICallException as error:
        broken.append(f"no recovery after a reset: {error}")
    for state, _ in states:
        try:
            driver.freeFMUstate(state)
        except FMICallException:
            pass
    inst.free()
    return {"model": name, "calls": sum(counts.values()), "seconds": elapsed, "counts": dict(counts),
            "broken": broken}


if __name__ == "__main__":
    print(json.dumps(fuzz(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))))
