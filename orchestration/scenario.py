"""Scenario files: time-stamped events for a run, and the network faults of a HIL run.

A scenario is YAML (or JSON, which YAML reads too), checked against the system before the run;
every refusal names the file, the line and the item:

    version: 1
    seed: 7                      # random draws (noise, network faults) are reproducible
    events:
      - {time: 300, set: Plant.failed_thruster, value: 1}   # a tunable parameter or an input
      - {time: 100, override: Controller.psi, value: 0.5}   # an input held at a value
      - {time: 200, bias: Controller.x, value: 2.0}         # added to what the connection brings
      - {time: 200, noise: Controller.y, value: 0.5}        # Gaussian, this standard deviation
      - {time: 400, release: Controller.x}                  # ends override, bias and noise
    links:                       # components run remote (seacosim hil --remote); a warning elsewhere
      Controller:
        drop: 0.1                # probability that a packet is lost
        delay: 0.0               # s of wall time added to every packet
        jitter: 0.0              # s, uniform in [-jitter, jitter] on top of the delay
        duplicate: 0.0           # probability that a packet is sent twice
        reorder: 0.0             # probability that a packet is held back behind the next one
        outage: [100, 160]       # simulation times between which no packet goes through
        hold: 1.0                # s of simulation time the last value is held when late
        deadline: 0.005          # s of wall time an answer may take (default: a period, >= 5 ms)
        failsafe: {a_port: 0}    # then these outputs (default 0 for every output)

An event is applied at the first communication point at or after its time, before the step
from there. `set` and `override` take a number; a fixed parameter cannot change during a run
and is refused (the FMU's modelDescription says which parameters are tunable).
"""

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from seacosim.input_files import MiB, read_bounded
from seacosim.orchestration.system import SystemFileError, checked_value, value_type

VERSION = 1
ACTIONS = ("set", "override", "bias", "noise", "release")
LINK_FAULTS = ("drop", "delay", "jitter", "duplicate", "reorder")
LINK_KEYS = LINK_FAULTS + ("outage", "hold", "deadline", "failsafe")
_EPS = 1e-9
# a scenario is typed or generated, not recorded: 8 MiB holds some 150 000 events, which YAML's
# nodes hold in some 650 MB while they are read (100 000: 440 MB)
MAX_BYTES = 8 * MiB


@dataclass
class Event:
    time: float
    action: str
    component: str
    variable: str
    value: float = None
    line: int = 0


@dataclass
class Link:
    """The network faults and the watchdog of one remote component."""

    drop: float = 0.0
    delay: float = 0.0
    jitter: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    outage: tuple = None
    hold: float = 1.0
    deadline: float = None
    failsafe: dict = field(default_factory=dict)


@dataclass
class Scenario:
    path: str = None
    seed: int = 0
    events: list = field(default_factory=list)
    links: dict = field(default_factory=dict)


def _fail(path, line, message):
    raise SystemFileError(f"scenario {path}, line {line}: {message}")


def _number(path, line, what, value, low=None, high=None):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        _fail(path, line, f"{what} = {value!r} is not a finite number")
    if (low is not None and value < low) or (high is not None and value > high):
        _fail(path, line, f"{what} = {value} is outside [{low}, {high}]")
    return float(value)


def _loader(text):
    """A YAML loader of plain values (libyaml's where installed) that refuses a key given twice."""
    import yaml

    class Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
        def construct_mapping(self, node, deep=False):
            first = {}
            for key_node, _ in node.value:
                key = key_node.value if isinstance(key_node, yaml.ScalarNode) else id(key_node)
                if key in first:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {key!r} given twice (first on line {first[key]})", key_node.start_mark)
                first[key] = key_node.start_mark.line + 1
            return super().construct_mapping(node, deep)

    return Loader(text)


def _parse(path, text):
    """(root node, data) of a scenario's text, read once: the nodes give the lines of refusals."""
    import yaml

    loader = _loader(text)
    try:
        root = loader.get_single_node()
        return root, loader.construct_document(root) if root is not None else None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        problem = getattr(error, "problem", None) or str(error)
        if not isinstance(error, yaml.constructor.ConstructorError):
            problem = f"not YAML or JSON: {problem}"
        elif "constructor for the tag" in problem:  # !!python/object and the like: never built
            problem += " (scenario files hold plain values only)"
        _fail(path, mark.line + 1 if mark else 1, problem)
    finally:
        loader.dispose()


