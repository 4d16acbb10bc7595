"""Run one FMU's slave the way its binary does and say what it imported and opened: the input of
a self-contained build (`runtime_bundle.py`). Run by the build as a script, isolated and without
site (as the FMU's own interpreter starts), so that nothing of this checkout or its .pth files
is imported. Standard library only.

python -I -S THIS RESOURCES SLAVE_MODULE CLASS FMI SITE_DIR ...
    prints one JSON object: "startup" (files of the modules an interpreter started so imports
    before any code runs), "modules" ([name, file] of each module the slave imported, in order),
    "opened" (the other files it opened or loaded: data files, shared libraries)
"""

import sys

STARTUP = {name: getattr(module, "__file__", None) for name, module in sys.modules.items()}
OPENED = []


def _audit(event, args):
    if event == "open" and isinstance(args[0], str):
        OPENED.append(args[0])
    elif event == "ctypes.dlopen" and isinstance(args[0], str):
        OPENED.append(args[0])


def exercise(slave, fmi):
    """The calls of a run: initialisation, steps, every output, a state saved, serialized and
    restored, a refused value (the error path), termination."""
    if fmi == 2:
        slave.setup_experiment(0.0)
        slave.enter_initialization_mode()
        get, put = slave.get_real, slave.set_real
    else:
        slave.enter_initialization_mode(None, 0.0, None)
        get, put = slave.get_float64, slave.set_float64
    slave.exit_initialization_mode()
    ports = dict(zip(slave.vars, slave.ports))
    outputs = [vr for vr, port in ports.items() if port.kind == "output" and not (port.integer or port.text)]
    inputs = [vr for vr, port in ports.items() if port.kind == "input" and not (port.integer or port.text)]
    t, h = 0.0, type(slave).default_experiment.step_size
    for _ in range(3):
        get(outputs)
        slave.do_step(t, h)
        t += h
    state = slave._get_fmu_state()
    slave._set_fmu_state(slave._fmu_state_from_bytes(slave._fmu_state_to_bytes(state)))
    if inputs:
        try:
            put(inputs[:1], [float("nan")])
            slave.do_step(t, h)
        except Exception:  # noqa: BLE001 - refused: what matters is what the refusal imported
            pass
    slave.terminate()


def main(resources, module, class_name, fmi, *site_dirs):
    sys.addaudithook(_audit)
    sys.path.extend(site_dirs)
    sys.path.insert(0, resources)
    cls = getattr(__import__(module), class_name)
    exercise(cls(instance_name="trace", resources=resources, visible=False), int(fmi))
    modules = [[name, getattr(m, "__file__", None)] for name, m in list(sys.modules.items()) if name not in STARTUP]
    opened = list(OPENED)
    import json

    print(json.dumps({"startup": [f for f in STARTUP.values() if f], "modules": modules, "opened": opened}))


if __name__ == "__main__":
    main(*sys.argv[1:])
