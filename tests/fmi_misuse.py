"""A host that breaks FMI's rules on purpose, run as a subprocess by test_fmi_misuse.py (a crash
must fail the test, not take pytest with it): `python fmi_misuse.py FMU FMI_VERSION` prints one
JSON object with the status of each misuse.

- race: one thread frees an instance while another is inside get-real on it, 20 instances in a
  row; a call may finish before the free or be refused with Error, never crash, and every call
  that starts after the free is refused;
- forged: instance and state pointers that this library never handed out: bytes that begin with
  the tags earlier versions checked followed by garbage, a freed state, unmapped addresses."""

import ctypes
import json
import sys
import threading

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

FORGED_INSTANCE = b"\x57\x1a\xac\x5e" + bytes(range(1, 253))  # 0x5EAC1A57, then garbage
FORGED_STATE = b"\xa7\x57\xac\x5e" + b"\xff" * 252              # 0x5EAC57A7, then garbage
UNMAPPED = (0x10, 0xDEAD0000)


def status(call):
    try:
        call()
        return 0
    except FMICallException as error:
        return error.status


def open_slave(fmu, fmi, folder, name):
    model = read_model_description(fmu)
    Slave = FMU2Slave if fmi == 2 else FMU3Slave
    guid = model.guid if fmi == 2 else model.instantiationToken
    slave = Slave(guid=guid, unzipDirectory=folder, modelIdentifier=model.coSimulation.modelIdentifier,
                  instanceName=name)
    outputs = [v.valueReference for v in model.modelVariables if v.causality == "output"
               and v.type in ("Real", "Float64")]
    return slave, outputs


def start(slave, fmi):
    slave.instantiate()
    if fmi == 2:
        slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()


def api(slave, fmi):
    """The raw functions: (get_real(c, refs, n, values), do_step(c), free_instance(c), set_state(c, s))."""
    if fmi == 2:
        return (lambda c, r, n, v: slave.fmi2GetReal(c, r, n, v), lambda c: slave.fmi2DoStep(c, 0.0, 0.1, 1),
                slave.fmi2FreeInstance, slave.fmi2SetFMUstate)
    flag = ctypes.c_bool()
    time = ctypes.c_double()
    return (lambda c, r, n, v: slave.fmi3GetFloat64(c, r, n, v, n),
            lambda c: slave.fmi3DoStep(c, 0.0, 0.1, True, ctypes.byref(flag), ctypes.byref(flag),
                                       ctypes.byref(flag), ctypes.byref(time)),
            slave.fmi3FreeInstance, slave.fmi3SetFMUState)


def race(fmu, fmi, folder, rounds=20):
    """Over `rounds` instances each freed amid reads: {'during': {status: n}, 'after': {status: n}},
    the statuses of the reads started before the free returned and of those started after."""
    counts = {"during": {}, "after": {}}
    for k in range(rounds):
        slave, outputs = open_slave(fmu, fmi, folder, f"race{k}")
        start(slave, fmi)
        get_real, _, free_instance, _ = api(slave, fmi)
        component = slave.component
        refs = (ctypes.c_uint32 * len(outputs))(*outputs)
        values = (ctypes.c_double * len(outputs))()
        freed = threading.Event()

        def reader():
            after = 0
            while after < 50:  # keep reading until 50 calls started after the free
                when = "after" if freed.is_set() else "during"
                outcome = str(status(lambda: get_real(component, refs, len(outputs), values)))
                counts[when][outcome] = counts[when].get(outcome, 0) + 1
                after += when == "after"

        thread = threading.Thread(target=reader)
        thread.start()
        threading.Event().wait(0.002 * (k % 5))
        free_instance(component)
        freed.set()
        thread.join()
    return counts


def forged(fmu, fmi, folder):
    slave, _ = open_slave(fmu, fmi, folder, "forged")
    start(slave, fmi)
    _, do_step, _, set_state = api(slave, fmi)
    instance = ctypes.create_string_buffer(FORGED_INSTANCE, 4096)
    state_bytes = ctypes.create_string_buffer(FORGED_STATE, 4096)
    get_state, free_state = (slave.getFMUstate, slave.freeFMUstate) if fmi == 2 else (slave.getFMUState,
                                                                                      slave.freeFMUState)
    state = get_state()
    freed_state = ctypes.c_void_p(state.value)
    free_state(state)
    results = {"step, forged instance": status(lambda: do_step(ctypes.addressof(instance)))}
    for address in UNMAPPED:
        results[f"step, instance {address:#x}"] = status(lambda: do_step(address))
    c = slave.component
    results["set forged state"] = status(lambda: set_state(c, ctypes.addressof(state_bytes)))
    results["set freed state"] = status(lambda: set_state(c, freed_state))
    for address in UNMAPPED:
        results[f"set state {address:#x}"] = status(lambda: set_state(c, address))
    results["step after all that"] = status(lambda: do_step(c))
    return results


if __name__ == "__main__":
    fmu, fmi = sys.argv[1], int(sys.argv[2])
    folder = extract(fmu)
    print(json.dumps({"race": race(fmu, fmi, folder), "forged": forged(fmu, fmi, folder)}))