def load_scenario(path):
    """Read and check the form of a scenario file (not yet against a system: `check_scenario`)."""
    import yaml

    data = read_bounded(path, MAX_BYTES, "scenario", SystemFileError)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        _fail(path, data[:error.start].count(b"\n") + 1, f"not UTF-8 text (byte {error.start})")
    root, data = _parse(path, text)
    if root is None or not isinstance(root, yaml.MappingNode):
        _fail(path, 1, "expected a mapping with 'version' and 'events'")
    nodes = {key.value: value for key, value in root.value}
    unknown = sorted(set(nodes) - {"version", "seed", "events", "links"})
    if unknown:
        _fail(path, nodes[unknown[0]].start_mark.line + 1, f"unknown key {unknown[0]!r}")
    version = data.get("version")
    if isinstance(version, bool) or version != VERSION:  # True == 1 in Python, not in a scenario
        _fail(path, nodes["version"].start_mark.line + 1 if "version" in nodes else 1,
              f"version must be {VERSION}, got {version!r}")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        _fail(path, nodes["seed"].start_mark.line + 1, f"seed = {seed!r} is not an integer")
    scenario = Scenario(path=str(path), seed=seed)
    events = nodes.get("events")
    if events is not None:
        if not isinstance(events, yaml.SequenceNode):
            _fail(path, events.start_mark.line + 1, "events must be a list")
        for node, event in zip(events.value, data["events"]):
            scenario.events.append(_event(path, node.start_mark.line + 1, event))
    links = nodes.get("links")
    if links is not None:
        if not isinstance(links, yaml.MappingNode):
            _fail(path, links.start_mark.line + 1, "links must map component names to link settings")
        for key, node in links.value:
            scenario.links[key.value] = _link(path, node.start_mark.line + 1, data["links"][key.value])
    scenario.events.sort(key=lambda e: e.time)  # stable: events of one time keep their order
    return scenario


def _event(path, line, event):
    if not isinstance(event, dict):
        _fail(path, line, "an event is a mapping like {time: 300, set: Plant.failed_thruster, value: 1}")
    actions = [a for a in ACTIONS if a in event]
    if len(actions) != 1:
        _fail(path, line, f"an event has exactly one of {', '.join(ACTIONS)}; got {sorted(event)}")
    action = actions[0]
    unknown = sorted(set(event) - {"time", "value", action})
    if unknown:
        _fail(path, line, f"unknown key {unknown[0]!r} in an event")
    if "time" not in event:
        _fail(path, line, "an event needs a time")
    target = event[action]
    if not isinstance(target, str) or target.count(".") != 1:
        _fail(path, line, f"{action} names COMPONENT.VARIABLE, got {target!r}")
    component, variable = target.split(".")
    value = None
    if action != "release":
        if "value" not in event:
            _fail(path, line, f"{action} {target} needs a value")
        value = _number(path, line, f"{target} value", event["value"], low=0.0 if action == "noise" else None)
    elif "value" in event:
        _fail(path, line, f"release {target} takes no value")
    return Event(_number(path, line, "time", event["time"]), action, component, variable, value, line)


def _link(path, line, settings):
    if not isinstance(settings, dict):
        _fail(path, line, "link settings are a mapping (drop, delay, jitter, duplicate, reorder, outage, hold, failsafe)")
    unknown = sorted(set(settings) - set(LINK_KEYS))
    if unknown:
        _fail(path, line, f"unknown link setting {unknown[0]!r}; known: {', '.join(LINK_KEYS)}")
    link = Link()
    for key in ("drop", "duplicate", "reorder"):
        if key in settings:
            setattr(link, key, _number(path, line, key, settings[key], 0.0, 1.0))
    for key in ("delay", "jitter", "hold", "deadline"):
        if key in settings:
            setattr(link, key, _number(path, line, key, settings[key], 0.0))
    if "outage" in settings:
        outage = settings["outage"]
        if not isinstance(outage, list) or len(outage) != 2:
            _fail(path, line, f"outage is [start, end] in s, got {outage!r}")
        start, end = (_number(path, line, "outage", v) for v in outage)
        if end < start:
            _fail(path, line, f"outage ends ({end}) before it starts ({start})")
        link.outage = (start, end)
    failsafe = settings.get("failsafe", {})
    if not isinstance(failsafe, dict):
        _fail(path, line, f"failsafe maps output names to values, got {failsafe!r}")
    link.failsafe = {name: _number(path, line, f"failsafe {name}", v) for name, v in failsafe.items()}
    return link


def check_scenario(scenario, system, start, stop, remote=()):
    """Refuse events and links that cannot apply to this system, naming the line."""
    path = scenario.path
    variables = {name: {v.name: v for v in c.model.modelVariables} for name, c in system.components.items()}
    connected = {(c.target, c.input) for c in system.connections}
    for event in scenario.events:
        where = f"{event.action} {event.component}.{event.variable}"
        if event.component not in system.components:
            _fail(path, event.line, f"{where}: unknown component {event.component!r}")
        variable = variables[event.component].get(event.variable)
        if variable is None:
            _fail(path, event.line, f"{where}: component {event.component} has no variable {event.variable!r}")
        if event.component in remote and variable.causality != "input":
            # an input goes out with the inputs the master sends; a parameter is the endpoint's own
            _fail(path, event.line, f"{where}: {event.component} is remote; events apply to its inputs, its "
                                    "parameters are set where it is served")
        if value_type(variable) not in ("Real", "Integer", "Enumeration"):
            _fail(path, event.line, f"{where}: {event.variable} is a {variable.type}, events take numbers")
        if event.action == "set":
            if variable.causality == "parameter" and variable.variability != "tunable":
                _fail(path, event.line, f"{where}: {event.variable} is a fixed parameter, it cannot change "
                                        "during a run (tunable parameters and inputs can)")
            if variable.causality not in ("parameter", "input"):
                _fail(path, event.line, f"{where}: {event.variable} is a {variable.causality}, not an input or "
                                        "a tunable parameter")
            try:  # type and declared range, as a parameter binding: 4294967298 is not wrapped to 2
                checked_value(event.component, variable, event.value)
            except SystemFileError as error:
                _fail(path, event.line, f"{where}: {str(error).split(': ', 1)[1]}")
            if (event.component, event.variable) in connected:
                _fail(path, event.line, f"{where}: {event.variable} is connected, and the connection would "
                                        "overwrite the value at the next step (use override)")
        elif variable.causality != "input":
            _fail(path, event.line, f"{where}: {event.variable} is a {variable.causality}; {event.action} "
                                    "applies to inputs")
        elif event.action in ("bias", "noise") and (event.component, event.variable) not in connected:
            _fail(path, event.line, f"{where}: {event.variable} is not connected; {event.action} adds to what "
                                    "a connection brings (use set or override)")
        if not start - _EPS <= event.time <= stop + _EPS:
            _fail(path, event.line, f"{where}: time {event.time} is outside the run [{start}, {stop}]")
    for name, link in scenario.links.items():
        if name not in system.components:
            _fail(path, 1, f"links: unknown component {name!r}")
        outputs = {v.name for v in system.components[name].model.modelVariables if v.causality == "output"}
        for output in link.failsafe:
            if output not in outputs:
                _fail(path, 1, f"links: {name} has no output {output!r} for its failsafe")


class ScenarioRun:
    """A scenario's state during one run: what each component is given at each step, and the log
    of the events applied (time, component, variable, action, value)."""

    def __init__(self, scenario):
        self.pending = {}  # component -> its events not yet applied, in time order
        for event in scenario.events:
            self.pending.setdefault(event.component, deque()).append(event)
        self.rng = np.random.default_rng(scenario.seed)
        self.persistent = {}  # (component, input) -> (action, value)
        self.log = []

    def values_for(self, component, t, names, values):
        """The (names, values) to set on `component` at t: the connections' values as adjusted by
        overrides, biases and noise, plus the parameters and inputs events set now."""
        names, values = list(names), list(values)
        pending = self.pending.get(component, ())
        while pending and pending[0].time <= t + _EPS:
            event = pending.popleft()
            self.log.append({"time": t, "component": component, "variable": event.variable, "action": event.action,
                             "value": event.value})
            key = (component, event.variable)
            if event.action == "set":
                self.persistent.pop(key, None)
                names.append(event.variable)
                values.append(event.value)
            elif event.action == "release":
                self.persistent.pop(key, None)
            else:
                self.persistent[key] = (event.action, event.value)
        for (owner, variable), (action, value) in self.persistent.items():
            if owner != component:
                continue
            if variable not in names:  # an unconnected input: only an override reaches it
                names.append(variable)
                values.append(value)
            k = names.index(variable)
            if action == "override":
                values[k] = value
            elif action == "bias":
                values[k] = values[k] + value
            else:
                values[k] = values[k] + self.rng.normal(0.0, value)
        return names, values
